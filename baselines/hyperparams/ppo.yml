# PPO hyperparameters for AUVWaypoint-v0, rl-baselines3-zoo style: one entry per
# observation preset. `env_kwargs` are AUVConfig fields passed to gym.make; every other
# key except n_envs / n_timesteps / normalize_reward is a stable_baselines3.PPO keyword.
#
# Why these values (see baselines/training/ and the README):
# - dt = 0.05 while training: a 2-unit leg takes ~14 time units, ~700 control steps at
#   the env's default dt (0.02) and ~2800 at 0.005, too long a credit-assignment horizon;
#   the learned feedback is a smooth function of the observation and is evaluated (by the
#   EvalCallback and the benchmark) at the env's default dt.
# - gamma = 0.999: the paper's cost (eq. 9) is undiscounted; at dt = 0.05 a 2-unit leg
#   is ~290 steps, well inside the 1/(1 - gamma) = 1000-step horizon.
# - paper: (r, phi) only, single-leg missions (random_mission_waypoints = 2), so that the
#   cost-to-go is Markov in (r, phi), exactly the HJB problem.
# - extended: GP currents, two-leg missions (random_mission_waypoints = 3), so that the
#   local current and the next waypoint carry information while the cost-to-go stays
#   Markov in the observation (with more legs it depends on legs not yet visible).
#   Plain Gaussian exploration (no gSDE) and a linearly decaying learning rate: with gSDE
#   the deterministic policy reached the HJB cost early (~150k steps) and then drifted
#   away from it while the stochastic return stayed flat (final models 7.5 % above HJB
#   with 5-waypoint missions, [64, 64], lr 5e-4; 8.7 % with 3 waypoints, [128, 128],
#   lr 3e-4; 7 % at 1.2M steps even with lin_3.0e-4); without gSDE it converges to HJB's
#   cost and keeps improving slowly (scripts in the README, runs/ logs).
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
  learning_rate: lin_5.0e-4
  n_steps: 256
  batch_size: 512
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
    net_arch: [64, 64]

extended:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 16
  n_timesteps: 2.5e6
  normalize_reward: true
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
    net_arch: [128, 128]

# patch / patch_strong: the extended preset's env and PPO keywords with obs_mode = patch
# (the extended vector plus a 5 x 5 egocentric patch of local currents, spacing 0.1 = the
# current length scale: 61 inputs), at RMS current 0.4 v (the env's default strength) and
# 0.8 v (the benchmark's strong-current tier). [128, 128] as for extended (the input is
# wider, the map from a smooth current patch to a heading correction is still smooth).
# Budget 3M steps: a run takes ~10-15 minutes on the shared 2-core machine (extended
# converged to within 0.5 % of its final evaluation return by ~600k steps).
patch:
  env_kwargs:
    obs_mode: patch
    current_model: gradient
    current_strength: 0.4
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 16
  n_timesteps: 3.0e6
  normalize_reward: true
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
    net_arch: [128, 128]

patch_strong:
  env_kwargs:
    obs_mode: patch
    current_model: gradient
    current_strength: 0.8
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 16
  n_timesteps: 3.0e6
  normalize_reward: true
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
    net_arch: [128, 128]
