# Shaped vs unshaped PPO-patch (tier (b), 0.4 v) on the same pool of training missions, 5 seeds each,
# 200k env steps per run (1/15 of the preset's 3M). Run from the repository root:
#   nice -n 19 auv-gym sweep runs/sweep-shaped-currents --spec results/shaped/sweep_currents.yml --backend process --workers 2
# (seed-major order: the two arms' seeds alternate, so a sweep stopped early leaves them even)
fn: baselines.sweep.tasks:train_run
key: "{preset}-s{seed}"
grid:
  seed: [0, 1, 2, 3, 4]
  preset: [patch_pool, patch_shaped]
kwargs:
  hyperparams: results/shaped/ppo_shaped.yml
  total_timesteps: 200000
  runs_dir: runs/shaped
  eval_freq: 50000
  n_eval_episodes: 16
  eval_envs: 16
  checkpoint_freq: 100000
  torch_threads: 1
