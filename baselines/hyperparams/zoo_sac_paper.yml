# rl-baselines3-zoo hyperparameters for AUVWaypoint-v0, algo sac, preset 'paper'. GENERATED
# from baselines/hyperparams/sac.yml by `python -m baselines.zoo --write`: edit sac.yml,
# not this. Use (see baselines/zoo/__init__.py for why --eval-env-kwargs):
#   python -m rl_zoo3.train --algo sac --env AUVWaypoint-v0 --gym-packages auv_gym \
#     -conf baselines/hyperparams/zoo_sac_paper.yml -f logs/ --eval-env-kwargs obs_mode:"'paper'" current_model:"'none'" sigma:0.05 random_mission_waypoints:2

AUVWaypoint-v0:
  env_kwargs:
    obs_mode: paper
    current_model: none
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 2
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
  ent_coef: auto
  policy_kwargs:
    net_arch:
    - 64
    - 64
