# PPO on TrackedTerrain-v0 with a two-stage curriculum (docs/results.md, "The terrain policy"):
# first easy terrain (goals 20-40 m, no ridge or hollow, hills to 10 deg), then the default
# terrain; the route hint (the bearing of the map's coarse route 10 m ahead and its time to go)
# in the observation, observations left unnormalised (the soil-class channel under
# VecNormalize slowed learning on the easy terrain: 27.5 % against 87.5 % at 300k steps).
# Measured: it does NOT reach the terrain policy's targets: 1-5.5 % held-out success over the
# terrain return-cost study's variants, against the planner's 100 % (docs/results.md).
#   tracked-env train --config configs/ppo_terrain_curriculum.yaml
#   tracked-env evaluate --run runs/ppo_terrain_curriculum
base: ppo.yaml
env_id: TrackedTerrain-v0
env_kwargs:
  soils: null             # the terrain env's own palette (ppo.yaml's list is for v0)
  failure_penalty: 30.0   # [-] reward on a failed segment (training only)
  route_hint: true        # the map's route hint in the observation (docs/environment.md)
curriculum:               # stages before the config's env (agents/config.py CURRICULUM_STAGE_SCHEMA)
  - n_timesteps: 200000   # [steps] easy terrain
    env_kwargs:
      goal_distance_m: [20.0, 40.0]      # [m]
      features_per_episode: 0            # no ridge or hollow across the start-goal line
      terrain_config: {max_slope_deg: 10.0}   # [deg] gentle hills
n_timesteps: 400000       # [steps] in all: 200k easy, then 200k on the default terrain
n_envs: 8
vec_env: dummy            # the measured runs' (native: 1.26x the steps/s, but float64 rewards move the policy by rounding; docs/environment.md)
n_steps: 256              # [steps per env] rollout of 8 x 256 = 2048 steps
policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
normalize: {norm_obs: false, norm_reward: true}
eval_freq: 50000          # [steps] on the default terrain (the config's env)
n_eval_episodes: 40
save_freq: 50000          # [steps] checkpoints (tracked-env train --resume)
