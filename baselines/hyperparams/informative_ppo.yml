# PPO on AUVInformative-v0 (issue 19, docs/MODEL.md section 6): one entry, `informative`.
# `env_id` names the env, `env_kwargs` are its keywords (InformativeConfig / AUVConfig
# fields and `field`), `shaping` is a training-only reward term
# (baselines/training/shaping.py); every other key except n_envs / n_timesteps /
# normalize_reward is a stable_baselines3.PPO keyword.
#
# Why these values (results/informative/learned/README.md):
# - field = random: a random multi-peak field (bank of 64, half of them with a random coast
#   and islands, docks on the coast) and random endpoints 1-3 apart per episode; never the
#   suite's fixed missions (the evaluation flies those).
# - dt = 0.2 while training (10x the env's default 0.02; 0.03 map units per step at
#   v = 0.15, a fifth of delta): the T = 80 budget is 400 control steps instead of 4000,
#   a horizon PPO can assign credit over with gamma = 0.999. Evaluation (the EvalCallback
#   and every score) runs at the default dt.
# - shaping: potential-based (Phi = -w r, r the distance to the end): the return is
#   "all or nothing" (a failure takes back everything gathered), so an untrained policy
#   that never reaches the end sees no signal for reaching it; the shaping leaves the
#   optimal policies unchanged. background = 0.15: RandomBackground (shaping.py), the field
#   R + b on water with b ~ U(0, 0.15) per episode (the default field's background is
#   ~0.08; the random fields are 0 between their peaks): without it no agent ever turned
#   home on the default mission (probes, results/informative/learned/README.md). The
#   scored env is never shaped.
# - n_timesteps: fixed by the CPU budget of the run (2 shared cores, <= 80 core-minutes
#   for all learned agents; PPO ran ~6000 env-steps/s on one thread).
informative:
  env_id: AUVInformative-v0
  env_kwargs:
    field: random
    dt: 0.2
  shaping:
    distance_weight: 1.0
    background: 0.15
  n_envs: 16
  n_timesteps: 3.0e5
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
