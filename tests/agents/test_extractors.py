"""GridCNNExtractor (agents/extractors.py): its layers, features and gradients for grids of
3 to 65 cells and the key sets of TrackedTerrain-v1's Dict observation; PPO with
MultiInputPolicy on a small Dict env (learning, prediction, save and load); and the
config's ``features_extractor_class: grid_cnn`` from YAML to a trained run folder; and
DenseExtractor (``dense``): one layer, the policy's activation, shared by the actor and the
critic, trained by both losses."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from torch import nn

from tracked_env.agents.config import (
    FEATURES_EXTRACTORS,
    GRID_CNN_SCHEMA,
    load_ppo_config,
    validate_ppo_config,
)
from tracked_env.agents.extractors import MAX_SIDE, DenseExtractor, GridCNNExtractor
from tracked_env.agents.policy import PPOPolicy
from tracked_env.agents.train import create_model, sb3_policy_kwargs, train
from tracked_env.config import ConfigError

VECTOR = 7
"""Entries of the test observation's "vector" key."""


def _space(keys=("vector", "local", "map"), local=11, grid=33) -> spaces.Dict:
    """A Dict space like TrackedTerrain-v1's: a proprioceptive vector, a fine (2, local,
    local) grid of heights [m] and soil [-], a coarse (3, grid, grid) map of heights, soil
    and target, float32 and bounded."""
    all_keys = {
        "vector": spaces.Box(-1.0, 1.0, (VECTOR,), np.float32),
        "local": spaces.Box(
            np.full((2, local, local), [[[-2.0]], [[0.0]]], np.float32),
            np.full((2, local, local), [[[2.0]], [[1.0]]], np.float32),
        ),
        "map": spaces.Box(0.0, 1.0, (3, grid, grid), np.float32),
    }
    return spaces.Dict({k: all_keys[k] for k in keys})


def _batch(space: spaces.Dict, n: int, seed: int = 0) -> dict[str, th.Tensor]:
    space.seed(seed)
    return {k: th.as_tensor(np.stack([s.sample() for _ in range(n)])) for k, s in space.spaces.items()}


class TinyGrid(gym.Env):
    """A Dict-observation env of ``_space(keys, local, grid)``, HORIZON steps a episode
    (then truncated), a Box(-1, 1, (2,)) action; the reward asks the first action entry to
    be the local grid's mean height [m] (the vector's first entry without a local grid)."""

    HORIZON = 8
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def __init__(self, keys=("vector", "local", "map"), local=11, grid=33):
        self.observation_space = _space(tuple(keys), local, grid)

    def _observe(self):
        self._obs = {k: s.sample() for k, s in self.observation_space.spaces.items()}
        return self._obs

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.observation_space.seed(int(self.np_random.integers(2**31)))
        self.t = 0
        return self._observe(), {}

    def step(self, action):
        want = self._obs["local"][0].mean() if "local" in self._obs else self._obs["vector"][0]
        reward = -float((np.clip(action[0], -1, 1) - want) ** 2)
        self.t += 1
        return self._observe(), reward, False, self.t >= self.HORIZON, {}


# -- the extractor on its own -----------------------------------------------------------------


@pytest.mark.parametrize("side, strided", [(3, 0), (11, 0), (12, 1), (22, 1), (23, 2), (33, 2), (65, 3)])
def test_layers_follow_the_stride_rule(side, strided):
    extractor = GridCNNExtractor(_space(("local",), local=side))
    convs = [m for m in extractor.extractors["local"] if isinstance(m, nn.Conv2d)]
    assert [c.stride for c in convs] == [(2, 2)] * strided + [(1, 1)] * 2
    assert [c.kernel_size for c in convs] == [(5, 5)] * strided + [(3, 3)] * 2
    # the Linear layer sees the last feature map whole: ceil-halved `strided` times
    end = side
    for _ in range(strided):
        end = (end + 1) // 2
    assert end <= MAX_SIDE
    (linear,) = [m for m in extractor.extractors["local"] if isinstance(m, nn.Linear)]
    assert linear.in_features == GRID_CNN_SCHEMA["cnn_channels"].default * end**2


