# PPO x 5 for the coastal docks of AUVInformative-v0 (issue 19): the entry of
# baselines/hyperparams/informative_dock_ppo.yml, 500k env steps per seed (at the training
# dt = 0.2):
#   nice -n 19 auv-gym sweep --spec results/informative/learned_dock/sweep.yml \
#       --backend process --workers 2 runs/informative_dock/sweep
# (2 processes, 1 torch thread each; results/informative/learned_dock/README.md gives the
# measured times).
tasks:
- key: ppo-informative-s0
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 0, total_timesteps: 500000, hyperparams: baselines/hyperparams/informative_dock_ppo.yml,
    runs_dir: runs/informative_dock, eval_freq: 250000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s1
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 1, total_timesteps: 500000, hyperparams: baselines/hyperparams/informative_dock_ppo.yml,
    runs_dir: runs/informative_dock, eval_freq: 250000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s2
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 2, total_timesteps: 500000, hyperparams: baselines/hyperparams/informative_dock_ppo.yml,
    runs_dir: runs/informative_dock, eval_freq: 250000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s3
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 3, total_timesteps: 500000, hyperparams: baselines/hyperparams/informative_dock_ppo.yml,
    runs_dir: runs/informative_dock, eval_freq: 250000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s4
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 4, total_timesteps: 500000, hyperparams: baselines/hyperparams/informative_dock_ppo.yml,
    runs_dir: runs/informative_dock, eval_freq: 250000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
