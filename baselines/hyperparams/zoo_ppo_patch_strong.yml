# rl-baselines3-zoo hyperparameters for AUVWaypoint-v0, algo ppo, preset 'patch_strong'. GENERATED
# from baselines/hyperparams/ppo.yml by `python -m baselines.zoo --write`: edit ppo.yml,
# not this. Use (see baselines/zoo/__init__.py for why --eval-env-kwargs):
#   python -m rl_zoo3.train --algo ppo --env AUVWaypoint-v0 --gym-packages auv_gym \
#     -conf baselines/hyperparams/zoo_ppo_patch_strong.yml -f logs/ --eval-env-kwargs obs_mode:"'patch'" current_model:"'gradient'" current_strength:0.8 sigma:0.05 random_mission_waypoints:3

AUVWaypoint-v0:
  env_kwargs:
    obs_mode: patch
    current_model: gradient
    current_strength: 0.8
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 16
  n_timesteps: 3000000.0
  normalize:
    norm_obs: false
    norm_reward: true
  policy: MlpPolicy
  learning_rate: lin_3.0e-4
  n_steps: 512
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  policy_kwargs:
    log_std_init: -1.0
    net_arch:
    - 128
    - 128
