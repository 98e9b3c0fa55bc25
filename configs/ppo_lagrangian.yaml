# A constrained agent on TrackedSoftSoil-v0: PPO-Lagrangian with a cost budget (README,
# "A constrained agent"; agents/algos/). The hand-picked reference of configs/tune_lagrangian.yaml.
#   tracked-env train --config configs/ppo_lagrangian.yaml
# configs/ppo_quick.yaml (300k steps, the env's default soils) with these keys changed.
base: ppo_quick.yaml
algo: ppo_lagrangian
cost_limit: 1.0           # [cost per episode] below the shipped PPO policy's 1.77 (held-out)
cost_penalty: 0.0         # [reward per unit cost] the budget replaces the fixed penalty
lagrangian: {update: pid, kp: 0.1, ki: 0.01, kd: 0.01, init: 0.0}   # [1/cost] PID-Lagrangian
