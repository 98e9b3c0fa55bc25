# PPO on TrackedTerrainHard-v1 with an MLP on the flat observation (the vector entries, then
# the map views' cells / 255): the recipe whose training throughput docs/environment.md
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
n_envs: 64                    # 64 x 128: an 8192-step rollout, in 8 minibatches of 1024, 3 epochs
n_steps: 128                  # [steps per env] (Procgen's PPO takes 3 epochs of 8 minibatches); the
batch_size: 1024              # 6361 inputs make every pass costly: ppo.yaml's 256 x 10 epochs spent
n_epochs: 3                   # 80 % of the wall time in updates
torch_threads: 2              # [threads] the updates' matrix products on both cores
policy_kwargs:                # one dense layer of 64 over the 6361 inputs, shared by the actor and
  features_extractor_class: dense   # the critic (agents/extractors.py), then 128 units each
  net_arch: [128]
