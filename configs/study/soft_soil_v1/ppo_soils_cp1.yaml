# ppo_soils.yaml with a cost penalty of 1.0 instead of 0.3 [reward per unit cost]: a row of
# docs/results.md's "PPO on TrackedSoftSoil-v1" table.
base: ppo_soils.yaml
cost_penalty: 1.0
