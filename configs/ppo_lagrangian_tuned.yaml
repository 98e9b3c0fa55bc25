# The constrained agent tuned by configs/tune_lagrangian.yaml (24 trials; docs/results.md,
# "Hyperparameter search"): its best trial (1), trained like the trials; the resolved config
# equals the search's exported best.yaml.
#   tracked-env train --config configs/ppo_lagrangian_tuned.yaml --seeds 1 2 3
base: ppo_lagrangian.yaml
n_timesteps: 150000       # [steps] the trials' budget
eval_freq: 25000          # [steps]
n_eval_episodes: 20
save_freq: 1000000        # [steps]
learning_rate: 0.00035384535909065536     # [1/step]
ent_coef: 0.008516764670113516
policy_kwargs: {log_std_init: -1.4930915598208903}
lagrangian: {kp: 0.1229607110732571, ki: 0.00703573702872215}   # [1/cost]
