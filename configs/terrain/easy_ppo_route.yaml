# PPO with a fixed cost penalty on TrackedTerrainEasy-v1 with the route hint on the prior map:
# easy_ppo.yaml's learner (no map views: the pose, the goal, the 10 m local view) and three
# more inputs, the bearing of the point 10 m ahead along the coarse route over the prior map
# (the map view's information, so the information-matched planner has it too) and its time
# to the goal (docs/environment.md, "Observation space", the route hint).
#   tracked-env train --config configs/terrain/easy_ppo_route.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/easy_ppo_route
base: easy_ppo.yaml
env_kwargs:
  route_hint: true          # route_map: prior is v1's default
