# PPO hyperparameters for AUVWaypoint-v0, rl-baselines3-zoo style: one entry per
# observation setting. `env_kwargs` are AUVConfig fields passed to gym.make; every other
# key except n_envs / n_timesteps / normalize_reward is a stable_baselines3.PPO keyword.
#
# Why these values (see baselines/train.py and the README):
# - dt = 0.05 while training: the env default (0.005) gives ~2700 steps per 2-unit leg,
#   far too long a credit-assignment horizon; the learned feedback is a smooth function
#   of the observation and is evaluated at the env's default dt.
# - gamma = 0.999: the paper's cost (eq. 9) is undiscounted; at dt = 0.05 a 2-unit leg
#   is ~290 steps, well inside the 1/(1 - gamma) = 1000-step horizon.
# - paper: (r, phi) only, single-leg missions (random_mission_waypoints = 2), so that the
#   cost-to-go is Markov in (r, phi), exactly the HJB problem.
# - extended: GP currents, multi-leg missions, so that the local current and the next
#   waypoint carry information.
# - normalize_reward: returns are divided by a running std during training only (SB3
#   VecNormalize with norm_obs = False); the saved policy acts on raw observations.

paper:
  env_kwargs:
    obs_mode: paper
    current_model: none
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 2
  n_envs: 16
  n_timesteps: 1.0e6
  normalize_reward: true
  policy: MlpPolicy
  learning_rate: 5.0e-4
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs:
    log_std_init: -1.0
    net_arch: [64, 64]

extended:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 5
  n_envs: 16
  n_timesteps: 2.0e6
  normalize_reward: true
  policy: MlpPolicy
  learning_rate: 5.0e-4
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs:
    log_std_init: -1.0
    net_arch: [64, 64]
