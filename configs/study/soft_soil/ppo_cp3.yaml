# Return-cost study: PPO with a fixed reward penalty of 3 per unit cost (base.yaml).
base: base.yaml
algo: ppo
cost_penalty: 3          # [reward per unit cost] reward -= 3 * info['cost'] (training only)
