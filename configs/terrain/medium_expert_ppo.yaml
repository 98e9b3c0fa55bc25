# Expert-guided PPO on TrackedTerrainMedium-v1: easy_expert_ppo.yaml (behaviour cloning and a DAgger
# round from the information-matched planner, the vector and both map views, then 1M steps of
# PPO with a fixed cost penalty) on the Medium level.
#   tracked-env train --config configs/terrain/medium_expert_ppo.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/medium_expert_ppo
base: easy_expert_ppo.yaml
env_id: TrackedTerrainMedium-v1
