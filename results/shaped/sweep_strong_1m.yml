# Shaped vs unshaped PPO-patch_strong on the same pool of training missions, 5 seeds each,
# 1M env steps per run (1/3 of the preset's 3M). Run from the repository root:
#   nice -n 19 auv-gym sweep runs/sweep-shaped-strong-1m --spec results/shaped/sweep_strong_1m.yml --backend process --workers 2
# (seed-major order: the two arms' seeds alternate, so a sweep stopped early leaves them even)
fn: baselines.sweep.tasks:train_run
key: "{preset}-s{seed}"
grid:
  seed: [0, 1, 2, 3, 4]
  preset: [patch_strong_pool, patch_strong_shaped]
kwargs:
  hyperparams: results/shaped/ppo_shaped.yml
  total_timesteps: 1000000
  runs_dir: runs/shaped_1m
  eval_freq: 250000
  n_eval_episodes: 16
  eval_envs: 16
  checkpoint_freq: 250000
  torch_threads: 1
