"""The information-matched planner: ``PlannerPolicy`` on what a TrackedTerrain-v1 observation holds.

``make_policy("planner_matched", env)``. The privileged ``PlannerPolicy`` plans on the true
map. This one plans, and checks its moves, on the terrain a vehicle at its pose knows
(``tracked_env.terrain.prior.perceived_terrain``): the episode's coarse prior map
(``env.unwrapped.prior_map``, a ``Terrain`` of block-mean heights and majority soil classes,
resampled on the fine grid once per episode) everywhere, and the true heights and soils
within ``env.unwrapped.perception_radius_m`` [m] of the vehicle (blended into the prior
over the last ``blend_m``). The true map is read only through ``perceived_terrain`` (and its
grid, for ``prior_on_grid``): nothing of it beyond the view, no other privileged field.
Like the observation it has no memory: each step it knows the current view and the prior,
not what it saw before.

What it adds to ``PlannerPolicy``, for a map it knows only near the vehicle:

- Speed: its top speed is the fastest of the planner's speeds from which one move and then
  slowing to the lowest speed stay within the trusted view (``view_speeds``: 2.5 m/s with
  a 10 m view, a 2 m seam and 1 m/s speed steps), so a hazard first seen at the view's edge
  leaves room to slow down and turn.
- Commitment: where the vehicle could not turn round (a slope steeper than its soil's
  ``turn_slope_limit`` at the lowest speed) a route may go on only as far as the view
  reaches (``ViewCommitment``, a ``LatticePlanner.constraint``): a hollow or a climb is
  entered only when its way out is in sight.
- Plan keeping: the plan is kept while it stays safe on the newly perceived terrain
  (``PlannerPolicy`` checks its next ``CHECK_MOVES`` moves with the solver; here every move
  of the plan that starts within the view, plus one move's reach, is also driven again as
  the search that made the plan judged it: at that search's margin, its first
  ``exact_depth`` moves by the solver and the rest by the tables, under the commitment rule
  if the search was) and the vehicle stays on it; otherwise it plans afresh on the terrain
  perceived now. (Judged by the tables at the policy's margin throughout, a plan was
  dropped the step after it was made, on the ground it was made on, and the policy
  replanned nearly every step.)
- Fallbacks (``MATCHED_FALLBACKS``): a straight-line heuristic where the prior's route
  field walls the goal in, and a search without the commitment rule where the vehicle is
  committed already; when no search reaches the goal it follows the one that ends nearest
  to it (``PlannerPolicy`` follows the first), until the view shows more.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from tracked_env.baselines.planner import FALLBACKS, PlannerPolicy
from tracked_env.physics.solver import solve_turn
from tracked_env.terrain.prior import perceived_terrain, prior_on_grid
from tracked_env.terrain.surface import inclination_from_gradient

__all__ = ["MatchedPlannerPolicy", "ViewCommitment", "view_speeds", "turnable_nodes",
           "turn_slope_limit", "SEAM_BLEND_M", "MATCHED_FALLBACKS"]

SEAM_BLEND_M = 2.0
"""Width [m] over which the perceived heights blend from the true ones to the prior's inside
the view's edge (``perceived_terrain``'s default)."""


def view_speeds(env, blend_m=SEAM_BLEND_M, n_speeds=5) -> np.ndarray:
    """The planner's speeds [m/s] (``n_speeds`` evenly spaced over the env's [speed_min_m_s,
    speed_max_m_s], as ``LatticePlanner``'s) up to the fastest from which one move at it and
    then slowing one speed step a move (the ramp limit ``accel_max_m_s2`` permitting) to the
    lowest speed stay within the trusted view, ``perception_radius_m - blend_m`` [m]: a
    hazard first seen at its edge leaves room to slow to the lowest speed, where the
    tightest turn is allowed, before it is reached (``env.unwrapped`` is read). At least the
    two lowest (a planner needs two)."""
    e = env.unwrapped
    speeds = np.linspace(e.speed_min_m_s, e.speed_max_m_s, n_speeds)
    fall = min(speeds[1] - speeds[0], e.accel_max_m_s2 * e.dt_s)
    room = e.perception_radius_m - blend_m
    count = 2
    for k, v in enumerate(speeds):
        run, u = float(v) * e.dt_s, float(v)
        while u > speeds[0] + 1e-9:
            w = max(u - fall, float(speeds[0]))
            run += 0.5 * (u + w) * e.dt_s
            u = w
        if run <= room:
            count = max(count, k + 1)
    return speeds[:count]


class ViewCommitment:
    """The search constraint (``LatticePlanner.constraint``) that keeps a route from
    committing blind: where the vehicle could not turn round (``turnable``: a full turn at
    the lowest speed, left or right, keeps the planner's margin at every heading on the
    slope and soil there), it must drive on only as far as it can see. A route's state is
    whether it is in such a stretch, entered within the trusted view (``radius_m`` [m] about
    ``centre`` (x, y) [m]); a move that leaves the view in that state is not taken (the
    stretch's far end, beyond the view, is only the prior's). Outside the view the state
    holds (nothing there is known to turn round on, nor to commit).

    Args:
        terrain: the perceived terrain; centre, radius_m: the trusted view.
        turnable: (ny, nx) bool on the terrain's grid, read within the view only.
    """

    def __init__(self, terrain, centre, radius_m, turnable):
        self.x0, self.y0 = terrain.origin_m
        self.cell = terrain.cell_size_m
        self.cx, self.cy = float(centre[0]), float(centre[1])
        self.radius = float(radius_m)
        self.turnable = turnable
        self.key = ("view commitment", self.cx, self.cy, self.radius)

    def _turnable_at(self, x, y):
        """Whether the vehicle can turn round at (x, y) [m] (the nearest node); None beyond
        the view."""
        if math.hypot(x - self.cx, y - self.cy) > self.radius:
            return None
        return bool(self.turnable[int(round((y - self.y0) / self.cell)),
                                  int(round((x - self.x0) / self.cell))])

    def start(self, pose) -> bool:
        return self._turnable_at(pose[0], pose[1]) is False

    def step(self, committed, seg):
        x, y, _ = seg.final_pose
        clear = self.radius + 5.0   # [m] beyond a move's reach from the view
        if not committed and math.hypot(x - self.cx, y - self.cy) > clear:
            sx, sy, _ = seg.substeps[0].pose
            if math.hypot(sx - self.cx, sy - self.cy) > clear:
                return False   # the move lies beyond the view and starts uncommitted
        for px, py, _ in (*(s.pose for s in seg.substeps[1:]), seg.final_pose):
            turnable = self._turnable_at(px, py)
            if turnable is None:
                if committed:
                    return None
            else:
                committed = not turnable
        return committed


HEADINGS = 24
"""Headings [-] at which ``turn_slope_limit`` judges a full turn."""


@lru_cache(maxsize=256)
def turn_slope_limit(vehicle, soil, speed_m_s, curvatures_1_m) -> float:
    """The steepest slope [rad] (to 1e-3 rad, in [0, 45 deg]) on which ``vehicle`` can turn
    full circle on ``soil`` at ``speed_m_s`` [m/s] on one of ``curvatures_1_m`` [1/m] (> 0,
    a tuple): the solver's turn is traversable at each of ``HEADINGS`` headings to the
    slope's fall line (a left turn at every heading: a right one is its mirror image); -1
    where it cannot turn on level ground."""
    headings = np.linspace(0.0, math.tau, HEADINGS, endpoint=False)

    def turns(slope):
        on_slope = [inclination_from_gradient(math.tan(slope), 0.0, float(h)) for h in headings]
        return any(all(solve_turn(vehicle, soil, speed_m_s, 1.0 / kappa, turn="left", grade=grade,
                                  side_slope=side).traversable for grade, side in on_slope)
                   for kappa in curvatures_1_m)

    if not turns(0.0):
        return -1.0
    low, high = 0.0, math.radians(45.0)
    if turns(high):
        return high
    while high - low > 1e-3:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if turns(mid) else (low, mid)
    return low


def turnable_nodes(planner, terrain, centre, radius_m) -> np.ndarray:
    """(ny, nx) bool on ``terrain``'s grid: at the nodes within ``radius_m`` [m] of ``centre``
    (x, y) [m], whether the node's slope is at most the ``turn_slope_limit`` of its soil at the
    planner's lowest speed and turning curvatures; False elsewhere."""
    x0, y0 = terrain.origin_m
    cell = terrain.cell_size_m
    ny, nx = terrain.shape
    gx, gy = np.meshgrid(x0 + cell * np.arange(nx), y0 + cell * np.arange(ny))
    inside = np.hypot(gx - centre[0], gy - centre[1]) <= radius_m
    slope_x, slope_y = terrain.gradient(gx[inside], gy[inside])
    kappas = tuple(sorted({abs(k) for k in planner.curvatures if k != 0.0}))
    limits = np.array([turn_slope_limit(planner.vehicle, soil, float(planner.speeds[0]), kappas)
                       for soil in terrain.palette])
    out = np.zeros(terrain.shape, bool)
    out[inside] = np.arctan(np.hypot(slope_x, slope_y)) <= limits[terrain.soil_index[inside]]
    return out


