# PPO-Lagrangian with a cost budget on TrackedTerrainMedium-v1, from scratch: easy_ppo_lagrangian.yaml
# (the vector observation, the PID-Lagrangian) on the Medium level, for medium_ppo.yaml's 2M steps.
#   tracked-env train --config configs/terrain/medium_ppo_lagrangian.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/medium_ppo_lagrangian
base: easy_ppo_lagrangian.yaml
env_id: TrackedTerrainMedium-v1
cost_limit: 5.5             # [cost per episode] above the information-matched planner's 4.9 on
                            # Medium's test split: a policy that drives as it does meets the budget
n_timesteps: 2000000        # [steps]
