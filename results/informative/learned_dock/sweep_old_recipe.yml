# PPO seeds 1-4 of the unchanged recipe of results/informative/learned (its sweep.yml
# entries, baselines/hyperparams/informative_ppo.yml, 300k env steps), retrained because
# that session's runs were not kept; with its shipped seed 0 they are that session's 5
# seeds (the in-training evaluations repeat that session's numbers), here scored with the
# docking law (scripts/eval_informative_docking.py):
#   nice -n 19 auv-gym sweep --spec results/informative/learned_dock/sweep_old_recipe.yml \
#       --backend process --workers 2 runs/informative_old/sweep
tasks:
- key: ppo-informative-s1
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 1, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative_old, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s2
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 2, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative_old, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s3
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 3, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative_old, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s4
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 4, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative_old, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
