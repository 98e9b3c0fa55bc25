# Short PPO run on TrackedSoftSoil-v0: the README's first command.
#   tracked-env train --config configs/ppo_quick.yaml
#   tracked-env evaluate --run runs/ppo_quick
# configs/ppo.yaml with these keys changed (keys and units: agents/config.py).
base: ppo.yaml
env_kwargs:
  soils: null             # the env's default soils (null removes ppo.yaml's list); the
                          # training failure penalty of 30 stays
n_envs: 8                 # the rollout of the published quick-run numbers (8 x 256 = 2048
n_steps: 256              # steps; ppo.yaml now has 32 x 64)
n_timesteps: 300000       # [steps]
eval_freq: 25000          # [steps]
n_eval_episodes: 30
save_freq: 100000         # [steps]
