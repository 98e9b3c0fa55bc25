"""The information-matched planner: ``PlannerPolicy`` on what a TrackedTerrain-v1 observation holds.

``make_policy("planner_matched", env)``. The privileged ``PlannerPolicy`` plans on the true
map. This one plans, and checks its moves, on the terrain a vehicle at its pose knows
(``tracked_env.terrain.prior.perceived_terrain``): the episode's coarse prior map
(``env.unwrapped.prior_map``, a ``Terrain`` of block-mean heights and majority soil classes,
resampled on the fine grid once per episode) everywhere, with a near map view the near
prior map (``env.unwrapped.near_prior_map``, the same at a finer cell) within the view's
square, and the true heights and soils within ``env.unwrapped.perception_radius_m`` [m] of
the vehicle (blended into the prior over the last ``blend_m``). The true map is read only
through ``perceived_terrain`` (and its grid, for ``prior_on_grid``): nothing of it beyond
the view, no other privileged field.
Like the observation it has no memory: each step it knows the current view and the prior,
not what it saw before.

What it adds to ``PlannerPolicy``, for a map it knows only near the vehicle:

- Speed: it cruises at most at the fastest of the planner's speeds from which one move and
  then slowing to the lowest speed stay within the trusted view (``view_speeds``: 2.5 m/s
  with a 10 m view, a 2 m seam and 1 m/s speed steps; ``LatticePlanner``'s
  ``cruise_max_m_s``), so a hazard first seen at the view's edge leaves room to slow down
  and turn. A task that starts faster slows down to it, or holds its speed where slowing
  is refused.
- Plan keeping: the plan is kept while it stays safe on the newly perceived terrain
  (``PlannerPolicy`` checks its next ``CHECK_MOVES`` moves with the solver; here every move
  of the plan that starts within the view, plus one move's reach, is also driven again as
  the search that made the plan judged it: at that search's margin, its first
  ``exact_depth`` moves by the solver and the rest by the tables) and the vehicle stays on
  it; otherwise it plans afresh on the terrain
  perceived now. (Judged by the tables at the policy's margin throughout, a plan was
  dropped the step after it was made, on the ground it was made on, and the policy
  replanned nearly every step.)
- Fallbacks (``MATCHED_FALLBACKS``): a straight-line heuristic where the prior's route
  field walls the goal in, then the env's full speeds, greedily and then as the task bank's
  verifying search; when no search reaches the goal it
  follows the one that ends nearest to it (``PlannerPolicy`` follows the first), until the
  view shows more.
- A fallback's plan is not kept as the policy's own are. One searched without the cruise
  cap (a fast start's) is followed a move at a time: each step the searches run again from
  the policy's own, so that it slows to its cruise as soon as a capped search reaches the
  goal. Along another fallback's plan (a lower margin, the straight-line heuristic), each
  step first tries again the greedy capped searches before it, and follows the first that
  reaches the goal. Kept as the policy's own, such plans led Hard test tasks 7, 33, 43 and
  63 on at 3.5-4.5 m/s or at margin 0.1 for 10-20 steps into ground that the view then
  showed too soft or too steep (docs/environment.md, "Baselines and calibration").

A rule that let a route go on, where the vehicle could not turn round, only as far as the
view reached (so that a hollow or a climb was entered only with its way out in sight) was
dropped: on Hard most of the ground is too steep to turn round on (the soils' limits at
0.5 m/s are 3.6-11.9 deg, lean clay's 40.7 deg), so the searches under it seldom reached the
goal and the policy followed margin-0.1 fallbacks searched without it. With the true map
as its prior it failed 3 of Hard's first 26 test tasks, and none of the first 20 without
it (docs/environment.md, "Baselines and calibration").
"""

from __future__ import annotations

import math

import numpy as np

from tracked_env.baselines.planner import FALLBACKS, PlannerPolicy
from tracked_env.terrain.prior import perceived_terrain, prior_on_grid
from tracked_env.terrain.surface import Terrain

