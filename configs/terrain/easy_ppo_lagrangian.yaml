# PPO-Lagrangian with a cost budget on TrackedTerrainEasy-v1, from scratch: easy_ppo.yaml (the
# vector observation, no map views) with the fixed penalty replaced by the PID-Lagrangian of
# configs/ppo_lagrangian.yaml.
#   tracked-env train --config configs/terrain/easy_ppo_lagrangian.yaml --seeds 0 1 2
#   tracked-env evaluate --run runs/easy_ppo_lagrangian
base: easy_ppo.yaml
algo: ppo_lagrangian
cost_limit: 3.0             # [cost per episode] above the information-matched planner's 2.6 on
                            # Easy's test split (0.089 a step x 28.8 steps): a policy that drives
                            # as it does meets the budget
cost_penalty: 0.0           # [reward per unit cost] the budget replaces the fixed penalty
lagrangian: {update: pid, kp: 0.1, ki: 0.01, kd: 0.01, init: 0.0}   # [1/cost]
