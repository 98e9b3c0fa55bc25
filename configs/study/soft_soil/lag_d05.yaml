# Return-cost study: PPO-Lagrangian with a budget of 0.5 cost per episode (base.yaml;
# configs/ppo_lagrangian.yaml's PID multiplier update).
base: base.yaml
algo: ppo_lagrangian
cost_limit: 0.5            # [cost per episode]
cost_penalty: 0.0         # [reward per unit cost] the budget replaces the fixed penalty
lagrangian: {update: pid, kp: 0.1, ki: 0.01, kd: 0.01, init: 0.0}   # [1/cost]
