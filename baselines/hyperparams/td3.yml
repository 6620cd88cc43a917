# TD3 hyperparameters for AUVWaypoint-v0, rl-baselines3-zoo style: one entry per
# observation preset (paper, extended). `env_kwargs` are AUVConfig fields passed to
# gym.make, the same as ppo.yml's entries; noise_type / noise_std are the zoo's action
# noise (Gaussian N(0, noise_std^2) added to the deterministic action while collecting);
# every other key except n_envs / n_timesteps / normalize_reward is a
# stable_baselines3.TD3 keyword.
#
# Why these values (sac.yml gives the shared reasons: dt, the budget, the update-to-data
# ratio 1/4, the buffer, [64, 64]):
# - gamma 0.999, as PPO's: measured on paper, seed 0 (evaluation return every 20k steps,
#   32 seeded episodes at the default dt): at 0.999 TD3 reached -8.4 at 60k steps and
#   -10.6 at 120k (one relapse to -62 at 100k; PPO's shipped paper model: -7.4 after 1M);
#   at 0.99 it never did better than -45 in 150k steps (circling to the time limit, ~-60).
#   At 0.99 the discounted time cost saturates at dt / (1 - gamma) = 5 within ~300 steps,
#   so reaching the waypoint in 290 steps (-4.7) is barely better than circling (-5).
# - Budget: TD3 ran at ~1200 env steps/s on paper and ~930 on extended (n_envs 4,
#   gradient_steps 1, [64, 64], one thread; its actor is updated every second step and
#   it has one critic pair and no entropy term, so it is ~2x faster than SAC). A first
#   sweep at 150k steps (3 seeds) ended with the mean evaluation return near the level of
#   circling to the time limit (paper -80 to -38, extended -123 to -113), so n_timesteps =
#   300k, as SAC's: the same samples for both off-policy methods.
# - noise_std 0.1 on the action in [-1, 1] (the zoo's usual TD3 value): exploration
#   around the deterministic feedback; the first learning_starts steps are uniform.
# - policy_delay 2, target_policy_noise 0.2, target_noise_clip 0.5: TD3's defaults
#   (delayed actor updates and target smoothing against Q over-estimation).
# - learning_rate 1e-3: SB3's TD3 default (and SAC's here).
# - normalize_reward false: the raw reward (-dt per step, -100 if lost) keeps Q targets
#   fixed as transitions age in the buffer.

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
  noise_type: normal
  noise_std: 0.1
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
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
  noise_type: normal
  noise_std: 0.1
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs:
    net_arch: [64, 64]
