"""Features extractors for TrackedTerrain-v1's large observations: :class:`GridCNNExtractor`
for Dict observations that hold grids, :class:`DenseExtractor` for the flat one.

SB3's ``CombinedExtractor`` (``MultiInputPolicy``'s default) treats only uint8 images as
images and flattens every other key, so the float32 grids of a Dict observation (such as
a local grid or a map view of heights [m] and soil fractions [-], channel first) would
reach the policy as long flat vectors that throw away which cells are neighbours.
GridCNNExtractor gives every 3-D Box key a small CNN of its own and passes
every other key through, flattened. A config names it ``policy_kwargs:
{features_extractor_class: grid_cnn, features_extractor_kwargs: {...}}``
(``tracked_env.agents.config.FEATURES_EXTRACTORS``; ``policy: MultiInputPolicy``).

The CNN of a grid of shape (C, H, W) [channels, cells, cells], with s = max(H, W):

1. a 5x5 convolution of stride 2 (padding 2: a side of n cells becomes ceil(n / 2)) as long
   as the larger side exceeds :data:`MAX_SIDE` cells: none for s <= 11, two for s in
   (22, 44] (33 -> 17 -> 9), three for s in (44, 88] (65 -> 33 -> 17 -> 9);
2. two 3x3 convolutions of stride 1 (padding 1: the side stays), so a 3x3 grid works too;
3. each convolution with ``cnn_channels`` output channels and a ReLU; then flatten and a
   Linear layer with a ReLU to ``cnn_features`` features.

The flatten (rather than a global pooling) keeps where in the egocentric grid a feature
is: an obstacle ahead and one behind the vehicle give different features.

``DenseExtractor`` (``features_extractor_class: dense``, ``policy: MlpPolicy``) is one dense
layer over the flattened observation, with the policy's activation, that the actor and the
critic share (SB3's ``share_features_extractor``); ``net_arch`` then sizes their own
layers above it. On TrackedTerrain-v1's flat observation (6,361 inputs, 6,100 of them the
two map views) the first layer is most of an MLP's cost: SB3's ``MlpPolicy`` gives the actor and
the critic a first layer each, so sharing one, as Procgen's and Atari's PPO share their
CNN, halves it.
"""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.preprocessing import get_flattened_obs_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from tracked_env.agents.config import DENSE_SCHEMA, GRID_CNN_SCHEMA
from tracked_env.config import validate

MAX_SIDE = 11
"""[cells] A grid's CNN halves it (stride-2 convolutions) until its larger side is at most
this many cells (the fine local grid's default side, which is not halved)."""

_DEFAULTS = {name: key.default for name, key in GRID_CNN_SCHEMA.items()}


class GridCNNExtractor(BaseFeaturesExtractor):
    """Features of a Dict observation: a CNN per 3-D Box key, the other keys flattened.

    The features are the keys' in the observation space's key order, concatenated:
    ``cnn_features`` per 3-D Box key (a grid, channel first), and the flattened size of
    every other key (a 1-D Box passes through as it is; SB3 has already one-hot encoded a
    discrete one). ``features_dim`` is their sum. The CNN's layers depend on the grid's
    size (the module docstring: stride-2 5x5 convolutions down to at most ``MAX_SIDE``
    cells a side, then two 3x3 ones).

    Args:
        observation_space: a non-empty ``gymnasium.spaces.Dict``.
        cnn_channels: output channels [feature maps] of every convolution, in [1, 256].
        cnn_features: features [-] each grid's CNN outputs (its Linear layer's width), in
            [1, 4096].

    ValueError for a space that is not a non-empty Dict; ConfigError (a ValueError) naming
    the argument, its unit and range for a bad ``cnn_channels`` or ``cnn_features``.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        cnn_channels: int = _DEFAULTS["cnn_channels"],
        cnn_features: int = _DEFAULTS["cnn_features"],
    ):
        opts = validate(
            {"cnn_channels": cnn_channels, "cnn_features": cnn_features}, GRID_CNN_SCHEMA, "GridCNNExtractor"
        )
        if not isinstance(observation_space, spaces.Dict) or not observation_space.spaces:
            raise ValueError(
                f"GridCNNExtractor: the observation space must be a non-empty Dict "
                f"(policy: MultiInputPolicy), got {observation_space!r}"
            )
        extractors, features = {}, 0
        for key, space in observation_space.spaces.items():
            if isinstance(space, spaces.Box) and len(space.shape) == 3:
                extractors[key] = _grid_cnn(space.shape, opts["cnn_channels"], opts["cnn_features"])
                features += opts["cnn_features"]
            else:
                extractors[key] = nn.Flatten()
                features += get_flattened_obs_dim(space)
        super().__init__(observation_space, features)
        self.extractors = nn.ModuleDict(extractors)

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        """The features, shape (batch, features_dim), of a batch of observations."""
        return th.cat([extractor(observations[key]) for key, extractor in self.extractors.items()], dim=1)


class DenseExtractor(BaseFeaturesExtractor):
    """Features of any observation: one dense layer over it, flattened, and an activation.

    Args:
        observation_space: a Box (or any space SB3 flattens).
        features: the layer's width [features], in [1, 4096] (``features_dim``).
        activation_fn: the activation's class (``sb3_policy_kwargs`` passes the policy's).

    ConfigError (a ValueError) naming the argument, its unit and range for a bad ``features``.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        features: int = DENSE_SCHEMA["features"].default,
        activation_fn: type[nn.Module] = nn.Tanh,
    ):
        width = validate({"features": features}, DENSE_SCHEMA, "DenseExtractor")["features"]
        super().__init__(observation_space, width)
        self.net = nn.Sequential(
            nn.Flatten(), nn.Linear(get_flattened_obs_dim(observation_space), width), activation_fn()
        )

    def forward(self, observations: th.Tensor) -> th.Tensor:
        """The features, shape (batch, features), of a batch of observations."""
        return self.net(observations)


def _grid_cnn(shape: tuple, channels: int, features: int) -> nn.Sequential:
    """The CNN of one grid of ``shape`` (C, H, W): the module docstring's layers."""
    layers, side, width = [], max(shape[1:]), shape[0]
    while side > MAX_SIDE:
        layers += [nn.Conv2d(width, channels, 5, stride=2, padding=2), nn.ReLU()]
        side, width = (side + 1) // 2, channels
    for _ in range(2):
        layers += [nn.Conv2d(width, channels, 3, padding=1), nn.ReLU()]
        width = channels
    convs = nn.Sequential(*layers, nn.Flatten())
    with th.no_grad():
        flat = convs(th.zeros(1, *shape)).shape[1]
    return nn.Sequential(*convs, nn.Linear(flat, features), nn.ReLU())
