# SAC hyperparameters for AUVWaypoint-v0, rl-baselines3-zoo style: one entry per
# observation preset (paper, extended). `env_kwargs` are AUVConfig fields passed to
# gym.make, the same as ppo.yml's entries; every other key except n_envs / n_timesteps /
# normalize_reward is a stable_baselines3.SAC keyword.
#
# Why these values:
# - env_kwargs: ppo.yml's, dt = 0.05 included (the same ~290-step legs; the policy is
#   evaluated at the env's default dt, as PPO's is).
# - gamma = 0.999, as PPO's: the paper's cost is undiscounted; at 0.99 the discounted
#   time cost saturates at dt / (1 - gamma) = 5 within ~300 steps, so reaching the
#   waypoint in 290 steps (-4.7) is barely better than circling to the time limit (-5).
#   Getting lost costs 100 at any gamma.
# - Budget: one process, torch_threads 1, on the shared 2-core machine. Measured (n_envs 4,
#   gradient_steps 1, [64, 64], one thread): SAC ~570 env steps/s on paper and ~590 on
#   extended on a quiet core, 175-540 with other runs on the machine. A first sweep at
#   100k steps (3 seeds) ended with the mean evaluation return still rising and near the
#   level of circling to the time limit (paper -46, -33, -20, -23 at 25k-100k; extended
#   -141 to -122), so n_timesteps = 300k: ~9-20 min a run, 12 off-policy runs (SAC, TD3 x
#   paper, extended x 3 seeds) in about an hour on two cores. Off-policy methods reuse
#   every transition many times; they get 3-10x fewer env steps than PPO's 1M / 2.5M / 3M.
# - learning_rate 1e-3 and gamma 0.999, measured on paper, seed 0 (evaluation return of
#   32 seeded episodes at the default dt every 20k steps; ~-60 = circling to the time
#   limit; PPO's shipped paper model: -7.4 after 1M steps): lr 1e-3, gamma 0.999: -60,
#   -43, -20, -45 to 80k; lr 3e-4, gamma 0.999: -60 or worse from 40k to 80k; lr 3e-4,
#   gamma 0.99 (every 10k): -13.9 at 30k and -20.3 at 90k between relapses to ~-60, -81
#   at 100k. SAC is unstable on this task at this budget in every variant tried (one
#   seed each: the 3-seed sweep is what measures it).
# - n_envs 4, train_freq 1, gradient_steps 1: one gradient step per 4 transitions
#   (update-to-data ratio 1/4), batch 256: each transition is sampled ~64 times over the
#   run. More gradient steps per transition cost proportionally more wall time.
# - buffer_size >= n_timesteps: nothing is discarded within the budget.
# - learning_starts 1000: uniform random actions first (a few full legs of data).
# - net_arch [64, 64] for both presets (the learned feedback is a smooth, low-dimensional
#   map, as for PPO's paper preset); wider nets cost wall time the budget does not have.
# - normalize_reward false: SAC's entropy temperature is tuned automatically (target
#   entropy -1 for the 1-D action) and adapts to the reward scale; the running return
#   statistics of VecNormalize would rescale old transitions as they drift.

paper:
  env_kwargs:
    obs_mode: paper
    current_model: none
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 2
  n_envs: 4
  n_timesteps: 3.0e5
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]

extended:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 4
  n_timesteps: 3.0e5
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]

# extended_lowalpha: `extended` with the entropy coefficient started at 0.01 instead of
# SB3's 1.0 (still tuned to the target entropy -1). Diagnosis (results/sac_diagnosis):
# with alpha = 1 the entropy bonus alpha * H (~0.68 a step at the start) is ~14x the
# time cost (-(1 + eps u^2) dt ~ -0.05 a step), so the soft Q of every state turns
# positive (+1.5 to +1.9 against Monte Carlo returns of -52 to -69) and, at gamma 0.999
# and tau 0.005, stays positive for ~40k steps after alpha has fallen (the target's
# error contracts by tau (1 - gamma) = 5e-6 a gradient step). While Q > 0 ending the
# episode at the last waypoint (target r alone) is worth less than going on, so the
# learner avoids the goal and circles to the time limit. Started at 0.01 the bonus never
# exceeds ~0.007 a step and Q stays negative: seed 0 at 50k steps reached 32/32 evaluation
# episodes (shipped settings: 0/32, all at the time limit); 5 seeds at 30k reached 0-100 %
# of the suite's tier (b) missions (not yet enough steps; 3e5 is untested).
extended_lowalpha:
  env_kwargs:
    obs_mode: extended
    current_model: gradient
    sigma: 0.05
    dt: 0.05
    random_mission_waypoints: 3
  n_envs: 4
  n_timesteps: 3.0e5
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01
  policy_kwargs:
    net_arch: [64, 64]
