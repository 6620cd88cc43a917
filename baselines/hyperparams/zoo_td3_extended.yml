# rl-baselines3-zoo hyperparameters for AUVWaypoint-v0, algo td3, preset 'extended'. GENERATED
# from baselines/hyperparams/td3.yml by `python -m baselines.zoo --write`: edit td3.yml,
# not this. Use (see baselines/zoo/__init__.py for why --eval-env-kwargs):
#   python -m rl_zoo3.train --algo td3 --env AUVWaypoint-v0 --gym-packages auv_gym \
#     -conf baselines/hyperparams/zoo_td3_extended.yml -f logs/ --eval-env-kwargs obs_mode:"'extended'" current_model:"'gradient'" sigma:0.05 random_mission_waypoints:3

AUVWaypoint-v0:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 4
  n_timesteps: 300000.0
  noise_type: normal
  noise_std: 0.1
  policy: MlpPolicy
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
