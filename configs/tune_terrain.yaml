# Hyperparameter search for PPO on TrackedTerrain-v0 (tracked-env tune; agents/tune.py).
#   tracked-env tune --config configs/tune_terrain.yaml --trials 20 --baseline-trial
#   tracked-env train --config runs/tune/tune_terrain/best.yaml     # the best trial's config
# configs/ppo.yaml's recipe (the hand-picked config; --baseline-trial runs it as trial 0) on
# the terrain env, with a search: block of dotted keys -> distributions. Each trial trains
# n_timesteps and is scored on 100 validation episodes (reset seeds 1500000..), never on
# the held-out evaluation set.
base: ppo.yaml
env_id: TrackedTerrain-v0
env_kwargs:
  soils: null             # the terrain env's own soil palette (ppo.yaml's list is for v0)
n_timesteps: 200000       # [steps] per trial
eval_freq: 40000          # [steps] an evaluation (and a pruning decision) every 40k steps
n_eval_episodes: 20
save_freq: 1000000        # [steps] no checkpoints within a trial
vec_env: native          # the native vector env (trains as the 8 SubprocVecEnv workers it replaced did)
n_envs: 8                 # envs x steps per rollout (the 8 x 256 of the search's earlier trials;
n_steps: 256              # ppo.yaml's 32 x 64 is for TrackedSoftSoil-v0)
search:
  learning_rate: {float: [1.0e-4, 1.0e-3], log: true}     # [1/step]
  ent_coef: {float: [1.0e-4, 0.05], log: true}
  policy_kwargs.log_std_init: {float: [-3.0, -0.5]}        # initial action std exp(.)
  gamma: {categorical: [0.98, 0.99, 0.995]}
  n_epochs: {int: [5, 15]}
  clip_range: {categorical: [0.1, 0.2, 0.3]}
  cost_penalty: {float: [0.0, 1.0]}                        # [reward per unit cost]
  env_kwargs.failure_penalty: {float: [10.0, 50.0]}        # [-] reward on a failed segment
