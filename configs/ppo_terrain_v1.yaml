# PPO on TrackedTerrainHard-v1 with an MLP on the flat observation (the vector entries, then
# the map view's cells / 255): the recipe whose training throughput docs/environment.md
# reports (benchmarks/bench_vector.py --ppo-config configs/ppo_terrain_v1.yaml). configs/ppo.yaml
# with these keys changed (keys and units: agents/config.py).
#   tracked-env train --config configs/ppo_terrain_v1.yaml
#   tracked-env evaluate --run runs/ppo_terrain_v1
base: ppo.yaml
env_id: TrackedTerrainHard-v1
env_kwargs:
  soils: null                 # the level's own palette (ppo.yaml's list is for the soft-soil env)
  observation_format: flat    # one float32 Box for the MLP
n_timesteps: 1000000          # [steps]
policy_kwargs: {net_arch: [128, 128]}
batch_size: 512               # [steps] 4 minibatches of the 32 x 64 rollout, 5 epochs: with 4364
n_epochs: 5                   # inputs, ppo.yaml's 256 x 10 epochs made the updates 80 % of the time
