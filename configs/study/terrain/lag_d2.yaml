base: base.yaml
algo: ppo_lagrangian
cost_limit: 2.0            # [cost per episode] (the planner's is about 3.7 on the held-out set)
cost_penalty: 0.0         # [reward per unit cost] the budget replaces the fixed penalty
lagrangian: {update: pid, kp: 0.1, ki: 0.01, kd: 0.01, init: 0.0}   # [1/cost]
