# ppo_soils.yaml without the observation's thrust headroom entry (v0's 12 entries on v1's
# physics): a row of docs/results.md's "PPO on TrackedSoftSoil-v1" table.
#   tracked-env train --config configs/study/soft_soil_v1/ppo_soils_no_headroom.yaml --seeds 0 1 2
#   tracked-env evaluate --run runs/ppo_soils_no_headroom --env-kwargs '{"observe_headroom": false}'
base: ppo_soils.yaml
env_kwargs:
  observe_headroom: false
