# PPO-patch_strong with and without the failure charge (issue 20, item 4).
# `patch_strong` is baselines/hyperparams/ppo.yml's entry of that name, unchanged
# (tests/test_env_failure_charge.py checks it); `patch_strong_charge` is the same entry
# with env_kwargs.failure_charge: true (AUVConfig.failure_charge, docs/MODEL.md §4).
patch_strong: &patch_strong
  env_kwargs: &patch_strong_env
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

patch_strong_charge:
  <<: *patch_strong
  env_kwargs:
    <<: *patch_strong_env
    failure_charge: true
