# The return-cost study at 1M steps per run (docs/results.md, "Return-cost study"):
# configs/study/soft_soil/ppo_cp0.yaml trained for 1M steps instead of 150k.
#   tracked-env train --config configs/study/soft_soil_1m/ppo_cp0.yaml --seeds 0 1 2
#   tracked-env train --resume runs/ppo_cp0      # continue a stopped run (each unfinished seed)
base: ../soft_soil/ppo_cp0.yaml
n_timesteps: 1000000      # [steps]
eval_freq: 100000         # [steps]
save_freq: 100000         # [steps] checkpoints, so that a stopped run resumes (--resume above)
