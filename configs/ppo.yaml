# The default PPO run on TrackedSoftSoil-v0 (trains within 60 min on 2 CPU cores); its
# result is docs/results.md and the policy shipped in agents/pretrained/.
#   tracked-env train --config configs/ppo.yaml
#   tracked-env evaluate --run runs/ppo
# Keys and units: agents/config.py (timesteps are env steps summed over all envs).
env_id: TrackedSoftSoil-v0
env_kwargs:               # default env settings except these (training only; the evaluation
  failure_penalty: 30.0   # drops reward weights and soils): [-] reward on a failed segment,
                          # -30 instead of -10; training soils = the env's DEFAULT_SOILS
  soils:                  # plus wetter states of Kar's sand (cone index 70-95 kPa, weight 6) and
    - dry-sand            # Ehlert's loam (85-110 kPa, weight 2), where tight turns immobilise:
    - sandy-loam-15       # the policy must read the roll-in's thrust fraction before turning
    - sandy-loam-11-michigan  # hard (the evaluation keeps the env's default soils)
    - sandy-loam-23-michigan
    - clayey-soil-38
    - clayey-soil-55
    - lean-clay-32
    - snow-us
    - snow-sweden
    - kar-dry-sand
    - ehlert-sandy-loam
    - {soil: kar-dry-sand, name: kar-dry-sand-soft, ranges: {cone_index_pa: [90.0e3, 150.0e3]}}
    - {soil: ehlert-sandy-loam, name: ehlert-sandy-loam-soft, ranges: {cone_index_pa: [110.0e3, 170.0e3]}}
    # weight k draws an entry with the probability of k repeated entries (21 in all). The
    # shipped policy (agents/pretrained, commit 32f93db) was trained with the repeats
    # interleaved: same distribution, but not the same sequence of draws, so training this
    # file is no longer bit-identical to that run.
    - {soil: kar-dry-sand, name: kar-dry-sand-wet, ranges: {cone_index_pa: [70.0e3, 95.0e3]}, weight: 6}
    - {soil: ehlert-sandy-loam, name: ehlert-sandy-loam-wet, ranges: {cone_index_pa: [85.0e3, 110.0e3]}, weight: 2}
cost_penalty: 0.3         # [reward per unit cost] reward -= 0.3 * info['cost'] (training only)
n_envs: 32                # envs in the one native vector env (the shipped policy: 8 x 256;
                          # 32 x 64 is the same 2048-step rollout with a quarter of the policy
                          # forward passes, ~2x faster training: docs/environment.md)
n_timesteps: 1000000      # [steps] about 3-6 min (a 3M-step run without the entropy
                          # bonus drifted back to tight turns: docs/results.md)
seed: 0
algo: ppo                 # or ppo_lagrangian, with cost_limit and lagrangian: (agents/config.py)
policy: MlpPolicy
policy_kwargs:
  net_arch: [64, 64]
  activation_fn: tanh
  log_std_init: -2.3      # initial action std exp(-2.3) = 0.10: start near the initial mean
                          # (straight at mid speed) and learn to turn harder where it is safe
normalize:
  norm_obs: true
  norm_reward: true
learning_rate: 3.0e-4     # [1/step]
n_steps: 64               # [steps per env] rollout of 32 x 64 = 2048 steps
batch_size: 256           # [steps]
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.01            # entropy bonus: keeps the action spread (and so a gradient) near
                          # the go/no-go boundary
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 100000         # [steps]
n_eval_episodes: 50
save_freq: 250000         # [steps]
vec_env: native           # the native vector env (bit-identical training to subproc, faster)
torch_threads: 1
