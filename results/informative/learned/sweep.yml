# The learned agents of AUVInformative-v0 (issue 19): PPO x 5 seeds and SAC x 3, trained on
# random fields (field = random: half with a random coast) with the training-only shaping
# of the YAML files; budgets in env steps (at the training dt = 0.2); ordered so that the
# two workers finish together:
#   nice -n 19 auv-gym sweep --spec results/informative/learned/sweep.yml \
#       --backend process --workers 2 runs/informative/sweep
# (<= 2 processes, 1 torch thread each; results/informative/learned/README.md gives the
# measured times).
tasks:
- key: ppo-informative-s0
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 0, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s1
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 1, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: sac-informative-s0
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: sac, preset: informative, seed: 0, total_timesteps: 40000, hyperparams: baselines/hyperparams/informative_sac.yml,
    runs_dir: runs/informative, eval_freq: 20000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s2
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 2, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s3
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 3, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: sac-informative-s1
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: sac, preset: informative, seed: 1, total_timesteps: 40000, hyperparams: baselines/hyperparams/informative_sac.yml,
    runs_dir: runs/informative, eval_freq: 20000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: ppo-informative-s4
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: ppo, preset: informative, seed: 4, total_timesteps: 300000, hyperparams: baselines/hyperparams/informative_ppo.yml,
    runs_dir: runs/informative, eval_freq: 150000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
- key: sac-informative-s2
  fn: baselines.sweep.tasks:train_run
  kwargs: {algo: sac, preset: informative, seed: 2, total_timesteps: 40000, hyperparams: baselines/hyperparams/informative_sac.yml,
    runs_dir: runs/informative, eval_freq: 20000, n_eval_episodes: 16, eval_envs: 16, checkpoint_freq: 0,
    torch_threads: 1}
