# Short PPO run on TrackedSoftSoil-v0: the README's first command.
#   tracked-env train --config configs/ppo_quick.yaml
#   tracked-env evaluate --run runs/ppo_quick
# Keys and units: agents/config.py (timesteps are env steps summed over all envs).
env_id: TrackedSoftSoil-v0
env_kwargs:               # default env settings (soils included) except, in training only:
  failure_penalty: 30.0   # [-] reward on a failed segment (-10 by default); as configs/ppo.yaml
cost_penalty: 0.3         # [reward per unit cost] reward -= 0.3 * info['cost'] (training only)
n_envs: 8                 # SubprocVecEnv workers
n_timesteps: 300000       # [steps]
seed: 0
policy: MlpPolicy
policy_kwargs:
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: -2.3      # initial action std 0.10, as configs/ppo.yaml (docs/results.md)
normalize:
  norm_obs: true
  norm_reward: true
learning_rate: 3.0e-4     # [1/step]
n_steps: 256              # [steps per env] rollout of 8 x 256 = 2048 steps
batch_size: 256           # [steps]
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.01            # as configs/ppo.yaml
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 25000          # [steps]
n_eval_episodes: 30
save_freq: 100000         # [steps]
vec_env: subproc
torch_threads: 1
