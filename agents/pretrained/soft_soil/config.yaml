# The shipped TrackedSoftSoil-v0 policy (tracked-env evaluate --pretrained [soft_soil]):
# the env it drives and the budget it was trained for (agents/policy.py: POLICY_KEYS).
# Trained with configs/ppo.yaml at commit 32f93db (1M steps, seed 0; docs/results.md):
# its training soils and reward weights are training-only (the evaluation drops them),
# so the env recorded here is the default one the evaluation runs.
env_id: TrackedSoftSoil-v0
env_kwargs: {}            # the env's defaults
algo: ppo                 # a fixed cost penalty (cost_penalty 0.3), no cost budget
cost_limit: null          # [cost per episode] none: set only for algo ppo_lagrangian