@pytest.mark.parametrize("keys", [("vector",), ("vector", "local"), ("vector", "local", "map")])
@pytest.mark.parametrize("local, grid", [(3, 3), (11, 33), (3, 65), (11, 11), (65, 3)])
def test_features_have_the_size_features_dim_tells(keys, local, grid):
    space = _space(keys, local, grid)
    extractor = GridCNNExtractor(space, cnn_channels=4, cnn_features=10)
    grids = len(keys) - 1
    assert extractor.features_dim == VECTOR + 10 * grids
    out = extractor(_batch(space, 5))
    assert out.shape == (5, extractor.features_dim) and out.dtype == th.float32
    assert th.isfinite(out).all()


def test_vector_passes_through_after_the_grid_features_in_key_order():
    space = _space()  # gymnasium sorts the keys: local, map, vector
    extractor = GridCNNExtractor(space, cnn_channels=4, cnn_features=10)
    obs = _batch(space, 3)
    out = extractor(obs)
    assert list(space.spaces) == ["local", "map", "vector"]
    assert th.equal(out[:, 20:], obs["vector"])
    assert (out[:, :20] >= 0).all()  # the CNNs end in a ReLU


def test_each_grid_feature_depends_on_its_own_grid_only():
    space = _space()
    extractor = GridCNNExtractor(space, cnn_channels=4, cnn_features=10)
    obs = _batch(space, 2)
    moved = {**obs, "map": obs["map"] + 0.5}
    a, b = extractor(obs), extractor(moved)
    assert th.equal(a[:, :10], b[:, :10]) and th.equal(a[:, 20:], b[:, 20:])
    assert not th.equal(a[:, 10:20], b[:, 10:20])


def test_gradients_reach_every_parameter():
    th.manual_seed(0)  # an initialisation whose ReLUs are not all dead on the batch
    space = _space(local=11, grid=33)
    extractor = GridCNNExtractor(space, cnn_channels=4, cnn_features=8)
    extractor(_batch(space, 16)).square().sum().backward()
    named = list(extractor.named_parameters())
    # a weight and a bias per layer: local 2 convolutions + Linear, map 4 convolutions + Linear
    assert len(named) == 2 * ((2 + 1) + (4 + 1))
    for name, p in named:
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_bad_arguments_and_spaces_are_refused():
    with pytest.raises(
        ConfigError, match=r"GridCNNExtractor: cnn_channels \[feature maps\] must be in \[1, 256\]"
    ):
        GridCNNExtractor(_space(), cnn_channels=0)
    with pytest.raises(ConfigError, match=r"cnn_features \[features per grid\] must be an integer"):
        GridCNNExtractor(_space(), cnn_features=2.5)
    with pytest.raises(ValueError, match="must be a non-empty Dict"):
        GridCNNExtractor(spaces.Box(-1.0, 1.0, (3,), np.float32))
    with pytest.raises(ValueError, match="must be a non-empty Dict"):
        GridCNNExtractor(spaces.Dict({}))


# -- the dense layer the actor and the critic share ----------------------------------------------


def _flat_ppo(activation="tanh", features=8, n_in=50):
    """PPO with MlpPolicy on a flat Box env of ``n_in`` entries, its policy_kwargs from a
    validated config naming ``dense``."""
    th.set_num_threads(1)
    space = spaces.Box(-1.0, 1.0, (n_in,), np.float32)
    env = make_vec_env(lambda: _FlatEnv(space), n_envs=2, seed=0)
    pk = validate_ppo_config(
        {
            "n_timesteps": 64,
            "policy_kwargs": {
                "features_extractor_class": "dense",
                "features_extractor_kwargs": {"features": features},
                "net_arch": [16],
                "activation_fn": activation,
            },
        },
        "x.yaml",
    )["policy_kwargs"]
    return PPO(
        "MlpPolicy",
        env,
        n_steps=32,
        batch_size=32,
        n_epochs=2,
        seed=0,
        device="cpu",
        policy_kwargs=sb3_policy_kwargs(pk),
    )


