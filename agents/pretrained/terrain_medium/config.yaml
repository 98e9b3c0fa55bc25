# The shipped TrackedTerrainMedium-v1 policy (tracked-env evaluate --pretrained terrain_medium): the
# env it drives and the budget it was trained for (agents/policy.py: POLICY_KEYS).
# Trained with configs/terrain/medium_ppo.yaml, seed 2 (2M steps; meta.json: its commit, steps
# and wall time), the best of the three seeds on the test split (docs/results.md, "Learned
# policies on TrackedTerrain-v1"). It falls far short of the level's target: 8.0 % success
# against the information-matched planner's 99.5 %, 87.5 % physical failures.
env_id: TrackedTerrainMedium-v1
env_kwargs:
  map_radius_m: 0.0         # [m] no map view: the pose, the goal and the 10 m local view
  near_map_radius_m: 0.0    # [m] no near map view
  observation_format: flat  # one float32 Box for the MLP
algo: ppo                   # a fixed cost penalty (cost_penalty 0.3), no cost budget
cost_limit: null            # [cost per episode] none: set only for algo ppo_lagrangian
