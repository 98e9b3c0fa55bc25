# The return-cost study on TrackedSoftSoil-v0 (docs/results.md): every variant trains this
# budget with configs/ppo_quick.yaml's learner, 3 seeds each:
#   tracked-env train --config configs/study/soft_soil/<variant>.yaml --seeds 0 1 2
#   tracked-env evaluate --run runs/<variant>
base: ../../ppo_quick.yaml
n_timesteps: 150000       # [steps] per run (the budget of configs/tune_lagrangian.yaml's trials)
eval_freq: 25000          # [steps]
n_eval_episodes: 20
save_freq: 50000          # [steps] checkpoints (tracked-env train --resume)
