"""SB3's VecEnv over an env's native Gymnasium vector env (``vec_env: native`` in the
training configs): :class:`NativeVecEnv`."""

from __future__ import annotations

import time

import numpy as np
from stable_baselines3.common.vec_env import VecEnv


class NativeVecEnv(VecEnv):
    """SB3's VecEnv over an env's native Gymnasium vector env (``gymnasium.make_vec`` with
    ``vectorization_mode="vector_entry_point"``, SAME_STEP autoreset), with what
    make_vec_env's per-env wrappers add: the failure cost of
    :class:`tracked_env.agents.wrappers.FailureCost` (``failure_cost`` "to_time_limit"),
    the cost penalty of :class:`tracked_env.agents.wrappers.CostPenalty` (``cost_penalty``
    [reward per unit cost]) and Monitor's episode statistics (``info["episode"]``: return
    ``r``, length ``l``, wall time ``t`` [s], on the step that ends an episode).

    Each env's info is the single env's (``cost``, ``is_success``, ``failure``,
    ``outcome``, ``reward_terms`` with ``cost_penalty``, ``env_cost`` with the failure
    cost, ... but no ``verdict``) plus SB3's ``TimeLimit.truncated`` and
    ``terminal_observation`` on the last step. ``env_is_wrapped`` answers True for
    ``Monitor`` (and ``CostPenalty`` with a penalty, ``FailureCost`` with ``failure_cost``
    "to_time_limit"), whose work this class does, so that SB3's ``evaluate_policy`` reads
    the episodes from ``info["episode"]``.
    """

    def __init__(
        self, env_id: str, n_envs: int, cost_penalty: float = 0.0, failure_cost: str = "step", **env_kwargs
    ):
        import gymnasium

        from tracked_env.agents.config import FAILURE_COSTS
        from tracked_env.agents.wrappers import horizon_steps

        if not cost_penalty >= 0.0:
            raise ValueError(f"cost_penalty [reward per unit cost] must be >= 0, got {cost_penalty!r}")
        if failure_cost not in FAILURE_COSTS:
            raise ValueError(f"failure_cost must be one of {FAILURE_COSTS}, got {failure_cost!r}")
        self.native = gymnasium.make_vec(
            env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs
        )
        self.cost_penalty = float(cost_penalty)
        self.failure_cost = failure_cost
        self._horizon = horizon_steps(self.native.config.max_steps, self.native.max_episode_steps)
        self.render_mode = None
        super().__init__(n_envs, self.native.single_observation_space, self.native.single_action_space)
        self._actions = None
        self._returns = np.zeros(n_envs)
        self._lengths = np.zeros(n_envs, dtype=int)
        self._start = time.time()

    def reset(self):
        seeds, options = self._seeds, self._options
        if any(o != options[0] for o in options):
            raise ValueError("NativeVecEnv: reset options must be the same for every env")
        obs, infos = self.native.reset(
            seed=None if all(s is None for s in seeds) else seeds, options=options[0] or None
        )
        self.reset_infos = [{"soil": soil} for soil in infos["soil"].tolist()]
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.native.step(self._actions)
        done = terminated | truncated
        step_infos = _per_env(infos, ~done, self.num_envs)
        if done.any():
            final = _per_env(infos["final_info"], done, self.num_envs)
            for k in np.flatnonzero(done):
                step_infos[k] = final[k]
        if self.failure_cost == "to_time_limit":  # FailureCost's cost to the time limit
            from tracked_env.agents.wrappers import cost_to_time_limit

            failed = terminated & ~np.array([bool(info.get("is_success", False)) for info in step_infos])
            extra = cost_to_time_limit(failed, self._lengths + 1, self._horizon)
            for k, info in enumerate(step_infos):
                info["env_cost"] = info["cost"]
                info["cost"] = float(info["cost"]) + float(extra[k])
        if self.cost_penalty > 0:  # CostPenalty's reward - penalty * cost, term cost_penalty
            extra = -self.cost_penalty * np.array([info["cost"] for info in step_infos])
            rewards = rewards + extra
            for k, info in enumerate(step_infos):
                info["reward_terms"]["cost_penalty"] = float(extra[k])
        self._returns += rewards
        self._lengths += 1
        now = time.time()
        for k in np.flatnonzero(done):
            info = step_infos[k]
            info["TimeLimit.truncated"] = bool(truncated[k] and not terminated[k])
            info["terminal_observation"] = infos["final_obs"][k]
            info["episode"] = {
                "r": round(float(self._returns[k]), 6),
                "l": int(self._lengths[k]),
                "t": round(now - self._start, 6),
            }
            self.reset_infos[k] = {"soil": infos["soil"][k]}
            self._returns[k] = 0.0
            self._lengths[k] = 0
        for k in np.flatnonzero(~done):
            step_infos[k]["TimeLimit.truncated"] = False
        return obs, rewards, done, step_infos  # float64 rewards, as SubprocVecEnv's

    def close(self) -> None:
        self.native.close()

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self.native.unwrapped, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        raise AttributeError(
            f"NativeVecEnv: the envs share one native vector env; cannot set {attr_name!r} per env"
        )

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        raise AttributeError(
            f"NativeVecEnv: the envs share one native vector env; no per-env method {method_name!r}"
        )

    def env_is_wrapped(self, wrapper_class, indices=None) -> list:
        from stable_baselines3.common.monitor import Monitor

        from tracked_env.agents.wrappers import CostPenalty, FailureCost

        done_here = (
            wrapper_class is Monitor
            or (wrapper_class is CostPenalty and self.cost_penalty > 0)
            or (wrapper_class is FailureCost and self.failure_cost == "to_time_limit")
        )
        return [done_here for _ in self._get_indices(indices)]


def _per_env(infos: dict, mask: np.ndarray, n: int) -> list:
    """Gymnasium's dict of arrays as n per-env dicts (the keys whose ``_key`` mask is set at
    the env; only for the envs of ``mask``, the others get an empty dict)."""
    out = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith(("_", "final")):
            continue
        present = infos[f"_{key}"] & mask
        values = _per_env(value, present, n) if isinstance(value, dict) else value.tolist()
        for k in np.flatnonzero(present).tolist():
            out[k][key] = values[k]
    return out