class _FlatEnv(gym.Env):
    """A flat Box observation; the reward asks the first action entry to be the observation's
    first entry; TinyGrid.HORIZON steps an episode."""

    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def __init__(self, space):
        self.observation_space = space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.observation_space.seed(int(self.np_random.integers(2**31)))
        self.t, self._obs = 0, self.observation_space.sample()
        return self._obs, {}

    def step(self, action):
        reward = -float((np.clip(action[0], -1, 1) - self._obs[0]) ** 2)
        self.t += 1
        self._obs = self.observation_space.sample()
        return self._obs, reward, False, self.t >= TinyGrid.HORIZON, {}


@pytest.mark.parametrize("activation, module", [("tanh", nn.Tanh), ("relu", nn.ReLU)])
def test_dense_is_one_layer_the_actor_and_the_critic_share(activation, module):
    policy = _flat_ppo(activation, features=8, n_in=50).policy
    ext = policy.features_extractor
    assert isinstance(ext, DenseExtractor) and ext.features_dim == 8
    assert (
        policy.share_features_extractor
        and policy.pi_features_extractor is policy.vf_features_extractor is ext
    )
    (linear,) = [m for m in ext.net if isinstance(m, nn.Linear)]
    assert (linear.in_features, linear.out_features) == (50, 8)
    assert isinstance(ext.net[-1], module)  # the policy's activation
    # above it, the actor's and the critic's own layers of net_arch [16] start from its 8 features
    assert (
        policy.mlp_extractor.policy_net[0].in_features == policy.mlp_extractor.value_net[0].in_features == 8
    )
    # parameters: the shared layer once, then each head: 8 -> 16 -> (2 means | 1 value), log_std 2
    assert (
        sum(p.numel() for p in policy.parameters())
        == (50 * 8 + 8) + 2 * (8 * 16 + 16) + (16 * 2 + 2) + (16 + 1) + 2
    )


def test_dense_layer_is_trained_by_the_value_loss_too():
    policy = _flat_ppo().policy
    obs = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, (4, 50)), dtype=th.float32)
    values, _, _ = policy.evaluate_actions(obs, th.zeros(4, 2))
    values.sum().backward()
    (linear,) = [m for m in policy.features_extractor.net if isinstance(m, nn.Linear)]
    assert linear.weight.grad is not None and linear.weight.grad.abs().sum() > 0
    assert all(p.grad is None for p in policy.mlp_extractor.policy_net.parameters())


def test_dense_learns_and_refuses_a_bad_width():
    model = _flat_ppo()
    before = model.policy.features_extractor.net[1].weight.clone()
    model.learn(128)
    assert not th.equal(before, model.policy.features_extractor.net[1].weight)
    with pytest.raises(ConfigError, match=r"DenseExtractor: features \[features\] must be in \[1, 4096\]"):
        DenseExtractor(spaces.Box(-1.0, 1.0, (3,), np.float32), features=0)
    with pytest.raises(
        ConfigError, match=r"features_extractor_kwargs \(dense\): features \[features\] must be in"
    ):
        validate_ppo_config(
            {
                "n_timesteps": 64,
                "policy_kwargs": {
                    "features_extractor_class": "dense",
                    "features_extractor_kwargs": {"features": 5000},
                },
            },
            "x.yaml",
        )


# -- PPO with MultiInputPolicy ------------------------------------------------------------------


