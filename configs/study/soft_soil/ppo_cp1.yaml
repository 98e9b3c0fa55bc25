# Return-cost study: PPO with a fixed reward penalty of 1 per unit cost (base.yaml).
base: base.yaml
algo: ppo
cost_penalty: 1          # [reward per unit cost] reward -= 1 * info['cost'] (training only)