MATCHED_FALLBACKS = FALLBACKS + ({"weight": 10.0, "margin": 0.1, "route_heuristic": False},
                                 {"weight": 10.0, "margin": 0.1})
"""``PlannerPolicy``'s fallbacks, then greedily at the detour check's margin with the
straight-line heuristic (the route field on a prior map can wall the goal in where the truth
does not), then the last without the ``ViewCommitment`` (``UNCOMMITTED_FALLBACKS``: for when
the vehicle is committed already and no route leaves the stretch within the view)."""

UNCOMMITTED_FALLBACKS = 1
"""The last fallbacks of ``MATCHED_FALLBACKS`` searched without the ``ViewCommitment``."""


class MatchedPlannerPolicy(PlannerPolicy):
    """``PlannerPolicy`` planning on the prior map and the local view only (module doc).

    Args:
        env: a terrain env with a map view (``map_radius_m`` > 0: TrackedTerrain-v1), whose
            unwrapped object holds, after each reset, ``prior_map`` (the episode's coarse
            prior ``Terrain``), and ``perception_radius_m`` [m].
        blend_m: the seam blend [m] (``SEAM_BLEND_M``).
        commit: keep routes from committing blind (``ViewCommitment``).
        policy_kwargs: ``PlannerPolicy``'s (margin, planner settings); ``fallbacks``
            default to ``MATCHED_FALLBACKS``, ``speed_max_m_s`` and ``n_speeds`` to
            ``view_speeds``'.

    ``decision_times_s`` lists every ``predict``'s wall time [s] (the perceived terrain and
    every check and search included).
    """

    def __init__(self, env, seed=None, blend_m=SEAM_BLEND_M, commit=True, **policy_kwargs):
        speeds = view_speeds(env, blend_m)
        policy_kwargs = {"fallbacks": MATCHED_FALLBACKS, "speed_max_m_s": float(speeds[-1]),
                         "n_speeds": speeds.size, **policy_kwargs}
        super().__init__(env, seed=seed, **policy_kwargs)
        self.blend_m = float(blend_m)
        self.commit = bool(commit)
        self._prior = self._base = None
        self._view = None   # (the perceived terrain, its ViewCommitment)

    def _terrain(self, pose):
        """The terrain known at ``pose`` (x, y, heading) [m, rad]: the prior beyond the view,
        the truth within it (``perceived_terrain``)."""
        e = self.env
        prior = getattr(e, "prior_map", None)
        if prior is None:
            raise ValueError(
                "planner_matched needs the env's prior map: env.unwrapped.prior_map is None "
                "(a coarse Terrain of the episode's area, set at each reset by an env with a map "
                "view, map_radius_m > 0: TrackedTerrain-v1; TrackedTerrain-v0 has none)")
        if prior is not self._prior:
            self._prior, self._base = prior, prior_on_grid(e.terrain, prior)
        return perceived_terrain(e.terrain, self._base, pose[0], pose[1], e.perception_radius_m,
                                 self.blend_m)

    def _commitment(self, terrain, pose):
        """The ``ViewCommitment`` of ``terrain`` perceived at ``pose`` (None without ``commit``)."""
        if not self.commit:
            return None
        if self._view is None or self._view[0] is not terrain:
            radius = self.env.perception_radius_m - self.blend_m
            turnable = turnable_nodes(self.planner, terrain, pose, radius)
            self._view = (terrain, ViewCommitment(terrain, pose, radius, turnable))
        return self._view[1]

    def _replan(self, terrain, pose, goal) -> None:
        """``PlannerPolicy``'s, every search but the last fallback's under the commitment;
        the planner whose search made the plan followed is noted, for ``_plan_is_safe``."""
        constraint = self._commitment(terrain, pose)
        for planner in (self.planner, *self._fallbacks[:len(self._fallbacks) - UNCOMMITTED_FALLBACKS]):
            planner.constraint = constraint
        super()._replan(terrain, pose, goal)

    def _rescue(self, terrain, pose, goal) -> tuple:
        """``PlannerPolicy``'s; a plan it makes is judged as its search judged it (the
        solver at the margin on every move, no commitment)."""
        move = super()._rescue(terrain, pose, goal)
        self._maker = self._rescuer   # never under a constraint
        return move

    def _unreached(self, plans, goal):
        """When no search reaches the goal (the prior can wall it in, or hide the way): the
        plan that ends nearest to it in a straight line, of those with a move (else the
        first), to be followed until the view shows more."""
        moving = [plan for plan in plans if plan.manoeuvres]
        if not moving:
            return plans[0]
        return min(moving, key=lambda plan: math.hypot(plan.poses[-1][0] - goal[0],
                                                        plan.poses[-1][1] - goal[1]))

    def _plan_is_safe(self, terrain, pose, goal) -> bool:
        """``PlannerPolicy``'s check (the next ``CHECK_MOVES`` moves by the solver from
        ``pose``), then the plan's moves whose planned start lies within the view plus one
        move's reach of ``pose``, driven from their planned starts on the terrain perceived
        now (what came into view since the plan was made) as the search that made the plan
        judged them: at its margin, the first ``exact_depth`` moves of the plan by the
        solver and the rest by the tables (the bracketing tables are more cautious than the
        solver, and a fallback's margin can be lower than the policy's: judged otherwise, a
        plan is dropped the step after it was made, on ground it was made on), and, if that
        search was under the ``ViewCommitment``, under the ``ViewCommitment`` from ``pose``."""
        if not super()._plan_is_safe(terrain, pose, goal):
            return False
        plan, planner = self._plan, self._maker or self.planner
        constraint = self._commitment(terrain, pose) if planner.constraint is not None else None
        committed = None if constraint is None else constraint.start(pose)
        reach = self.env.perception_radius_m + planner.speeds[-1] * planner.dt_s
        start, speed = pose, float(self.env.speed_m_s)
        for j in range(self._k, len(plan.manoeuvres)):
            if j > self._k:
                start, speed = plan.poses[j - 1], plan.speeds[j - 1]
            if math.hypot(start[0] - pose[0], start[1] - pose[1]) > reach:
                break
            judge = planner.exact_judge if j < planner.exact_depth else planner.judge
            seg = planner.drive(terrain, start, speed, plan.manoeuvres[j], judge, goal)
            if seg.failed or seg.left_map:
                return False
            if constraint is not None:
                committed = constraint.step(committed, seg)
                if committed is None:
                    return False
        return True
