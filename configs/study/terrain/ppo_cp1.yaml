base: base.yaml
algo: ppo
cost_penalty: 1.0         # [reward per unit cost] reward -= 1 * info['cost'] (training only)
