# PPO with a fixed cost penalty on TrackedTerrainHard-v1, from scratch: easy_ppo.yaml's learner
# (the dense MLP without the two map views) on the Hard level, for 1M steps (Easy's
# validation success was flat from 1M to 10M steps, docs/results.md).
#   tracked-env train --config configs/terrain/hard_ppo.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/hard_ppo --baselines planner_matched planner
base: easy_ppo.yaml
env_id: TrackedTerrainHard-v1
n_timesteps: 1000000        # [steps]