def _ppo(keys=("vector", "local", "map"), local=11, grid=33, **kwargs):
    th.set_num_threads(1)
    env = make_vec_env(TinyGrid, n_envs=2, seed=0, env_kwargs={"keys": keys, "local": local, "grid": grid})
    return PPO(
        "MultiInputPolicy",
        env,
        n_steps=32,
        batch_size=32,
        n_epochs=2,
        seed=0,
        device="cpu",
        policy_kwargs={
            "features_extractor_class": GridCNNExtractor,
            "features_extractor_kwargs": {"cnn_channels": 4, "cnn_features": 16},
            "net_arch": [16],
        },
        **kwargs,
    )


@pytest.mark.parametrize(
    "keys, local, grid", [(("vector", "local", "map"), 11, 33), (("vector", "local"), 3, 3)]
)
def test_ppo_learns_and_predicts(keys, local, grid):
    model = _ppo(keys, local, grid)
    assert isinstance(model.policy.features_extractor, GridCNNExtractor)
    before = {k: v.clone() for k, v in model.policy.features_extractor.state_dict().items()}
    model.learn(320)
    assert model.num_timesteps == 320
    after = model.policy.features_extractor.state_dict()
    assert all(not th.equal(before[k], after[k]) for k in before)  # PPO's updates reach every layer
    env = TinyGrid(keys, local, grid)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and env.action_space.contains(action)
    batch = {k: np.stack([v, v, v]) for k, v in obs.items()}
    assert model.predict(batch, deterministic=True)[0].shape == (3, 2)


def test_ppo_saves_and_loads(tmp_path):
    model = _ppo()
    model.learn(64)
    model.save(tmp_path / "model.zip")
    loaded = PPO.load(tmp_path / "model.zip", device="cpu")
    assert isinstance(loaded.policy.features_extractor, GridCNNExtractor)
    assert loaded.policy_kwargs["features_extractor_kwargs"] == {"cnn_channels": 4, "cnn_features": 16}
    obs, _ = TinyGrid().reset(seed=2)
    assert np.array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    for k, v in model.policy.state_dict().items():
        assert th.equal(loaded.policy.state_dict()[k], v), k


# -- the config's name for it -------------------------------------------------------------------


def _cfg(policy_kwargs, **keys):
    return validate_ppo_config(
        {"n_timesteps": 64, "policy": "MultiInputPolicy", "policy_kwargs": policy_kwargs, **keys}, "x.yaml"
    )


def test_every_config_name_resolves_to_an_extractor():
    classes = {"grid_cnn": GridCNNExtractor, "dense": DenseExtractor}
    assert set(FEATURES_EXTRACTORS) == set(classes)
    for name in FEATURES_EXTRACTORS:
        pk = _cfg({"features_extractor_class": name})["policy_kwargs"]
        assert sb3_policy_kwargs(pk)["features_extractor_class"] is classes[name]


def test_grid_cnn_from_the_config_builds_the_policy(tmp_path):
    cfg = _cfg(
        {
            "net_arch": [16],
            "features_extractor_class": "grid_cnn",
            "features_extractor_kwargs": {"cnn_channels": 6},
        },
        n_steps=32,
        batch_size=32,
    )
    # the resolved config holds every extractor option (the schema's defaults filled in)
    assert cfg["policy_kwargs"]["features_extractor_kwargs"] == {
        "cnn_channels": 6,
        "cnn_features": GRID_CNN_SCHEMA["cnn_features"].default,
    }
    model = create_model(cfg, make_vec_env(TinyGrid, n_envs=2, seed=0), tmp_path, verbose=0)
    extractor = model.policy.features_extractor
    assert isinstance(extractor, GridCNNExtractor)
    assert extractor.extractors["local"][0].out_channels == 6
    assert extractor.features_dim == VECTOR + 2 * GRID_CNN_SCHEMA["cnn_features"].default


