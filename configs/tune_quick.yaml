# A short search on TrackedSoftSoil-v0: the README's tune example (tracked-env tune).
#   tracked-env tune --config configs/tune_quick.yaml --trials 4
# configs/ppo_quick.yaml with 50k steps per trial and three searched keys (dotted keys ->
# distributions; agents/tune.py).
base: ppo_quick.yaml
n_timesteps: 50000        # [steps] per trial
eval_freq: 10000          # [steps] an evaluation (and a pruning decision) every 10k steps
n_eval_episodes: 20
save_freq: 1000000        # [steps] no checkpoints within a trial
search:
  learning_rate: {float: [1.0e-4, 1.0e-3], log: true}     # [1/step]
  ent_coef: {float: [1.0e-4, 0.05], log: true}
  policy_kwargs.log_std_init: {float: [-3.0, -0.5]}
