base: base.yaml
algo: ppo
cost_penalty: 0.3         # [reward per unit cost] reward -= 0.3 * info['cost'] (training only)
