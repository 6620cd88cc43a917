fn: baselines.sweep.tasks:train_run
key: "{algo}-{preset}-s{seed}"
grid:
  algo: [sac, td3]
  preset: [paper, extended]
  seed: [0, 1, 2]
kwargs:
  runs_dir: runs/offpolicy300k
  eval_freq: 25000
  checkpoint_freq: 50000
  n_eval_episodes: 32
  eval_envs: 32
