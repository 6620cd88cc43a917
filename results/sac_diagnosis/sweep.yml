# 5 seeds of SAC extended_lowalpha at 30k env steps each (a diagnosis budget, a tenth of
# the preset's 3e5): nice -n 19 auv-gym sweep runs/sac_lowalpha_sweep --spec results/sac_diagnosis/sweep.yml --workers 5 --backend process
fn: baselines.sweep.tasks:train_run
key: "{algo}-{preset}-s{seed}"
grid:
  algo: [sac]
  preset: [extended_lowalpha]
  seed: [0, 1, 2, 3, 4]
kwargs:
  total_timesteps: 30000
  runs_dir: runs/sac_lowalpha
  eval_freq: 15000
  checkpoint_freq: 0
  n_eval_episodes: 16
  eval_envs: 16
  progress_bar: false
  tensorboard: false
