"""The native vector envs: N episodes stepped in one compiled call.

    envs = gymnasium.make_vec("TrackedSoftSoil-v0", num_envs=256,
                              vectorization_mode="vector_entry_point", noise_std=0.02)
    obs, infos = envs.reset(seed=0)                  # env k: the single env's reset(seed=0 + k)
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())

``TrackedSoftSoilVectorEnv`` and ``TrackedTerrainVectorEnv`` (the registered
``vector_entry_point`` of TrackedSoftSoil-v0 and TrackedTerrain-v0). Every keyword of the
single env is validated the same way; ``render_mode`` must be None (render a single env
instead). The step is the single env's own compiled step (``tracked_env.envs.vector_step``,
``tracked_env.envs.terrain_step``), run for all envs in parallel threads, so env k follows
exactly the trajectory of a single env reset with ``seed + k`` under the same actions
(tests/envs/test_vector_env.py, tests/envs/test_terrain_vector_env.py).

Autoreset: ``AutoresetMode.SAME_STEP`` (``metadata["autoreset_mode"]``; what SB3 expects).
A step that ends env k's episode resets it at once: ``obs[k]`` is the new episode's first
observation, ``infos["final_obs"][k]`` the last one of the old episode and
``infos["final_info"]`` (a dict of arrays, masked by ``infos["_final_info"]``) its last
step's info; the top-level info of env k then holds only the reset's info (``soil``; on
the terrain env also ``grade_rad``, ``side_slope_rad``). This is what
``gymnasium.vector.SyncVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)`` over
single envs gives.

``infos`` of a step hold the single env's keys, each with its ``_key`` mask (True where the
env has it), but the ``verdict`` (build it per env from a single env if needed). On
TrackedSoftSoil-v0: ``reward_terms`` (a dict of arrays: progress, time, success, failure),
``cost``, ``is_success``, ``failure`` (None or the reason), ``outcome``, ``soil``,
``energy_j`` [J], ``speed_m_s`` [m/s], ``curvature_1_m`` [1/m], ``acceleration_m_s2``
[m/s^2]; the terrain env's adds
its own (``TrackedTerrainVectorEnv``). ``max_episode_steps`` (which ``gymnasium.make_vec``
passes from the registration, as ``gymnasium.make``'s ``TimeLimit``) truncates an episode
after that many steps.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba as nb
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tracked_env.config import ConfigError
from tracked_env.envs import terrain_step as T
from tracked_env.envs import vector_step as V
from tracked_env.envs.config import EnvConfig
from tracked_env.envs.observation import bounds
from tracked_env.envs.soils import WHERE
from tracked_env.envs.step_slots import decode_step
from tracked_env.physics import kernel as K
from tracked_env.terrain.drive import LEFT_MAP


class NativeVectorEnv(VectorEnv):
    """What the native vector envs share: the arguments, the seeding, the reset masks, the
    SAME_STEP autoreset and its infos (see the module doc). A subclass sets the spaces and
    ``_batch`` (its episodes' state) and gives ``_reset_slot`` (start env k's episode),
    ``_advance`` (step every env: rewards, terminated, truncated, the step's infos),
    optionally ``_reset_slots`` (start several; by default ``_reset_slot`` in turn),
    ``_reset_infos`` (every env's reset info, as arrays) and ``_steps`` (every env's steps
    so far).

    Args:
        num_envs: number of envs N, >= 1.
        render_mode: None (rendering is the single env's).
        max_episode_steps: truncate an episode after this many steps [segments] (None: only
            the env's own ``max_steps``), as ``gymnasium.make``'s ``TimeLimit`` does.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int, render_mode: str | None, max_episode_steps: int | None, where: str):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError(f"{where}: num_envs [envs] must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ConfigError(
                f"{where}: the vector env does not render: render_mode must be "
                f"None, got {render_mode!r} (render a single env instead)"
            )
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int)
            or max_episode_steps < 1
        ):
            raise ConfigError(
                f"{where}: max_episode_steps [segments] must be None or an "
                f"integer >= 1, got {max_episode_steps!r}"
            )
        self.num_envs = num_envs
        self.render_mode = None
        self.max_episode_steps = max_episode_steps

    def _set_spaces(self, single_observation_space) -> None:
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.single_observation_space = single_observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(single_observation_space, self.num_envs)

    def reset(self, *, seed=None, options=None):
        """Reset all envs (or those of ``options["reset_mask"]``, a bool array (N,)).

        ``seed``: None, an int s (env k seeded with s + k) or a list of N ints/None.
        ``options``: the single env's for every env reset, plus ``reset_mask``. Returns
        (obs (N, obs), infos: the single env's reset info, masked)."""
        n = self.num_envs
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        mask = np.ones(n, bool) if mask is None else np.asarray(mask, dtype=bool)
        if mask.shape != (n,):
            raise ValueError(
                f"reset option reset_mask must be a bool array of shape ({n},), got shape {mask.shape}"
            )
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
        ks = np.flatnonzero(mask).tolist()
        self._reset_slots(ks, [seeds[k] for k in ks], options)
        infos = {}
        for key, values in self._reset_infos().items():
            infos[key] = _where(mask, values)
            infos[f"_{key}"] = mask.copy()
        return self._observations(), infos

    def _observations(self):
        """Every env's observation, batched (a copy)."""
        return self._batch.obs.copy()

    def _observation(self, k: int):
        """Env k's observation (a copy)."""
        return self._batch.obs[k].copy()

    def step(self, actions):
        """Step every env (see the module doc for the autoreset and the infos)."""
        rewards, terminated, truncated, infos = self._advance(actions)
        if self.max_episode_steps is not None:
            truncated |= self._steps() >= self.max_episode_steps
        done = terminated | truncated
        if done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for k in np.flatnonzero(done):
                final_obs[k] = self._observation(k)
            final_info = _masked(infos, done)
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
            for key in [k for k in infos if not k.startswith(("_", "final"))]:
                _blank(infos, key, done)  # the top level keeps only the reset's info
                if not infos[f"_{key}"].any():  # no env has it: left out, as gymnasium does
                    del infos[key], infos[f"_{key}"]
            ks = np.flatnonzero(done).tolist()
            self._reset_slots(ks, [None] * len(ks), {})
            for key, values in self._reset_infos().items():
                if key in infos:
                    infos[key][done] = values[done]
                    infos[f"_{key}"] |= done
                else:
                    infos[key], infos[f"_{key}"] = _where(done, values), done.copy()
        return self._observations(), rewards, terminated, truncated, infos

    def _reset_slots(self, ks: list, seeds: list, options: dict) -> None:
        for k, seed in zip(ks, seeds):
            self._reset_slot(k, seed, options)

    def close_extras(self, **kwargs):
        """Nothing to release (no worker processes)."""


