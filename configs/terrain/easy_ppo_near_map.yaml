# easy_ppo.yaml's learner with a coarse near map view that turns with the vehicle: the prior
# map within 40 m (forward and sideways) at 4 m per cell, 21 x 21 nodes of height and soil
# class (1139 inputs instead of 261). Without any map view the learner sees 10 m ahead, and a
# planner that knows the true terrain only that far reaches 74.5 % of Easy's test tasks; at
# 40 m it reaches 99.0 % (benchmarks/planner_horizon.py, docs/results.md "Learned policies
# on TrackedTerrain-v1"). The level's own views (the arena-frame map at 3 1/3 m and the
# near one at 2 m, 6361 inputs) learnt slowly with this MLP.
#   tracked-env train --config configs/terrain/easy_ppo_near_map.yaml --seeds 0 1 2
#   tracked-env evaluate --run runs/easy_ppo_near_map
base: easy_ppo.yaml
env_kwargs:
  map_frame: vehicle          # the views turn and move with the vehicle (rows forward)
  near_map_radius_m: 40.0     # [m] the near map view's reach
  near_map_resolution_m: 4.0  # [m] per cell
