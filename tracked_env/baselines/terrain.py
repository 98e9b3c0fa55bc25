"""Reference policies for ``TrackedTerrain-v0``: random, naive, a local oracle and the planner.

- ``random`` and ``naive``: v0's (:mod:`tracked_env.baselines.soft_soil`), which read only
  the action space, the pose and the goal. The naive policy ignores the terrain.
- ``oracle``: v0's one-step oracle (``soft_soil.OraclePolicy``), but its verdict tables are
  the solver's on the soil, grade and side slope under the vehicle now, at its heading
  (``Terrain.under``), as if they held over the whole manoeuvre: no look-ahead. Each
  commanded speed is judged (and moved) at the speed the env's ramp reaches from the speed
  now and at its a_x (``vector_step.speed_ramp``, limited by ``accel_max_m_s2``). A right
  turn on a side slope is not the mirror of a left one, so a turn counts with the smaller
  margin of the two directions. Tables are kept per (soil, grade, side slope rounded to ``bin_deg``,
  current speed).
- ``planner``: :class:`tracked_env.baselines.planner.PlannerPolicy` (the whole true map).
- ``planner_matched``: :class:`tracked_env.baselines.matched.MatchedPlannerPolicy`, the
  planner on what the observation holds (the env's prior map and the local view); it needs
  ``env.unwrapped.prior_map`` (TrackedTerrain-v1's map view).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from tracked_env.baselines.matched import MatchedPlannerPolicy
from tracked_env.baselines.planner import PlannerPolicy
from tracked_env.baselines.soft_soil import NaivePolicy, OraclePolicy, RandomPolicy, ramps
from tracked_env.physics.solver import solve_turns

POLICIES = ("random", "naive", "oracle", "planner", "planner_matched")

MAP_POLICIES = ("planner_matched",)
"""The policies that need the env's map view (``env.unwrapped.prior_map``)."""

_TABLE_ATTRS = (
    "v_straight",
    "c_speed",
    "c_moved",
    "c_kappa",
    "c_s0",
    "c_margin",
    "p_speed",
    "p_kappa",
    "p_s0",
    "p_centre",
)


class LocalOraclePolicy(OraclePolicy):
    """v0's oracle on the soil and inclination under the vehicle now (module doc).

    Args:
        env, margin, n_speeds, n_curvatures: as ``OraclePolicy``.
        bin_deg: the grade and side slope are rounded to this [deg] for the tables.
    """

    def __init__(self, env, seed=None, margin=0.2, n_speeds=9, n_curvatures=16, bin_deg=1.0):
        super().__init__(env, seed=seed, margin=margin, n_speeds=n_speeds, n_curvatures=n_curvatures)
        self.bin_rad = math.radians(bin_deg)
        self._tables = {}
        self._slope = (0.0, 0.0, 0.0)

    def _solve(self, vehicle, soil):
        """The solver's tables from the vehicle's speed now: each grid speed commanded, judged
        (and moved) at the speed and a_x of the env's rate-limited ramp to it
        (``soft_soil.ramps``: the command itself unless ``accel_max_m_s2`` limits the ramp)."""
        kappas = self.curvatures
        grade, side, speed_now = self._slope
        speeds, accel = ramps(speed_now, self.speeds, self.env.dt_s, self.env.accel_max_m_s2)
        left, right = (
            solve_turns(
                vehicle,
                soil,
                speeds[:, None],
                1.0 / kappas[None, :],
                turn=turn,
                grade=grade,
                side_slope=side,
                acceleration=accel[:, None],
            )
            for turn in ("left", "right")
        )
        both = left.traversable & right.traversable
        margin = np.ma.minimum(left.margin, right.margin)
        turns = SimpleNamespace(
            traversable=both,
            margin=np.ma.masked_where(~both, margin),
            turn_centre_shift_m=left.turn_centre_shift_m,
        )
        return (
            turns,
            solve_turns(vehicle, soil, speeds, np.inf, grade=grade, side_slope=side, acceleration=accel),
            speeds,
        )

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        e = self.env
        x, y, psi = e.pose
        contact = e.terrain.under(x, y, psi)
        b = self.bin_rad
        grade, side = round(contact.grade_rad / b) * b, round(contact.side_slope_rad / b) * b
        key = (e.vehicle, contact.soil, grade, side, e.speed_m_s)
        saved = self._tables.get(key)
        if saved is None:
            self._slope = (grade, side, e.speed_m_s)
            self._tabulate(e.vehicle, contact.soil)
            saved = self._tables[key] = {name: getattr(self, name) for name in _TABLE_ATTRS}
        else:
            self.__dict__.update(saved)
        return self._choose(state)


def make_policy(name: str, env, seed=None):
    """A terrain-env policy by name (one of ``POLICIES``; see the module doc)."""
    classes = {
        "random": RandomPolicy,
        "naive": NaivePolicy,
        "oracle": LocalOraclePolicy,
        "planner": PlannerPolicy,
        "planner_matched": MatchedPlannerPolicy,
    }
    if name not in classes:
        raise ValueError(f"policy must be one of {POLICIES}, got {name!r}")
    return classes[name](env, seed=seed)
