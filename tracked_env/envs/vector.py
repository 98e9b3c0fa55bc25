"""The native vector env of ``TrackedSoftSoil-v0``: N episodes stepped in one compiled call.

    envs = gymnasium.make_vec("TrackedSoftSoil-v0", num_envs=256,
                              vectorization_mode="vector_entry_point", noise_std=0.02)
    obs, infos = envs.reset(seed=0)                  # env k: the single env's reset(seed=0 + k)
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())

Every keyword of the single env (``tracked_env.envs.config.ENV_SCHEMA``) is validated the
same way; ``render_mode`` must be None (render a single env instead). The step is the single
env's own (``tracked_env.envs.vector_step``), run for all envs in parallel threads, so env
k follows exactly the trajectory of a single env reset with ``seed + k`` under the same
actions (tests/envs/test_vector_env.py).

Autoreset: ``AutoresetMode.SAME_STEP`` (``metadata["autoreset_mode"]``; what SB3 expects).
A step that ends env k's episode resets it at once: ``obs[k]`` is the new episode's first
observation, ``infos["final_obs"][k]`` the last one of the old episode and
``infos["final_info"]`` (a dict of arrays, masked by ``infos["_final_info"]``) its last
step's info; the top-level info of env k then holds only the reset's ``soil``. This is what
``gymnasium.vector.SyncVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)`` over
single envs gives.

``infos`` of a step, each key with its ``_key`` mask (True where the env has it):
``reward_terms`` (a dict of arrays: progress, time, success, failure), ``cost``,
``is_success``, ``failure`` (None or the reason), ``outcome``, ``soil``, ``energy_j`` [J],
``speed_m_s`` [m/s], ``curvature_1_m`` [1/m]; the single env's ``verdict`` is left out
(build it per env from a single env if needed). ``max_episode_steps`` (which
``gymnasium.make_vec`` passes from the registration, as ``gymnasium.make``'s ``TimeLimit``)
truncates an episode after that many steps.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tracked_env.config import ConfigError
from tracked_env.envs import vector_step as V
from tracked_env.envs.config import EnvConfig
from tracked_env.envs.observation import bounds
from tracked_env.envs.soils import WHERE
from tracked_env.physics.solver import REASONS

_STEP_KEYS = ("cost", "is_success", "failure", "outcome", "soil", "energy_j", "speed_m_s",
              "curvature_1_m")
_TERMS = (("progress", V.R_PROGRESS), ("time", V.R_TIME), ("success", V.R_SUCCESS_TERM),
          ("failure", V.R_FAILURE_TERM))
_OUTCOMES = np.array((*V.OUTCOME_CODES, None), dtype=object)  # code -1: the last, None
_FAILURES = np.array((None, *REASONS), dtype=object)  # kernel reason code -> info["failure"]


class TrackedSoftSoilVectorEnv(VectorEnv):
    """``num_envs`` TrackedSoftSoil-v0 episodes stepped together (see the module doc).

    Args:
        num_envs: number of envs N, >= 1.
        render_mode: None (rendering is the single env's).
        max_episode_steps: truncate an episode after this many steps [segments] (None: only
            the env's own ``max_steps``), as ``gymnasium.make``'s ``TimeLimit`` does.
        **config: the single env's keywords (``ENV_SCHEMA``), validated as there.

    ``config`` is the validated ``EnvConfig``; ``soils[k]`` and ``goals[k]`` are env k's
    episode soil and goal (x, y) [m].
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None,
                 max_episode_steps: int | None = None, **config):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"{WHERE}: num_envs [envs] must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ConfigError(f"{WHERE}: the vector env does not render: render_mode must be "
                              f"None, got {render_mode!r} (render a single env instead)")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or not isinstance(max_episode_steps, int)
                                              or max_episode_steps < 1):
            raise ConfigError(f"{WHERE}: max_episode_steps [segments] must be None or an "
                              f"integer >= 1, got {max_episode_steps!r}")
        self.config = EnvConfig.from_kwargs(**config)
        self.num_envs = num_envs
        self.render_mode = None
        self.max_episode_steps = max_episode_steps
        low, high = bounds(self.config.observe_soil)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.single_observation_space = spaces.Box(np.array(low, np.float32),
                                                   np.array(high, np.float32), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._batch = V.SoftSoilBatch(self.config, num_envs)
        self._rngs = [seeding.np_random()[0] for _ in range(num_envs)]
        self._started = False

    @property
    def soils(self) -> list:
        """Each env's episode ``Soil``."""
        return list(self._batch.soils)

    @property
    def goals(self) -> np.ndarray:
        """(N, 2) goal positions (x, y) [m] of the envs' episodes."""
        return self._batch.state[:, V.S_GX:V.S_GY + 1].copy()

    def reset(self, *, seed=None, options=None):
        """Reset all envs (or those of ``options["reset_mask"]``, a bool array (N,)).

        ``seed``: None, an int s (env k seeded with s + k) or a list of N ints/None.
        ``options``: the single env's (``soil``, ``goal``) for every env reset, plus
        ``reset_mask``. Returns (obs (N, obs), infos with ``soil``)."""
        n = self.num_envs
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        mask = np.ones(n, bool) if mask is None else np.asarray(mask, dtype=bool)
        if mask.shape != (n,):
            raise ValueError(f"reset option reset_mask must be a bool array of shape ({n},), "
                             f"got shape {mask.shape}")
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + k for k in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset seed: a list needs {n} seeds (one per env), got {len(seeds)}")
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        for k in np.flatnonzero(mask):
            if seeds[k] is not None or not self._started:
                self._rngs[k] = seeding.np_random(seeds[k])[0]
            self._batch.reset_slot(int(k), self._rngs[k], options)
        self._started = True
        soil = np.array([s.name if s is not None else None for s in self._batch.soils], dtype=object)
        infos = {"soil": np.where(mask, soil, None), "_soil": mask.copy()}
        return self._batch.obs.copy(), infos

    def step(self, actions):
        """Step every env (see the module doc for the autoreset and the infos)."""
        batch = self._batch
        batch.step(actions, self._rngs, parallel=True)
        res = batch.results
        rewards = res[:, V.R_REWARD].copy()
        terminated = res[:, V.R_TERMINATED] == 1.0
        truncated = res[:, V.R_TRUNCATED] == 1.0
        if self.max_episode_steps is not None:
            truncated |= batch.state[:, V.S_STEPS] >= self.max_episode_steps
        infos = self._step_infos()
        done = terminated | truncated
        if done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for k in np.flatnonzero(done):
                final_obs[k] = batch.obs[k].copy()
            final_info = _masked(infos, done)
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
            for key in [k for k in infos if not k.startswith(("_", "final"))]:
                _blank(infos, key, done)  # the top level keeps only the reset's soil
                if not infos[f"_{key}"].any():  # no env has it: left out, as gymnasium does
                    del infos[key], infos[f"_{key}"]
            soil = infos.setdefault("soil", np.full(self.num_envs, None, dtype=object))
            for k in np.flatnonzero(done):
                batch.reset_slot(int(k), self._rngs[k])
                soil[k] = batch.soils[k].name
            infos["_soil"] = np.ones(self.num_envs, bool)
        return batch.obs.copy(), rewards, terminated, truncated, infos

    def _step_infos(self) -> dict:
        res, n = self._batch.results, self.num_envs
        everyone = np.ones(n, bool)
        outcome = res[:, V.R_OUTCOME].astype(int)
        reason = self._batch.verdicts[:, V.K.O_REASON].astype(int)
        terms = {}
        for key, slot in _TERMS:
            terms[key], terms[f"_{key}"] = res[:, slot].copy(), everyone.copy()
        infos = {"reward_terms": terms, "cost": res[:, V.R_COST].copy(),
                 "is_success": res[:, V.R_SUCCESS] == 1.0, "failure": _FAILURES[reason],
                 "outcome": _OUTCOMES[outcome],
                 "soil": np.array([s.name for s in self._batch.soils], dtype=object),
                 "energy_j": res[:, V.R_ENERGY].copy(), "speed_m_s": res[:, V.R_SPEED].copy(),
                 "curvature_1_m": res[:, V.R_KAPPA].copy()}
        infos["_reward_terms"] = everyone.copy()
        for key in _STEP_KEYS:
            infos[f"_{key}"] = everyone.copy()
        return infos

    def close_extras(self, **kwargs):
        """Nothing to release (no worker processes)."""


def _masked(infos: dict, mask: np.ndarray) -> dict:
    """A copy of the step infos with the masks (and the values outside them) cut to ``mask``."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            out[key] = _masked(value, mask)
        else:
            out[key] = np.where(mask, value, None if value.dtype == object else 0).astype(value.dtype)
        out[f"_{key}"] = mask.copy()
    return out


def _blank(infos: dict, key: str, mask: np.ndarray) -> None:
    """Clear ``infos[key]`` (and its mask) where ``mask`` holds."""
    value = infos[key]
    if isinstance(value, dict):
        for sub in [k for k in value if not k.startswith("_")]:
            _blank(value, sub, mask)
    else:
        value[mask] = None if value.dtype == object else 0
    infos[f"_{key}"] = infos[f"_{key}"] & ~mask
