# PPO on TrackedSoftSoil-v1, where speed changes cost thrust (the rate-limited ramp,
# accel_max_m_s2 = 2 m/s^2): the recipe of the policy shipped in agents/pretrained/soft_soil_v1/.
#   tracked-env train --config configs/ppo_v1.yaml
#   tracked-env evaluate --run runs/ppo_v1
# configs/ppo.yaml (its training soils, failure penalty 30, cost penalty 0.3, 32 native envs
# x 64 steps, 1M steps) on the v1 env (keys and units: agents/config.py).
base: ppo.yaml
env_id: TrackedSoftSoil-v1
