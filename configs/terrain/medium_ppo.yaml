# PPO with a fixed cost penalty on TrackedTerrainMedium-v1, from scratch: easy_ppo.yaml's learner
# (the dense MLP without the two map views) on the Medium level, for 2M steps (Easy's
# validation success was flat from 1M to 10M steps, docs/results.md).
#   tracked-env train --config configs/terrain/medium_ppo.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/medium_ppo --baselines planner_matched planner
base: easy_ppo.yaml
env_id: TrackedTerrainMedium-v1
n_timesteps: 2000000        # [steps]