class TrackedSoftSoilVectorEnv(NativeVectorEnv):
    """``num_envs`` TrackedSoftSoil-v0 (or -v1) episodes stepped together (see the module doc).

    Args:
        num_envs, render_mode, max_episode_steps: as ``NativeVectorEnv``.
        **config: the single env's keywords (``ENV_SCHEMA``), validated as there.

    ``config`` is the validated ``EnvConfig``; ``soils[k]`` and ``goals[k]`` are env k's
    episode soil and goal (x, y) [m].
    """

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **config,
    ):
        super().__init__(num_envs, render_mode, max_episode_steps, WHERE)
        self.config = EnvConfig.from_kwargs(**config)
        low, high = bounds(self.config.observe_soil, self.config.observe_headroom)
        self._set_spaces(spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32))
        self._batch = V.SoftSoilBatch(self.config, num_envs)
        self._rngs = [None] * num_envs

    @property
    def soils(self) -> list:
        """Each env's episode ``Soil``."""
        return list(self._batch.soils)

    @property
    def goals(self) -> np.ndarray:
        """(N, 2) goal positions (x, y) [m] of the envs' episodes."""
        return self._batch.state[:, V.S_GX : V.S_GY + 1].copy()

    def _reset_slot(self, k: int, seed, options: dict) -> None:
        if seed is not None or self._rngs[k] is None:
            self._rngs[k] = seeding.np_random(seed)[0]
        self._batch.reset_slot(k, self._rngs[k], options)

    def _reset_infos(self) -> dict:
        return {
            "soil": np.array([s.name if s is not None else None for s in self._batch.soils], dtype=object)
        }

    def _steps(self) -> np.ndarray:
        return self._batch.state[:, V.S_STEPS]

    def _advance(self, actions):
        batch = self._batch
        batch.step(actions, self._rngs, parallel=True)
        return _step_results(
            batch.results, batch.verdicts[:, K.O_REASON].astype(int), self._reset_infos()["soil"]
        )


