# A search for the constrained agent: configs/ppo_lagrangian.yaml's learner and multiplier
# update, for validation success with mean validation episode cost <= cost_limit (1.0).
#   tracked-env tune --config configs/tune_lagrangian.yaml --trials 24 --baseline-trial
# Trials train 150k steps (half of ppo_lagrangian.yaml's budget); docs/results.md has the
# search that was run and its best config against the hand-picked one.
base: ppo_lagrangian.yaml
n_timesteps: 150000       # [steps] per trial
eval_freq: 25000          # [steps] an evaluation (and a pruning decision) every 25k steps
n_eval_episodes: 20
save_freq: 1000000        # [steps] no checkpoints within a trial
search:
  learning_rate: {float: [1.0e-4, 1.0e-3], log: true}     # [1/step]
  ent_coef: {float: [1.0e-4, 0.05], log: true}
  policy_kwargs.log_std_init: {float: [-3.0, -0.5]}
  lagrangian.kp: {float: [0.01, 1.0], log: true}          # [1/cost]
  lagrangian.ki: {float: [0.001, 0.1], log: true}         # [1/cost]
