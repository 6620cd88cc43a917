# SAC hyperparameters for AUVWaypoint-v0, rl-baselines3-zoo style: one entry per
# observation setting (paper, extended). `env_kwargs` are AUVConfig fields passed to
# gym.make, the same as ppo.yml's entries; every other key except n_envs / n_timesteps /
# normalize_reward is a stable_baselines3.SAC keyword.
#
# Why these values:
# - env_kwargs: ppo.yml's, dt = 0.05 included (the same ~290-step legs; the policy is
#   evaluated at the env's default dt, as PPO's is).
# - gamma = 0.99 (SB3's and the zoo's SAC default), not PPO's 0.999: the reward is a
#   constant -dt per step (plus a small control cost) until the waypoint is reached, so
#   the discounted return -(1 - gamma^T) / (1 - gamma) dt is decreasing in the hitting
#   time T, and ranks deterministic paths as the undiscounted cost does; getting lost
#   still costs 100 gamma^T, more than any leg's discounted time cost (< 5). A 100-step
#   bootstrap horizon propagates value through the replay buffer far faster than 1000.
# - Budget: one process, torch_threads 1, on the shared 2-core machine, 12 off-policy
#   runs (SAC, TD3 x paper, extended x 3 seeds) in ~40 minutes of one core = ~200 s a run.
#   Measured (n_envs 4, gradient_steps 1, [64, 64], one thread, contended machine):
#   SAC ~570 env steps/s on paper and ~590 on extended, so n_timesteps = 100k (~175 s
#   of training plus ~10 evaluations). Off-policy methods reuse every transition many
#   times; they get 10-25x fewer env steps than PPO's 1M / 2.5M.
# - n_envs 4, train_freq 1, gradient_steps 1: one gradient step per 4 transitions
#   (update-to-data ratio 1/4), batch 256: each transition is sampled ~64 times over the
#   run. More gradient steps per transition cost proportionally more wall time.
# - buffer_size >= n_timesteps: nothing is discarded within the budget.
# - learning_starts 1000: uniform random actions first (a few full legs of data).
# - net_arch [64, 64] for both settings (the learned feedback is a smooth, low-dimensional
#   map, as for PPO's paper setting); wider nets cost wall time the budget does not have.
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
  n_timesteps: 1.0e5
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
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
  n_timesteps: 1.0e5
  normalize_reward: false
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