class TrackedTerrainVectorEnv(NativeVectorEnv):
    """``num_envs`` TrackedTerrain-v0 episodes stepped together: the step of
    ``tracked_env.envs.terrain_step`` for all envs in one compiled call (threads over the
    envs); each env's resets are a single ``TrackedTerrainEnv``'s own (``envs[k]``: the
    episode draw, the detour check, the route hint's field), whose episode is then loaded
    straight into the batch's env k (``_load_episode``: no copy of the map through the single
    env's own batch). So env k follows exactly the trajectory of a single env reset with
    ``seed + k`` (tests/envs/test_terrain_vector_env.py).

    Args:
        num_envs, render_mode, max_episode_steps: as ``NativeVectorEnv``.
        **config: the single env's keywords (``TERRAIN_ENV_SCHEMA``), validated as there.

    ``infos`` of a step: the single env's (``reward_terms``, ``cost``, ``is_success``,
    ``failure``, ``outcome``, ``soil``, ``energy_j``, ``speed_m_s``, ``curvature_1_m``,
    ``grade_rad``, ``side_slope_rad``, ``acceleration_m_s2``, ``substeps``, ``left_map``,
    ``waypoints_left``) but ``verdict``; of a reset: ``soil``, ``grade_rad``,
    ``side_slope_rad``. ``envs[k].episode_filter`` sets env k's episode filter.

    Episodes drawn on the fly (no ``task_bank``) reset in ``numba.get_num_threads()``
    threads (set by ``NUMBA_NUM_THREADS``, as the step's): the terrain generation's FFTs,
    random draws, array arithmetic and compiled functions release the GIL, and each env
    draws only with its own single env and generator, so the episodes are the same whatever
    the thread count; the loads into the batch then run in turn. A banked level's resets
    run in turn: its maps come from memory after their first use (about 0.15 ms a reset,
    mostly Python), where handing them to threads cost more than it saved (PPO on
    TrackedTerrainHard-v1 with configs/ppo_terrain_v1.yaml: 20-30 % more rollout time).
    """

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **config,
    ):
        from tracked_env.envs.terrain_config import WHERE as TERRAIN
        from tracked_env.envs.terrain_env import ROUTE_NAMES, TrackedTerrainEnv

        super().__init__(num_envs, render_mode, max_episode_steps, TERRAIN)
        self.envs = [TrackedTerrainEnv(**config) for _ in range(num_envs)]
        """The single envs whose resets start the episodes (their steps are not used)."""
        first = self.envs[0]
        self.config = first.config
        self.obs_names = first.obs_names
        self._set_spaces(first.observation_space)
        single = first._batch
        self._batch = T.TerrainBatch(
            self.config, num_envs, single.fields.shape[2:], single.offsets, single.obs.shape[1], single.views
        )
        self._names = [()] * num_envs  # env k's palette names
        self._targets = np.zeros(num_envs, int)  # env k's target index, as its single env's
        self._route = len(ROUTE_NAMES) if self.config.route_hint else 0
        self._pool = None  # the reset threads, made at the first reset of several envs

    def _reset_slots(self, ks: list, seeds: list, options: dict) -> None:
        def begin(k, seed):
            self.envs[k]._begin_episode(seed, options or None)

        threads = min(len(ks), nb.get_num_threads()) if self.config.task_bank is None else 1
        if threads > 1:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(nb.get_num_threads(), "tracked-env-reset")
            list(self._pool.map(begin, ks, seeds))
        else:
            for k, seed in zip(ks, seeds):
                begin(k, seed)
        obs = self._batch.obs
        for k in ks:  # in turn: a load may widen the batch's arrays
            env = self.envs[k]
            env._load_episode(self._batch, k)
            if self._route:
                env._route_hint(obs[k, obs.shape[1] - self._route :])
            self._names[k] = tuple(s.name for s in env.terrain.palette)
            self._targets[k] = 0

    def _observations(self):
        b = self._batch
        return T.format_observation(self.config.observation_format, b.obs, b.map_obs)

    def _observation(self, k: int):
        b = self._batch
        return T.format_observation(
            self.config.observation_format, b.obs[k], tuple(codes[k] for codes in b.map_obs)
        )

    def __getstate__(self):
        return {**self.__dict__, "_pool": None}  # a thread pool does not pickle

    def close_extras(self, **kwargs):
        """Shut the reset threads down."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def _reset_infos(self) -> dict:
        st = self._batch.state
        return {
            "soil": self._soil_names(),
            "grade_rad": st[:, T.S_GRADE].copy(),
            "side_slope_rad": st[:, T.S_SIDE].copy(),
        }

    def _soil_names(self) -> np.ndarray:
        index = self._batch.state[:, T.S_SOIL].astype(int)
        return np.array([names[i] if names else None for names, i in zip(self._names, index)], dtype=object)

    def _steps(self) -> np.ndarray:
        return self._batch.state[:, T.S_STEPS]

    def _advance(self, actions):
        batch = self._batch
        batch.step(actions, [env.np_random for env in self.envs], parallel=True)
        res, st, n = batch.results, batch.state, self.num_envs
        if self._route:
            self._route_hints()
        count = res[:, T.R_COUNT].astype(int)
        reason = batch.rows[np.arange(n), count - 1, K.O_REASON].astype(int)
        return _step_results(
            res,
            reason,
            self._soil_names(),
            grade_rad=st[:, T.S_GRADE].copy(),
            side_slope_rad=st[:, T.S_SIDE].copy(),
            substeps=count,
            left_map=res[:, T.R_STATUS] == LEFT_MAP,
            waypoints_left=(st[:, T.S_TARGETS] - st[:, T.S_TARGET]).astype(int)
            - (res[:, T.R_SUCCESS] == 1.0),
        )

    def _route_hints(self) -> None:
        """Write each env's route hint (its single env's ``_route_hint``, at the batch's
        pose and target) into obs[k]."""
        st, targets, obs = self._batch.state, self._batch.targets, self._batch.obs
        for k, env in enumerate(self.envs):
            t = int(st[k, T.S_TARGET])
            if t != self._targets[k]:
                self._targets[k] = t
                env.goal = tuple(targets[k, t].tolist())
                env._set_route()
            env.pose = tuple(st[k, T.S_X : T.S_PSI + 1].tolist())
            env._route_hint(obs[k, obs.shape[1] - self._route :])


def _step_results(res: np.ndarray, reason: np.ndarray, soil: np.ndarray, **extra):
    """(rewards, terminated, truncated, infos) of a step from the batch's ``res`` (N,
    results; ``step_slots.decode_step``), the kernel ``reason`` code of each env's verdict,
    each env's ``soil`` name and the env's ``extra`` info arrays; every info key with its
    all-True mask."""
    rewards, terminated, truncated, infos = decode_step(res.T.copy(), reason, soil)
    infos.update(extra)
    ones = np.ones(len(res), bool)
    infos["reward_terms"] = {
        k: v
        for key, value in infos["reward_terms"].items()
        for k, v in ((key, value), (f"_{key}", ones.copy()))
    }
    for key in list(infos):
        infos[f"_{key}"] = ones.copy()
    return rewards, terminated, truncated, infos


def _where(mask: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` where ``mask`` holds, else None (objects) or 0, as gymnasium's infos."""
    return np.where(mask, values, None if values.dtype == object else 0).astype(values.dtype)


def _masked(infos: dict, mask: np.ndarray) -> dict:
    """A copy of the step infos with the masks (and the values outside them) cut to ``mask``."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            out[key] = _masked(value, mask)
        else:
            out[key] = _where(mask, value)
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
