# configs/ppo_v1.yaml (the shipped recipe) without the observation's thrust headroom entry: a
# row of docs/results.md's "PPO on TrackedSoftSoil-v1" table.
#   tracked-env train --config configs/study/soft_soil_v1/no_headroom.yaml --seeds 0 1
#   tracked-env evaluate --run runs/no_headroom --env-kwargs '{"observe_headroom": false}'
base: ../../ppo_v1.yaml
env_kwargs:
  observe_headroom: false
