# PPO with a fixed cost penalty on TrackedTerrainEasy-v1 with the level's own observation: the
# Dict of the vector and both map views (the arena map view, the near map view of 40 m at
# 2 m), each view read by the agents layer's small CNN (configs/ppo_terrain_v1_cnn.yaml,
# agents/extractors.py grid_cnn), for the steps of the 3-hour budget: the learner that the
# 40 m bound asks for (docs/results.md, "Learned policies on TrackedTerrain-v1").
#   tracked-env train --config configs/terrain/easy_ppo_cnn.yaml --seeds 0 --jobs 1
#   tracked-env train --resume runs/easy_ppo_cnn        # after an interruption
#   tracked-env evaluate --run runs/easy_ppo_cnn
base: ../ppo_terrain_v1_cnn.yaml
env_id: TrackedTerrainEasy-v1
cost_penalty: 0.3           # [reward per unit cost] easy_ppo.yaml's
n_timesteps: 7000000        # [steps] 6536 s alone on Easy (1,072 steps/s); 666 steps/s on Hard
