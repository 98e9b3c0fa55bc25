# PPO with a fixed cost penalty on TrackedTerrainEasy-v1, from scratch (the results table's
# first cell, docs/results.md "Learned policies on TrackedTerrain-v1"): configs/ppo_terrain_v1.yaml
# (the dense MLP on the flat observation) on the Easy level, without the two map views: the
# vector alone (the pose, the goal, the 10 m local view of heights and soil), since with
# them (6361 inputs) the same learner was at 10 % after 3.2M steps and without them (261) at
# 70 % after 1.5M, four times as fast a step (docs/results.md).
#   tracked-env train --config configs/terrain/easy_ppo.yaml --seeds 0 1 2
#   tracked-env evaluate --run runs/easy_ppo
base: ../ppo_terrain_v1.yaml
env_id: TrackedTerrainEasy-v1
env_kwargs:
  map_radius_m: 0.0         # [m] no map view
  near_map_radius_m: 0.0    # [m] no near map view
cost_penalty: 0.3           # [reward per unit cost] reward -= 0.3 * info['cost'] (ppo.yaml's)
n_timesteps: 10000000       # [steps]
