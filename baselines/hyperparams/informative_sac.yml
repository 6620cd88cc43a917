# SAC on AUVInformative-v0 (issue 19): the PPO entry's env, step and shaping
# (informative_ppo.yml explains them); every other key except n_envs / n_timesteps /
# normalize_reward / noise_* is a stable_baselines3.SAC keyword. n_timesteps is set by
# the CPU budget; train_freq 2: one gradient step per 2 vector steps (32 env steps), to
# fit the budget (at train_freq 1 SAC ran ~90 env-steps/s on the shared machine).
informative:
  env_id: AUVInformative-v0
  env_kwargs:
    field: random
    dt: 0.2
  shaping:
    distance_weight: 1.0
    background: 0.15
  n_envs: 16
  n_timesteps: 4.0e4
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 150000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 2
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [128, 128]
