# PPO on AUVInformative-v0 for the coastal docks (issue 19): informative_ppo.yml's entry
# (its comments explain every key) with three training-only changes, all aimed at the
# measured failure of that entry's agents (0 of 32 dock ends reached on every seed; they
# orbit 0.4-0.5 from the dock, broadside to it: results/informative/learned_dock/README.md):
# - random_land 0.7 (was 0.5) and random_dock 0.8 (was 0.5, the chance that an endpoint
#   on a field with docks is a dock): about 55 % of training episodes end at a dock,
#   against 32 % (measured on 300 draws), and about 30 % of the fields stay land-free.
# - shaping distance: geodesic: Phi = -w d_water (the water-path length to the end,
#   baselines/training/geodesic.py) instead of -w r: on 38 % of the land-field episodes
#   the straight line to the end crosses land, where -r pulls into the coast.
# - n_timesteps 5e5 (was 3e5).
# The scored env is the unchanged AUVInformative-v0 (default dt, no shaping, the suite's
# fixed missions).
informative:
  env_id: AUVInformative-v0
  env_kwargs:
    field: random
    dt: 0.2
    random_land: 0.7
    random_dock: 0.8
  shaping:
    distance_weight: 1.0
    background: 0.15
    distance: geodesic
  n_envs: 16
  n_timesteps: 5.0e5
  normalize_reward: true
  policy: MlpPolicy
  learning_rate: lin_3.0e-4
  n_steps: 512
  batch_size: 1024
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  policy_kwargs:
    log_std_init: -0.5
    net_arch: [128, 128]
