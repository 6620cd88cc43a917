# rl-baselines3-zoo hyperparameters for AUVWaypoint-v0, algo sac, preset 'extended_lowalpha'. GENERATED
# from baselines/hyperparams/sac.yml by `python -m baselines.zoo --write`: edit sac.yml,
# not this. Use (see baselines/zoo/__init__.py for why --eval-env-kwargs):
#   python -m rl_zoo3.train --algo sac --env AUVWaypoint-v0 --gym-packages auv_gym \
#     -conf baselines/hyperparams/zoo_sac_extended_lowalpha.yml -f logs/ --eval-env-kwargs obs_mode:"'extended'" current_model:"'gradient'" sigma:0.05 random_mission_waypoints:3

AUVWaypoint-v0:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 4
  n_timesteps: 300000.0
  policy: MlpPolicy
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01
  policy_kwargs:
    net_arch:
    - 64
    - 64
