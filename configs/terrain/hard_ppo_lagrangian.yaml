# PPO-Lagrangian with a cost budget on TrackedTerrainHard-v1, from scratch: easy_ppo_lagrangian.yaml
# (the vector observation, the PID-Lagrangian) on the Hard level, for hard_ppo.yaml's 1M steps.
#   tracked-env train --config configs/terrain/hard_ppo_lagrangian.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/hard_ppo_lagrangian --episodes 100
base: easy_ppo_lagrangian.yaml
env_id: TrackedTerrainHard-v1
cost_limit: 7.5             # [cost per episode] above the information-matched planner's 7.1 on
                            # Hard's first 100 test tasks: a policy that drives as it does meets it
n_timesteps: 1000000        # [steps]
