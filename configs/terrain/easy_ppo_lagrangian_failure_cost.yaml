# PPO-Lagrangian with a budget that failing cannot dodge, on TrackedTerrainEasy-v1:
# easy_ppo_lagrangian.yaml with failure_cost: to_time_limit (agents/wrappers.py FailureCost):
# in training a step that ends its episode in a failure or an exit costs 1 more for each step
# left to the 200-step limit, so ending an episode early never costs less than driving on.
#   tracked-env train --config configs/terrain/easy_ppo_lagrangian_failure_cost.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/easy_ppo_lagrangian_failure_cost
base: easy_ppo_lagrangian.yaml
failure_cost: to_time_limit
cost_limit: 6.0             # [cost per episode, failures at the steps left] the information-matched
                            # planner's 2.4 on Easy's test split and 2 % of the episodes failing
                            # in their first steps (0.02 x 190)
n_timesteps: 10000000       # [steps] easy_ppo_lagrangian.yaml's
