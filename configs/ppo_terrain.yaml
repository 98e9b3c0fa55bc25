# A measured TrackedTerrain-v0 recipe that does NOT reach the terrain policy's targets
# (docs/results.md, "The terrain policy: what was tried"; kept so that the result can be
# reproduced): PPO-Lagrangian with a budget of 4 cost per episode (the planner's is about
# 3.7), started from a clone of the privileged planner (pretrain:) on the observation with
# the map's route hint (route_hint: the bearing of the coarse route 10 m ahead and its time
# to go). The clone fails within about 10 steps (immobilised: its speed command is off the
# planner's by 0.9 m/s RMS, which the ramp turns into 0.9 m/s² of acceleration), and PPO does not
# recover from it within 120k steps.
#   tracked-env train --config configs/ppo_terrain.yaml
#   tracked-env evaluate --run runs/ppo_terrain
base: ppo_lagrangian.yaml
env_id: TrackedTerrain-v0
env_kwargs:
  soils: null             # the terrain env's own palette (ppo.yaml's list is for v0)
  failure_penalty: 30.0   # [-] reward on a failed segment (training only)
  route_hint: true        # the map's route hint in the observation (docs/environment.md)
cost_limit: 4.0           # [cost per episode]
lagrangian: {update: pid, kp: 0.1, ki: 0.01, kd: 0.01, init: 0.0}   # [1/cost]
pretrain:
  expert: planner
  episodes: 600           # [episodes] planner demonstrations
  dagger_rounds: 1
  dagger_episodes: 200    # [episodes]
  dagger_beta: 0.5
  epochs: 50
  env_kwargs: {detour_check: planner}   # demonstrations on episodes with a safe route
n_envs: 8
vec_env: native          # the native vector env (trains as the 8 SubprocVecEnv workers it replaced did)
n_timesteps: 700000       # [steps]
learning_rate: 1.0e-4     # [1/step] fine-tuning the clone
policy_kwargs: {net_arch: [128, 128], log_std_init: -2.3}
ent_coef: 0.0
eval_freq: 100000         # [steps]
n_eval_episodes: 40
save_freq: 100000         # [steps]