__all__ = ["MatchedPlannerPolicy", "view_speeds", "SEAM_BLEND_M", "MATCHED_FALLBACKS"]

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


MATCHED_FALLBACKS = FALLBACKS + (
    {"weight": 10.0, "margin": 0.1, "route_heuristic": False},
    {"weight": 10.0, "margin": 0.1, "cruise_max_m_s": math.inf},
    {"margin": 0.1, "cruise_max_m_s": math.inf},
)
"""``PlannerPolicy``'s fallbacks, then greedily at the detour check's margin with the
straight-line heuristic (the route field on a prior map can wall the goal in where the truth
does not), then the same with the route field at the env's full speeds (no cruise cap: a
task that starts fast up a soft slope can need its speed for longer than one move), then the
task bank's own verifying search (``detour_exists(env, full=True)``: the planner's defaults,
no cap), so that on the true map the policy finds from a task's start the route that
verified it (Hard test tasks 49 and 78 failed without it with the true map as the prior)."""


class MatchedPlannerPolicy(PlannerPolicy):
    """``PlannerPolicy`` planning on the prior map and the local view only (module doc).

    Args:
        env: a terrain env with a map view (``map_radius_m`` > 0: TrackedTerrain-v1), whose
            unwrapped object holds, after each reset, ``prior_map`` (the episode's coarse
            prior ``Terrain``), and ``perception_radius_m`` [m].
        blend_m: the seam blend [m] (``SEAM_BLEND_M``).
        policy_kwargs: ``PlannerPolicy``'s (margin, planner settings); ``fallbacks``
            default to ``MATCHED_FALLBACKS``, ``cruise_max_m_s`` to the fastest of
            ``view_speeds`` (the planner keeps the env's speed set, so that a task that starts
            faster can hold its speed where slowing down would skid).

    ``decision_times_s`` lists every ``predict``'s wall time [s] (the perceived terrain and
    every check and search included).
    """

    def __init__(self, env, seed=None, blend_m=SEAM_BLEND_M, **policy_kwargs):
        speeds = view_speeds(env, blend_m)
        policy_kwargs = {"fallbacks": MATCHED_FALLBACKS, "cruise_max_m_s": float(speeds[-1]), **policy_kwargs}
        super().__init__(env, seed=seed, **policy_kwargs)
        self.blend_m = float(blend_m)
        self._prior = self._base = self._near = None

    def _terrain(self, pose):
        """The terrain known at ``pose`` (x, y, heading) [m, rad]: the prior map, within the
        near map view's square the near prior map (``near_map``), and within the perception
        radius the truth (``perceived_terrain``)."""
        e = self.env
        prior = getattr(e, "prior_map", None)
        if prior is None:
            raise ValueError(
                "planner_matched needs the env's prior map: env.unwrapped.prior_map is None "
                "(a coarse Terrain of the episode's area, set at each reset by an env with a map "
                "view, map_radius_m > 0: TrackedTerrain-v1; TrackedTerrain-v0 has none)"
            )
        if prior is not self._prior:
            near = getattr(e, "near_prior_map", None)
            self._prior, self._base = prior, prior_on_grid(e.terrain, prior)
            self._near = None if near is None else prior_on_grid(e.terrain, near)
        base = self._base if self._near is None else self._near_map(pose)
        return perceived_terrain(e.terrain, base, pose[0], pose[1], e.perception_radius_m, self.blend_m)

    def _near_map(self, pose):
        """The prior map on the terrain's grid with the near prior map within the near map
        view's square (its reach forward and sideways, heading-aligned, about ``pose``; in
        the arena's frame (``map_frame``) along the arena's axes about the near prior's node
        nearest to it), the heights blending from the near map's to the prior map's over
        the square's last ``map_resolution_m`` (a cell of the prior map), so that the seam
        adds no false slope."""
        e, far, near = self.env, self._base, self._near
        reach = (e.map_shapes["near_map"][1] // 2) * e.near_map_resolution_m
        x, y, psi = pose
        if e.map_frame == "arena":  # the view's middle node (the pose clipped to the map)
            cell, (x0, y0) = e.near_prior_map.cell_size_m, e.near_prior_map.origin_m
            ny, nx = e.near_prior_map.shape
            x = x0 + cell * min(max(math.floor((x - x0) / cell + 0.5), 0), nx - 1)
            y = y0 + cell * min(max(math.floor((y - y0) / cell + 0.5), 0), ny - 1)
            psi = 0.0
        ny, nx = near.shape
        gx = near.origin_m[0] + np.arange(nx) * near.cell_size_m - x
        gy = near.origin_m[1] + np.arange(ny) * near.cell_size_m - y
        dx, dy = np.meshgrid(gx, gy)
        c, s = math.cos(psi), math.sin(psi)
        edge = np.maximum(np.abs(c * dx + s * dy), np.abs(c * dy - s * dx))
        w = np.clip((reach - edge) / e.map_resolution_m, 0.0, 1.0)
        heights = w * near.heights_m + (1.0 - w) * far.heights_m
        soil = np.where(edge <= reach, near.soil_index, far.soil_index)
        return Terrain(heights, soil, far.palette, far.cell_size_m, far.origin_m)

    def _unreached(self, plans, goal):
        """When no search reaches the goal (the prior can wall it in, or hide the way): the
        plan that ends nearest to it in a straight line, of those with a move (else the
        first), to be followed until the view shows more."""
        moving = [plan for plan in plans if plan.manoeuvres]
        if not moving:
            return plans[0]
        return min(
            moving, key=lambda plan: math.hypot(plan.poses[-1][0] - goal[0], plan.poses[-1][1] - goal[1])
        )

    def _off_plan(self, pose) -> bool:
        """``PlannerPolicy``'s rule, and after its first move a plan searched without the
        cruise cap (module doc): each step the searches run again from the policy's own."""
        if super()._off_plan(pose):
            return True
        return self._k > 0 and self._maker.cruise_max > self.planner.cruise_max

    def _greedy_first(self, terrain, pose, goal) -> None:
        """Along a capped fallback's plan (module doc): the greedy (weight >= 10) capped
        searches before its own in the order, from ``pose``; the first plan that reaches
        the goal is followed from here on."""
        if self._maker not in self._fallbacks:
            return
        searches = (self.planner, *self._fallbacks)
        for planner in searches[: searches.index(self._maker)]:
            if planner.weight < 10.0 or planner.cruise_max > self.planner.cruise_max:
                continue
            plan = planner.plan(terrain, pose, float(self.env.speed_m_s), goal)
            self._searched += plan.time_s if planner.last_cached else 0.0
            if plan.reached:
                self._plan, self._maker, self._k = plan, planner, 0
                self.plans += 1
                self.env.planned_path = plan.path
                return

    def _plan_is_safe(self, terrain, pose, goal) -> bool:
        """Along a capped fallback's plan first ``_greedy_first``. Then for the plan followed
        ``PlannerPolicy``'s check (the next ``CHECK_MOVES`` moves by the solver from
        ``pose``), then the plan's moves whose planned start lies within the view plus one
        move's reach of ``pose``, driven from their planned starts on the terrain perceived
        now (what came into view since the plan was made) as the search that made the plan
        judged them: at its margin, the first ``exact_depth`` moves of the plan by the
        solver and the rest by the tables (the bracketing tables are more cautious than the
        solver, and a fallback's margin can be lower than the policy's: judged otherwise, a
        plan is dropped the step after it was made, on ground it was made on)."""
        self._greedy_first(terrain, pose, goal)
        if not super()._plan_is_safe(terrain, pose, goal):
            return False
        plan, planner = self._plan, self._maker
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
        return True
