# Expert-guided PPO on TrackedTerrainEasy-v1: behaviour cloning and DAgger from the
# information-matched planner (agents/imitation.py), then PPO with a fixed cost penalty. The
# expert plans on the prior map views of the env it drives, so the learner's observation
# holds them: easy_ppo_maps.yaml's (the vector and both map views, 6361 inputs, flat).
#   tracked-env train --config configs/terrain/easy_expert_ppo.yaml --seeds 0 1 2 --jobs 1
#   tracked-env evaluate --run runs/easy_expert_ppo
base: easy_ppo_maps.yaml
pretrain:
  expert: planner_matched   # tracked_env.baselines, the matched planner (docs/environment.md)
  episodes: 300             # demonstrations (reset seeds drawn from the training range)
  dagger_rounds: 1          # a round in which the clone drives half the steps (beta 0.5)
  dagger_episodes: 100
  jobs: 2                   # [processes]
n_timesteps: 1000000        # [steps] of PPO after the pretraining
