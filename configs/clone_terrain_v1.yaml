# A behaviour clone of the planner on TrackedTerrainHard-v1 (flat observation, the dense MLP of
# ppo_terrain_v1.yaml), to measure what the rate-limited speed command does to a clone: the
# same run with and without the ramp, on episodes drawn and verified on the fly (the level's
# bank is built with the ramp, and refuses another accel_max_m_s2):
#   tracked-env train --config configs/clone_terrain_v1.yaml --name clone_ramp --env-kwargs '{"task_bank": null}'
#   tracked-env train --config configs/clone_terrain_v1.yaml --name clone_noramp --env-kwargs '{"task_bank": null, "accel_max_m_s2": Infinity}'
# The clone's success is its DAgger rounds' (beta 0: the clone drives every step, the planner
# labels the states it reaches): meta.json's pretrain rounds 1 and 2. PPO then runs one tiny
# rollout only, as a run must (keys and units: agents/config.py).
base: ppo_terrain_v1.yaml
n_envs: 2
n_steps: 16                 # [steps per env] one 32-step rollout after the pretraining
batch_size: 32
n_timesteps: 32             # [steps]
eval_freq: 1000000000       # [steps] no evaluation during the run
save_freq: 1000000000       # [steps]
pretrain:
  expert: planner
  episodes: 100             # expert demonstrations
  dagger_rounds: 2
  dagger_episodes: 50       # [episodes per round], the clone driving (beta 0)
  dagger_beta: 0.0
  epochs: 30
  jobs: 2
