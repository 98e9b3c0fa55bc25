# easy_ppo.yaml's learner with v1's two map views in its (flat) observation, 6361 inputs
# instead of 261: the comparison of docs/results.md ("Learned policies on TrackedTerrain-v1"),
# a shorter run since it learns little.
#   tracked-env train --config configs/terrain/easy_ppo_maps.yaml --seeds 0
base: easy_ppo.yaml
env_kwargs:
  map_radius_m: null        # the level's map view (60 m, 3 1/3 m per cell)
  near_map_radius_m: null   # and near map view (40 m, 2 m per cell)
n_timesteps: 2000000        # [steps]