def test_without_a_name_the_policy_keeps_sb3s_default_extractor():
    cfg = validate_ppo_config({"n_timesteps": 64}, "x.yaml")
    assert cfg["policy"] == "MlpPolicy"
    assert cfg["policy_kwargs"]["features_extractor_class"] is None
    assert cfg["policy_kwargs"]["features_extractor_kwargs"] == {}
    assert "features_extractor_class" not in sb3_policy_kwargs(cfg["policy_kwargs"])


@pytest.mark.parametrize(
    "policy_kwargs, keys, message",
    [
        (
            {"features_extractor_class": "nature_cnn"},
            {},
            "x.yaml: policy_kwargs: features_extractor_class [-] must be one of 'grid_cnn', 'dense', "
            "got 'nature_cnn'",
        ),
        (
            {"features_extractor_kwargs": {"cnn_channels": 8}},
            {},
            "x.yaml: policy_kwargs: features_extractor_kwargs need a features_extractor_class, "
            "one of grid_cnn, dense",
        ),
        (
            {"features_extractor_class": "grid_cnn", "features_extractor_kwargs": {"channels": 8}},
            {},
            "x.yaml: policy_kwargs: features_extractor_kwargs (grid_cnn): unknown key(s) channels; "
            "allowed keys: cnn_channels, cnn_features",
        ),
        (
            {"features_extractor_class": "grid_cnn", "features_extractor_kwargs": {"cnn_features": 0}},
            {},
            "x.yaml: policy_kwargs: features_extractor_kwargs (grid_cnn): cnn_features [features per grid] "
            "must be in [1, 4096], got 0",
        ),
        (
            {},
            {"algo": "ppo_lagrangian", "cost_limit": 1.0},
            "x.yaml: policy: MultiInputPolicy needs algo: ppo",
        ),
    ],
)
def test_config_errors_name_the_key_and_the_valid_values(policy_kwargs, keys, message):
    with pytest.raises(ConfigError) as err:
        _cfg(policy_kwargs, **keys)
    assert message in str(err.value)


def test_the_defaults_are_fresh_objects():
    cfg = validate_ppo_config({"n_timesteps": 64}, "x.yaml")
    cfg["policy_kwargs"]["net_arch"].append(8)
    cfg["policy_kwargs"]["features_extractor_kwargs"]["cnn_channels"] = 8
    again = validate_ppo_config({"n_timesteps": 64}, "x.yaml")["policy_kwargs"]
    assert again["net_arch"] == [64, 64] and again["features_extractor_kwargs"] == {}


YAML = """\
env_id: {env_id}
n_envs: 2
vec_env: dummy
n_timesteps: 128
n_steps: 32
batch_size: 32
n_epochs: 1
eval_freq: 64
n_eval_episodes: 1
save_freq: 64
policy: MultiInputPolicy
policy_kwargs:
  net_arch: [16]
  features_extractor_class: grid_cnn
  features_extractor_kwargs: {{cnn_channels: 4, cnn_features: 8}}
"""


@pytest.fixture
def tiny_grid_id():
    env_id = "TinyGridTest-v0"
    gym.register(env_id, entry_point=TinyGrid)
    yield env_id
    del gym.registry[env_id]


def test_a_yaml_config_trains_and_the_run_folder_loads(tmp_path, tiny_grid_id):
    path = tmp_path / "grid.yaml"
    path.write_text(YAML.format(env_id=tiny_grid_id))
    assert load_ppo_config(path)["policy_kwargs"]["features_extractor_kwargs"] == {
        "cnn_channels": 4,
        "cnn_features": 8,
    }
    run_dir, status = train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
    assert status == "completed"
    assert json.loads((run_dir / "meta.json").read_text())["timesteps"] == 128
    assert list(np.load(run_dir / "eval" / "evaluations.npz")["timesteps"]) == [64, 128]
    policy = PPOPolicy.from_dir(run_dir)  # the model and the VecNormalize statistics of Dict observations
    assert isinstance(policy.model.policy.features_extractor, GridCNNExtractor)
    obs, _ = TinyGrid().reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == (2,)
