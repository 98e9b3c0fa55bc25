# TrackedSoftSoil-v1 with configs/ppo.yaml's recipe and training soils (no soft Bekker loam):
# a row of docs/results.md's "PPO on TrackedSoftSoil-v1" table.
#   tracked-env train --config configs/study/soft_soil_v1/ppo_soils.yaml --seeds 0 1
base: ../../ppo.yaml
env_id: TrackedSoftSoil-v1
