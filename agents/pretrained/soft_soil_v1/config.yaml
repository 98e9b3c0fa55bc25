# The shipped TrackedSoftSoil-v1 policy (tracked-env evaluate --pretrained soft_soil_v1): the
# env it drives and the budget it was trained for (agents/policy.py: POLICY_KEYS).
# Trained with configs/ppo_v1.yaml (1M steps, seed 0; docs/results.md, "PPO on
# TrackedSoftSoil-v1"): its training soils and reward weights are training-only (the
# evaluation drops them), so the env recorded here is the default v1 the evaluation runs.
env_id: TrackedSoftSoil-v1
env_kwargs: {}            # v1's defaults (speed ramp, accel_max_m_s2 2, observe_headroom)
algo: ppo                 # a fixed cost penalty (cost_penalty 0.3), no cost budget
cost_limit: null          # [cost per episode] none: set only for algo ppo_lagrangian
