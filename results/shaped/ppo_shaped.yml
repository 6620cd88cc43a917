# Oracle-shaped PPO against unshaped PPO on the same training missions (issue 20, item 2).
# Each entry is ppo.yml's patch_strong (0.8 v) or patch (0.4 v) entry, unchanged, plus a
# training-only `pool` (baselines/training/oracle_shaping.py): every training episode runs a
# window of 2 consecutive legs (the presets' 3-waypoint missions) of the first 20 of the
# imitation pool's 4-leg missions of the tier, with their current placements (60 windows,
# 80 legs, 20 placements, all checked disjoint from the suite's). `shaping: true` adds
# gamma Phi(s') - Phi(s), Phi = -(oracle cost-to-go of the running leg + the legs to come),
# the legs solved by the oracle at h = 0.05 (the DAgger run's cached solves). The
# evaluation env (EvalCallback) and the scored suite are never pooled or shaped.


patch_strong_pool:
  env_kwargs: {obs_mode: patch, current_model: gradient, current_strength: 0.8, sigma: 0.05, dt: 0.05,
    random_mission_waypoints: 3}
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
  pool: {tier: strong, missions: 20, legs: 2, shaping: false, h: 0.05}
patch_strong_shaped:
  env_kwargs: {obs_mode: patch, current_model: gradient, current_strength: 0.8, sigma: 0.05, dt: 0.05,
    random_mission_waypoints: 3}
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
  pool: {tier: strong, missions: 20, legs: 2, shaping: true, h: 0.05}
patch_pool:
  env_kwargs: {obs_mode: patch, current_model: gradient, current_strength: 0.4, sigma: 0.05, dt: 0.05,
    random_mission_waypoints: 3}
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
  pool: {tier: currents, missions: 20, legs: 2, shaping: false, h: 0.05}
patch_shaped:
  env_kwargs: {obs_mode: patch, current_model: gradient, current_strength: 0.4, sigma: 0.05, dt: 0.05,
    random_mission_waypoints: 3}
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
  pool: {tier: currents, missions: 20, legs: 2, shaping: true, h: 0.05}
