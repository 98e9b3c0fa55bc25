# Short PPO run on TrackedSoftSoil-v1: the README's first command.
#   tracked-env train --config configs/ppo_quick_v1.yaml
#   tracked-env evaluate --run runs/ppo_quick_v1
# configs/ppo_quick.yaml (300k steps, 8 envs x 256 steps, the env's default soils; the
# quick run on TrackedSoftSoil-v0) on v1, where speed changes cost thrust.
base: ppo_quick.yaml
env_id: TrackedSoftSoil-v1
