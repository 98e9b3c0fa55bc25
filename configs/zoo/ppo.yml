# RL Baselines3 Zoo hyperparameters for PPO on the tracked-env environments, keyed by env
# id (the Zoo's format). configs/ppo.yaml's values for TrackedSoftSoil-v0 (its 32 envs x 64
# steps run as 32 single envs here: the Zoo does not take a Gymnasium vector env), the
# shipped policy's 8 x 256, the same PPO settings for TrackedTerrain-v0, and
# configs/ppo_terrain_v1.yaml's for the TrackedTerrain-v1 levels.
#   pip install -e ".[train,zoo]"
#   python -m rl_zoo3.train --algo ppo --env TrackedSoftSoil-v0 --gym-packages tracked_env \
#       --conf-file configs/zoo/ppo.yml
# Units as in agents/config.py: timesteps are env steps summed over all envs, n_steps per env.
# The Zoo reports mean reward; `tracked-env evaluate --run` does not read its log folder.
TrackedSoftSoil-v0: &soft_soil
  env_wrapper:
    - tracked_env.agents.wrappers.CostPenalty:   # reward -= 0.3 * info['cost'] (cost_penalty)
        penalty: 0.3
  env_kwargs:
    failure_penalty: 30.0  # [-] reward on a failed segment; configs/ppo.yaml's training soils
                           # are left out here (the env's default soils)
  normalize: true
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  policy_kwargs: "dict(log_std_init=-2.3, net_arch=[64, 64], activation_fn=nn.Tanh)"
  learning_rate: !!float 3e-4
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5

# v1 (speed changes cost thrust) with v0's settings (configs/ppo_v1.yaml is ppo.yaml's recipe too)
TrackedSoftSoil-v1: *soft_soil

TrackedTerrain-v0:
  env_wrapper:
    - tracked_env.agents.wrappers.CostPenalty:
        penalty: 0.3
  env_kwargs:
    failure_penalty: 30.0
  normalize: true
  n_envs: 8
  n_timesteps: !!float 2e6  # a terrain step is ~20x a v0 step in wall time and episodes are longer
  policy: 'MlpPolicy'
  policy_kwargs: "dict(log_std_init=-2.3, net_arch=[128, 128], activation_fn=nn.Tanh)"
  learning_rate: !!float 3e-4
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5

# The TrackedTerrain-v1 levels: configs/ppo_terrain_v1.yaml's recipe (its 64 envs x 128 steps as
# 64 single envs, the shared dense layer named through importlib, which the Zoo's eval of
# policy_kwargs can reach), on the flat observation for the MLP (v1's default is the Dict one)
TrackedTerrainEasy-v1: &terrain_v1
  env_wrapper:
    - tracked_env.agents.wrappers.CostPenalty:
        penalty: 0.3
  env_kwargs:
    failure_penalty: 30.0
    observation_format: flat
  normalize: true
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  policy_kwargs: "dict(log_std_init=-2.3, net_arch=[128], activation_fn=nn.Tanh,
    features_extractor_class=importlib.import_module('tracked_env.agents.extractors').DenseExtractor,
    features_extractor_kwargs=dict(features=64, activation_fn=nn.Tanh))"
  learning_rate: !!float 3e-4
  n_steps: 128
  batch_size: 1024
  n_epochs: 3
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
TrackedTerrainMedium-v1: *terrain_v1
TrackedTerrainHard-v1: *terrain_v1
