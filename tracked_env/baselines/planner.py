"""A privileged lattice planner for ``TrackedTerrain-v0``: hybrid A* over (x, y, heading, speed).

The planner knows the whole map (heights and soils). Its moves are the env's own
manoeuvres: a discrete set of (speed, curvature) commands, each held for ``dt_s`` with the
speed ramping from the current one (to the same, the next lower or the next higher speed of
the set; as the env ramps, ``vector_step.speed_ramp``: a ramp steeper than the env's
``accel_max_m_s2`` ends short of the command), driven with the env's segment model
``tracked_env.terrain.drive.drive_segment``.
Every sub-step is judged by a cached go/no-go table (:mod:`tracked_env.baselines.gonogo_cache`),
bracketing by default (a sub-step between bin centres of grade, side slope or speed counts
with the worse of the centres around it), and must be traversable with a margin
1 - max utilisation of at least ``margin``.

The search (``LatticePlanner.plan``) is A* with cost = time [s]: a node is a driven pose and
speed, closed per lattice cell (``cell_m`` in x and y, ``n_headings`` heading bins, the
speed index). The heuristic is the time at full speed of the shortest 8-connected grid
route from the node to the goal over moves whose straight running at the lowest speed is
traversable at both ends (Dijkstra from the goal on a ``cell_m`` grid, once per terrain and
goal: ``LatticePlanner.route_field``, a ``RouteField``, which also gives the terrain env's
``route_hint``), so the search is drawn around ridges and out of hollows it could not leave, and
weighted by ``weight`` (>= 1) for speed. It stops at the first segment whose closest
approach reaches the goal circle, or after ``max_expansions`` (then the path to the node
nearest to the goal by the heuristic).

``PlannerPolicy`` (``make_policy("planner", env)``) plans, with margin ``POLICY_MARGIN``
(0.15: more than the detour check's 0.1, for the vehicle's deviations from the plan), at
the episode's start and again whenever the vehicle is more than ``replan_distance_m`` or
``replan_heading_rad`` off the planned pose (the env's sub-steps use the solver's exact
turn-centre shift, the plan the table's) or the plan runs out, and sets
``env.planned_path`` for the renderer; a plan that does not reach the goal is searched
again with ``FALLBACKS`` (greedily, then greedily at margin 0.1, then as the full detour
check searches). Before each move it
drives the plan's next ``CHECK_MOVES`` (3) moves with the solver itself (the tables judge at
bin centres); if one fails, or if they end the plan without reaching the goal circle, it
plans afresh from the actual pose (every route's first two moves are judged by
the solver: ``exact_depth``). If no plan has a move,
it searches with every sub-step judged by the solver (``RESCUE``: short and greedy) and
follows that plan, or, if that finds no move either, takes the solver's best move that is
no dead end (``LatticePlanner.least_bad``: some move from its end is traversable).
``planner_finds_path`` answers whether the planner finds a safe route; ``detour_exists`` is
the env's detour check (the same search with the greedier, smaller ``DETOUR_CHECK``).
"""

from __future__ import annotations

import hashlib
import heapq
import math
import time

import numba as nb
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from tracked_env.baselines.gonogo_cache import GoNoGoCache, with_margin
from tracked_env.envs.vector_step import speed_ramp
from tracked_env.physics.kinematics import ARRAY
from tracked_env.terrain.drive import SolverJudge, drive_segment
from tracked_env.terrain.surface import inclination_from_gradient

__all__ = [
    "LatticePlanner",
    "Plan",
    "PlannerPolicy",
    "RouteField",
    "planner_finds_path",
    "detour_exists",
    "DETOUR_CHECK",
]

PLAN_CACHE_SIZE = 4096
"""Plans kept by ``LatticePlanner.plan`` (the oldest is dropped first)."""

_PLANS: dict = {}


def terrain_digest(terrain) -> bytes:
    """A digest of a terrain's content: heights, soil indices, palette, cell size, origin."""
    h = hashlib.blake2b(digest_size=16)
    h.update(terrain.heights_m.tobytes())
    h.update(terrain.soil_index.tobytes())
    h.update(repr((terrain.palette, terrain.cell_size_m, terrain.origin_m)).encode())
    return h.digest()


_MOVES = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


class Plan:
    """A planned route (SI units).

    Attributes:
        manoeuvres: ((speed command [m/s], curvature [1/m]), ...) in order.
        poses: the pose (x, y, heading) [m, rad] expected after each manoeuvre.
        speeds: the speed [m/s] expected after each manoeuvre (the command, unless the
            ramp's ``accel_max_m_s2`` stops it short).
        path: (N, 2) CG positions [m] along the route (every sub-step's start, then the end).
        reached: the route ends in the goal circle.
        expansions: nodes expanded by the search.
        time_s: the search's wall time [s].
        frontier: the route ends at the search's horizon (``LatticePlanner``'s ``horizon_m``).
    """

    def __init__(self, manoeuvres, poses, speeds, path, reached, expansions, time_s, frontier=False):
        self.manoeuvres, self.poses, self.speeds = manoeuvres, poses, speeds
        self.path, self.reached = path, reached
        self.expansions, self.time_s = expansions, time_s
        self.frontier = frontier


class RouteField:
    """A coarse route to a goal over a grid (``LatticePlanner.route_field``; SI units).

    Attributes:
        x0, y0: the grid's first node [m]; cell: its spacing [m] (nodes at x0 + i * cell,
            y0 + j * cell).
        time_s: (ny, nx) time to the goal [s] at ``speed_m_s`` along the grid route (inf: no
            route from that node; 0: a node within the goal circle).
        edges: (8, ny, nx) whether the move ``_MOVES[m]`` from a node is an edge of the grid.
        goal: the goal (x, y) [m]; speed_m_s: the speed [m/s] of ``time_s``.
    """

    def __init__(self, x0, y0, cell, time_s, edges, goal, speed_m_s):
        self.x0, self.y0, self.cell = x0, y0, cell
        self.time_s, self.edges, self.goal, self.speed_m_s = time_s, edges, goal, speed_m_s

    def cell_of(self, x, y) -> tuple:
        """(i, j): the grid node nearest to (x, y) [m], clamped to the grid."""
        ny, nx = self.time_s.shape
        i = min(max(int(round((x - self.x0) / self.cell)), 0), nx - 1)
        j = min(max(int(round((y - self.y0) / self.cell)), 0), ny - 1)
        return i, j

    def time_to_goal(self, x, y) -> float:
        """Time to the goal [s] at ``speed_m_s`` from the node nearest to (x, y) [m] (inf: none)."""
        i, j = self.cell_of(x, y)
        return float(self.time_s[j, i])

    def lookahead(self, x, y, distance_m):
        """The point (x, y) [m] ``distance_m`` [m] along the route from the node nearest to
        (x, y), or None where there is no route. The route steps from node to node down the
        field, each step to a neighbour on a shortest route (``time_s`` falls by the move's
        time); of tied neighbours (on open ground the 8-connected shortest routes are many)
        the one nearest to the straight line from the first node to the goal, so that on
        open ground the point lies within about a cell of that line. The first node after
        ``distance_m`` of grid path, or the goal itself if the route reaches the goal's
        nodes sooner."""
        i, j = self.cell_of(x, y)
        if not math.isfinite(self.time_s[j, i]):
            return None
        i, j, at_goal = _walk(
            self.time_s,
            self.edges,
            _MOVE_ARRAY,
            self.cell,
            self.speed_m_s,
            i,
            j,
            (self.goal[0] - self.x0) / self.cell,
            (self.goal[1] - self.y0) / self.cell,
            float(distance_m),
        )
        if at_goal:
            return self.goal
        return (self.x0 + i * self.cell, self.y0 + j * self.cell)


_MOVE_ARRAY = np.array(_MOVES, dtype=np.int64)


@nb.njit(cache=True)
def _walk(time_s, edges, moves, cell, speed, i, j, gi, gj, distance):
    """``RouteField.lookahead``'s steps from node (i, j) (goal at grid coordinates gi, gj):
    (i, j, whether the goal's nodes were reached) after ``distance`` [m] of grid path."""
    si, sj = i, j
    ux, uy = gi - si, gj - sj
    travelled = 0.0
    while travelled < distance:
        t = time_s[j, i]
        if t == 0.0:
            return i, j, True
        best, best_off = -1, math.inf
        for m in range(moves.shape[0]):
            if not edges[m, j, i]:
                continue
            di, dj = moves[m, 0], moves[m, 1]
            hop = math.hypot(di, dj) * cell / speed
            if abs(time_s[j + dj, i + di] + hop - t) <= 1e-9 * (t + 1.0):
                off = abs(ux * (j + dj - sj) - uy * (i + di - si))
                if off < best_off:
                    best, best_off = m, off
        if best < 0:
            return i, j, False
        i, j = i + moves[best, 0], j + moves[best, 1]
        travelled += math.hypot(moves[best, 0], moves[best, 1]) * cell
    return i, j, time_s[j, i] == 0.0


class LatticePlanner:
    """Hybrid A* over the env's manoeuvres (module doc).

    Args:
        vehicle: the ``Vehicle``.
        dt_s: segment duration [s]; speed_min_m_s, speed_max_m_s [m/s]; curvature_max_1_m
            [1/m]; straight_curvature_1_m [1/m]; goal_radius_m [m]: as the env's.
        n_speeds: speeds of the set, evenly spaced over [speed_min, speed_max].
        curvatures: curvature magnitudes as fractions of curvature_max (each turned both
            ways; straight is always in the set).
        margin: required margin 1 - max utilisation [-] on every sub-step.
        cell_m: lattice cell [m] (closing nodes, and the heuristic's grid).
        n_headings: heading bins of the lattice.
        weight: heuristic weight (>= 1; 1 is plain A*).
        max_expansions: search budget [nodes].
        bracket: judge by bracketing go/no-go tables (the worse of the bin centres around a
            sub-step's grade, side slope and speed; ``GoNoGoCache``), else the nearest bin.
        exact_depth: the segments of the first ``exact_depth`` moves of every route are
            judged by the solver itself (``SolverJudge``, with the same required margin), the
            rest by the tables: a plan's next moves are then exactly safe, and the tables
            (about 100x faster) judge the route beyond. ``math.inf``: every segment (for
            short searches: ``PlannerPolicy``'s rescue); 0: the tables only. The heuristic
            uses the tables.
        edge_m: keep this far [m] from the map's edge: a move with a sub-step pose or its end
            closer is not taken (the vehicle follows a plan to within the policy's replanning
            tolerance, 0.5 m, and a plan grazing the edge would leave the arena).
        horizon_m: search only this far [m] from the start (a node at least this far, the
            first the search takes up, ends the route there: a ``Plan.frontier`` one; the
            heuristic, the route field, scores the nodes up to it); ``math.inf``: the map.
            A perception-limited planner: it knows the terrain within its horizon and the
            route field's time to go (docs/results.md, "The terrain policy").
        accel_max_m_s2: the env's speed-ramp limit |a_x| [m/s^2] (inf: none): a move's
            segment ramps to where ``vector_step.speed_ramp`` lets it get, and is judged at
            that a_x. With the default speeds (1 m/s apart, dt_s 1 s) a move's |a_x| is at
            most 1.001 m/s^2 (a move is within 1.001 speed steps), so a limit above that
            (TrackedSoftSoil-v1's 2 m/s^2) changes no move.
        route_heuristic: the heuristic is the route field's time (and a node without a
            route is not taken); False: the straight-line time to the goal circle at full
            speed, for a map that may wall the goal in where the truth does not (a prior
            map: ``MatchedPlannerPolicy``).
        cruise_max_m_s: the highest speed [m/s] a route may speed up to: above it a move
            slows a step, but for the first, which may hold the set speed nearest to the
            start's where slowing down is refused (``_speed_choices``;
            ``MatchedPlannerPolicy``'s ``view_speeds``). The heuristic's times are at
            min(cruise_max_m_s, speed_max_m_s). inf: no cap.
    """

    def __init__(
        self,
        vehicle,
        *,
        dt_s,
        speed_min_m_s,
        speed_max_m_s,
        curvature_max_1_m,
        straight_curvature_1_m,
        goal_radius_m,
        n_speeds=5,
        curvatures=(1.0, 0.5),
        margin=0.1,
        cell_m=2.0,
        n_headings=24,
        weight=2.0,
        max_expansions=6000,
        bracket=True,
        exact_depth=2,
        edge_m=1.0,
        horizon_m=math.inf,
        accel_max_m_s2=math.inf,
        route_heuristic=True,
        cruise_max_m_s=math.inf,
    ):
        if n_speeds < 2:
            raise ValueError(f"n_speeds [-] must be >= 2, got {n_speeds!r}")
        if not weight >= 1.0:
            raise ValueError(f"weight [-] must be >= 1, got {weight!r}")
        self.vehicle = vehicle
        self.dt_s = float(dt_s)
        self.speeds = np.linspace(speed_min_m_s, speed_max_m_s, n_speeds)
        kappas = sorted({float(f) * curvature_max_1_m for f in curvatures})
        self.curvatures = tuple([0.0] + [s * k for k in kappas for s in (1.0, -1.0)])
        self.straight_curvature = float(straight_curvature_1_m)
        self.goal_radius = float(goal_radius_m)
        self.margin = float(margin)
        self.cell = float(cell_m)
        self.n_headings = int(n_headings)
        self.weight = float(weight)
        self.max_expansions = int(max_expansions)
        step = (self.speeds[1] - self.speeds[0]) / self.dt_s
        self.cache = GoNoGoCache(vehicle, self.speeds, [0.0, *kappas], (-step, 0.0, step), bracket=bracket)
        if not exact_depth >= 0:
            raise ValueError(f"exact_depth [moves] must be >= 0 (or inf), got {exact_depth!r}")
        self.exact_depth = exact_depth
        self.edge = float(edge_m)
        if not horizon_m > 0.0:
            raise ValueError(f"horizon_m [m] must be > 0 (or inf), got {horizon_m!r}")
        self.horizon = float(horizon_m)
        if not accel_max_m_s2 > 0.0:
            raise ValueError(f"accel_max_m_s2 [m/s^2] must be in (0, inf], got {accel_max_m_s2!r}")
        self.accel_max = float(accel_max_m_s2)
        self.route_heuristic = bool(route_heuristic)
        if not cruise_max_m_s >= self.speeds[0]:
            raise ValueError(
                f"cruise_max_m_s [m/s] must be >= speed_min_m_s ({self.speeds[0]:g}), got {cruise_max_m_s!r}"
            )
        self.cruise_max = float(cruise_max_m_s)
        self.top_speed = min(self.cruise_max, float(self.speeds[-1]))
        """The heuristic's speed [m/s]."""
        self.judge = self.cache.judge_with_margin(self.margin)
        self.exact_judge = with_margin(SolverJudge(vehicle), self.margin)
        self._field_key = None
        self.last_cached = False
        """Whether the last ``plan`` came from the plan cache."""

    @classmethod
    def from_env(cls, env, **kwargs):
        """A planner with the manoeuvre limits of ``env`` (``env.unwrapped`` is read), its
        speed-ramp limit ``accel_max_m_s2`` included; ``kwargs`` override them (e.g. a
        lower ``speed_max_m_s``) and set the rest."""
        e = env.unwrapped
        limits = {
            "dt_s": e.dt_s,
            "speed_min_m_s": e.speed_min_m_s,
            "speed_max_m_s": e.speed_max_m_s,
            "curvature_max_1_m": e.curvature_max_1_m,
            "straight_curvature_1_m": e.straight_curvature_1_m,
            "goal_radius_m": e.goal_radius_m,
            "accel_max_m_s2": e.accel_max_m_s2,
        }
        return cls(e.vehicle, **{**limits, **kwargs})

    # ---------------------------------------------------------------- heuristic
    def route_field(self, terrain, goal) -> "RouteField":
        """The heuristic's ``RouteField`` to ``goal`` (x, y) [m] on ``terrain``: the time to
        the goal [s] at full speed over the ``cell_m`` grid by 8-connected moves whose straight
        running at the lowest speed keeps ``margin`` at both ends (inf: no route). The last
        one is kept (the same terrain object and goal; the key holds the terrain itself, so
        that a new terrain made where a freed one lay, as a policy that perceives a new
        terrain every step makes them, is never taken for it)."""
        goal = (float(goal[0]), float(goal[1]))
        if self._field_key is not None and self._field_key[0] is terrain and self._field_key[1] == goal:
            return self._field
        x_min, x_max, y_min, y_max = terrain.extent_m
        xs = np.arange(x_min, x_max + 1e-9, self.cell)
        ys = np.arange(y_min, y_max + 1e-9, self.cell)
        nx, ny = xs.size, ys.size
        gx, gy = np.meshgrid(xs, ys)
        soil = terrain.soil_at(gx, gy)
        idx = np.arange(nx * ny).reshape(ny, nx)
        rows, cols, costs = [], [], []
        edges = np.zeros((len(_MOVES), ny, nx), dtype=bool)
        v_min, v_max = self.speeds[0], self.top_speed
        slope_x, slope_y = terrain.gradient(gx, gy)  # Terrain.inclination's, for every move
        for m, (di, dj) in enumerate(_MOVES):
            heading = math.atan2(dj, di)
            grade, side = inclination_from_gradient(slope_x, slope_y, np.full(gx.shape, heading), ARRAY)
            ok = self.cache.margins(terrain.palette, soil, v_min, 0.0, grade, side, 0.0) >= self.margin
            a = (slice(max(-dj, 0), ny - max(dj, 0)), slice(max(-di, 0), nx - max(di, 0)))
            b = (slice(max(dj, 0), ny + min(dj, 0)), slice(max(di, 0), nx + min(di, 0)))
            both = edges[m][a] = ok[a] & ok[b]
            rows.append(idx[a][both])
            cols.append(idx[b][both])
            costs.append(np.full(int(both.sum()), math.hypot(di, dj) * self.cell / v_max))
        n = nx * ny
        graph = coo_matrix(
            (np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()
        # the goal's grid node and every node within the goal circle are targets
        near = np.hypot(gx - goal[0], gy - goal[1]) <= max(self.goal_radius, 0.75 * self.cell)
        targets = (
            idx[near]
            if near.any()
            else [int(idx[np.unravel_index(np.argmin(np.hypot(gx - goal[0], gy - goal[1])), gx.shape)])]
        )
        dist = dijkstra(graph.T, indices=targets, min_only=True)
        self._field = RouteField(x_min, y_min, self.cell, dist.reshape(ny, nx), edges, goal, float(v_max))
        self._field_key = (terrain, goal)
        return self._field

    def _h(self, field, x, y, goal):
        rest = math.hypot(goal[0] - x, goal[1] - y) - self.goal_radius
        if field is None:
            return max(rest / self.top_speed, 0.0)
        i, j = field.cell_of(x, y)
        return max(field.time_s[j, i], rest / self.top_speed, 0.0)

    def _speed_choices(self, speed_m_s, iv=None) -> list:
        """Indices of the set's speeds a move from ``speed_m_s`` [m/s] may command: those
        within one step of it (of the set speed ``iv`` a route's move commanded before, if
        given; else the nearest, if none is within a step), and none above
        ``cruise_max_m_s`` but a slower one than ``iv``, or from a route's start (``iv``
        None) one no faster than the set speed nearest to ``speed_m_s``: a start above the
        cruise may hold its speed for one move where slowing down is refused, and then slows
        a step a move."""
        speeds = self.speeds
        if iv is None:
            top = int(np.argmin(np.abs(speeds - speed_m_s)))
            step = speeds[1] - speeds[0]
            ks = [k for k in range(speeds.size) if abs(speeds[k] - speed_m_s) <= 1.001 * step] or [top]
        else:
            top = iv - 1
            ks = [k for k in (iv - 1, iv, iv + 1) if 0 <= k < speeds.size]
        return [k for k in ks if speeds[k] <= self.cruise_max + 1e-9 or k <= top]

    def moves(self, speed_m_s) -> list:
        """Every move (speed [m/s], curvature [1/m]) from ``speed_m_s``: the set's speeds within
        one step of it (under ``cruise_max_m_s``: ``_speed_choices``), each with every
        curvature."""
        return [
            (float(self.speeds[k]), kappa)
            for k in self._speed_choices(speed_m_s)
            for kappa in self.curvatures
        ]

    def drive(self, terrain, pose, speed_m_s, move, judge, goal=None):
        """``drive_segment`` of ``move`` (speed command [m/s], curvature [1/m]) from ``pose``
        at ``speed_m_s`` with the planner's settings, judged by ``judge``: the speed ramps to
        where the env's rate limit lets it get (``vector_step.speed_ramp``)."""
        speed_to = speed_ramp(float(speed_m_s), move[0], self.dt_s, self.accel_max)[0]
        return drive_segment(
            self.vehicle,
            terrain,
            pose,
            speed_m_s,
            speed_to,
            move[1],
            self.dt_s,
            straight_curvature=self.straight_curvature,
            judge=judge,
            goal=goal,
        )

    def escapes(self, terrain, seg, judge, goal=None) -> bool:
        """Whether the traversable segment ``seg`` is no dead end by ``judge``: it reaches the
        goal circle about ``goal``, or some move from its end is traversable."""
        if goal is not None and seg.closest_m is not None and seg.closest_m <= self.goal_radius:
            return True
        return any(
            not s.failed and not s.left_map
            for s in (
                self.drive(terrain, seg.final_pose, seg.final_speed_m_s, m, judge)
                for m in self.moves(seg.final_speed_m_s)
            )
        )

    def least_bad(self, terrain, pose, speed_m_s, judge=None, goal=None) -> tuple:
        """(speed [m/s], curvature [1/m]) of the best move from ``pose`` by ``judge`` (None:
        the cached tables), ignoring ``margin``, for when the plan's move will not do: among
        the moves that stay on the map, the traversable move with the largest smallest
        sub-step margin that is no dead end (``escapes``, one segment further), else the
        move with the largest smallest sub-step margin."""
        judge = self.cache.judge if judge is None else judge
        ranked = []
        for move in self.moves(speed_m_s):
            seg = self.drive(terrain, pose, speed_m_s, move, judge, goal)
            if not seg.left_map:
                ranked.append((_segment_margin(seg), move, seg))
        ranked.sort(key=lambda r: -r[0])
        for margin, move, seg in ranked:
            if margin >= 0.0 and self.escapes(terrain, seg, judge, goal):
                return move
        return ranked[0][1] if ranked else (float(self.speeds[0]), 0.0)

    def _near_edge(self, terrain, seg) -> bool:
        """Whether a sub-step pose or the end of ``seg`` lies within ``edge_m`` of the map's edge."""
        x_min, x_max, y_min, y_max = terrain.extent_m
        e = self.edge
        return any(
            not (x_min + e <= x <= x_max - e and y_min + e <= y <= y_max - e)
            for x, y, _ in (*(s.pose for s in seg.substeps), seg.final_pose)
        )

    def _key(self, pose, iv):
        x, y, psi = pose
        hb = int(round(psi / (math.tau / self.n_headings))) % self.n_headings
        return (int(round(x / self.cell)), int(round(y / self.cell)), hb, iv)

    def _config_key(self) -> tuple:
        return (
            self.vehicle,
            self.dt_s,
            tuple(self.speeds),
            self.curvatures,
            self.straight_curvature,
            self.goal_radius,
            self.margin,
            self.cell,
            self.n_headings,
            self.weight,
            self.max_expansions,
            self.cache._axes_key,
            self.exact_depth,
            self.edge,
            self.horizon,
            self.accel_max,
            self.route_heuristic,
            self.cruise_max,
        )

    def plan(self, terrain, pose, speed_m_s, goal) -> Plan:
        """Search from ``pose`` (x, y, heading) [m, rad] at ``speed_m_s`` [m/s] to the goal
        circle about ``goal`` (x, y) [m] on ``terrain``. The last ``PLAN_CACHE_SIZE`` plans
        are kept by (planner settings, terrain content, pose, speed, goal), so that the same
        search is made once per process, across envs and policies."""
        key = (
            self._config_key(),
            terrain_digest(terrain),
            tuple(map(float, pose)),
            float(speed_m_s),
            tuple(map(float, goal)),
        )
        found = _PLANS.get(key)
        self.last_cached = found is not None
        if found is None:
            found = _PLANS[key] = self._search(terrain, pose, speed_m_s, goal)
            while len(_PLANS) > PLAN_CACHE_SIZE:
                del _PLANS[next(iter(_PLANS))]
        return found

    def _search(self, terrain, pose, speed_m_s, goal) -> Plan:
        t0 = time.perf_counter()
        field = self.route_field(terrain, goal) if self.route_heuristic else None
        speeds = self.speeds
        first = self._speed_choices(speed_m_s)
        nodes = [(tuple(pose), float(speed_m_s), -1, None, None, None)]  # pose, v, parent, move, seg
        depth = [0]  # moves from the start
        h0 = self._h(field, pose[0], pose[1], goal)
        heap = [(self.weight * h0, 0, 0.0, 0)]
        closed = set()
        best, best_h = 0, h0
        goal_node = frontier = None
        expansions = 0
        counter = 1
        while heap and expansions < self.max_expansions:
            _, _, g, n = heapq.heappop(heap)
            npose, v, _, _, iv, _ = nodes[n]
            if n > 0 and math.hypot(npose[0] - pose[0], npose[1] - pose[1]) >= self.horizon:
                frontier = n
                break
            key = None if n == 0 else self._key(npose, iv)
            if key is not None:
                if key in closed:
                    continue
                closed.add(key)
            expansions += 1
            choices = first if n == 0 else self._speed_choices(v, iv)
            judge = self.exact_judge if depth[n] < self.exact_depth else self.judge
            for k in choices:
                for kappa in self.curvatures:
                    seg = self.drive(terrain, npose, v, (float(speeds[k]), kappa), judge, goal)
                    if seg.failed or seg.left_map or self._near_edge(terrain, seg):
                        continue
                    nodes.append((seg.final_pose, seg.final_speed_m_s, n, (float(speeds[k]), kappa), k, seg))
                    depth.append(depth[n] + 1)
                    m = len(nodes) - 1
                    if seg.closest_m <= self.goal_radius:
                        goal_node = m
                        break
                    if self._key(seg.final_pose, k) in closed:
                        continue
                    h = self._h(field, seg.final_pose[0], seg.final_pose[1], goal)
                    if not math.isfinite(h):
                        continue
                    if h < best_h:
                        best, best_h = m, h
                    heapq.heappush(heap, (g + self.dt_s + self.weight * h, counter, g + self.dt_s, m))
                    counter += 1
                if goal_node is not None:
                    break
            if goal_node is not None:
                break
        end = goal_node if goal_node is not None else frontier if frontier is not None else best
        chain = []
        while end > 0:
            chain.append(nodes[end])
            end = nodes[end][2]
        chain.reverse()
        path = [(pose[0], pose[1])]
        for node in chain:
            path.extend((s.pose[0], s.pose[1]) for s in node[5].substeps[1:])
            path.append(node[0][:2])
        return Plan(
            tuple(node[3] for node in chain),
            tuple(node[0] for node in chain),
            tuple(node[1] for node in chain),
            np.array(path, dtype=float),
            goal_node is not None,
            expansions,
            time.perf_counter() - t0,
            frontier=goal_node is None and frontier is not None,
        )


def _segment_margin(seg) -> float:
    """Smallest margin [-] over a segment's sub-steps (-1 if one fails)."""
    return min(
        -1.0 if s.verdict.margin is None or not s.verdict.traversable else s.verdict.margin
        for s in seg.substeps
    )


def planner_finds_path(
    env, terrain=None, start=None, goal=None, start_speed_m_s=None, **planner_kwargs
) -> bool:
    """Whether the planner reaches the goal circle safely (the generator's redraw check).

    ``env``: the terrain env (its vehicle and manoeuvre limits; ``env.unwrapped`` is
    read). ``terrain``, ``start`` (x, y, heading) [m, rad], ``goal`` (x, y) [m] and
    ``start_speed_m_s`` [m/s] default to the env's current ones (``speed_m_s`` for the
    speed). ``planner_kwargs`` go to ``LatticePlanner`` (e.g. ``max_expansions``).
    """
    e = env.unwrapped
    planner = LatticePlanner.from_env(e, **planner_kwargs)
    terrain = e.terrain if terrain is None else terrain
    start = e.pose if start is None else start
    goal = e.goal if goal is None else goal
    speed = e.speed_m_s if start_speed_m_s is None else start_speed_m_s
    return planner.plan(terrain, tuple(start), float(speed), tuple(goal)).reached


DETOUR_CHECK = {"weight": 10.0, "max_expansions": 300, "exact_depth": 0}
"""``LatticePlanner`` settings of the generator's detour check (``detour_exists``): the
policy's moves, segment model and go/no-go margin, searched greedily (a heavier heuristic
weight) with a smaller budget, since it needs *a* safe route, not the fastest; by the tables
only (``exact_depth`` 0: a reset draws about eight terrains, each checked)."""


def detour_exists(env, full: bool = False) -> bool:
    """The env's detour check: whether the ``LatticePlanner`` reaches every target's goal
    circle in turn from the env's start and start speed (``env.unwrapped``: ``start``,
    ``speed_m_s``, ``goal`` then ``waypoints``), each leg from where the previous one ended;
    with its full search (``full``: ``detour_check="full"``, the task banks' check: the
    planner's defaults) or the greedier, smaller ``DETOUR_CHECK`` (``detour_check="planner"``)."""
    e = env.unwrapped
    planner = LatticePlanner.from_env(e, **({} if full else DETOUR_CHECK))
    pose, speed = tuple(e.start), float(e.speed_m_s)
    for target in (tuple(e.goal),) + tuple(e.waypoints):
        plan = planner.plan(e.terrain, pose, speed, tuple(target))
        if not plan.reached:
            return False
        if plan.manoeuvres:
            pose, speed = plan.poses[-1], plan.speeds[-1]
    return True


RESCUE = {"exact_depth": math.inf, "weight": 10.0, "max_expansions": 200}
"""``LatticePlanner`` settings of ``PlannerPolicy``'s rescue search, made when a fresh plan
from the actual pose has no move: every sub-step judged by the solver itself, greedily
(weight 10) and within 200 expansions (about 0.3 ms per judged segment)."""


CHECK_MOVES = 3
"""Moves of the plan ``PlannerPolicy`` drives with the solver before each move. With 2, a
move the solver refuses was found one segment before it, at up to 4.5 m/s: on 4 test tasks
of TrackedTerrainMedium-v1 and Hard-v1 (Medium 216, 242, 256; Hard 205) no search from there
kept the margin and the rescue drove into a skid or got stuck; with 3 all four succeed."""

POLICY_MARGIN = 0.15
"""``PlannerPolicy``'s required margin [-] (``LatticePlanner``'s default, 0.1, is the detour
check's): the vehicle follows a plan to within the replanning tolerance, and a route at the
check's margin leaves too little for that."""

FALLBACKS = ({"weight": 10.0}, {"weight": 10.0, "margin": 0.1}, {"margin": 0.1})
"""``LatticePlanner`` settings (over the policy's) searched in turn when a plan does not reach
the goal: greedily (the budget spent by weight 2 around a trap), then greedily at the detour
check's margin, then the full check's own search (``detour_exists(env, full=True)``: the
planner's defaults), so that from the start of a task that check verified the policy finds
the route it found."""


class PlannerPolicy:
    """``make_policy("planner", env)``: follow the lattice plan, replanning when off it.

    Args:
        env: the terrain env (``env.unwrapped`` is read: terrain, pose, speed, goal).
        replan_distance_m [m], replan_heading_rad [rad]: the tolerance on the planned pose.
        margin: the required margin [-] of its searches (``POLICY_MARGIN``).
        fallbacks: ``LatticePlanner`` settings searched in turn when a plan does not reach
            the goal (nor, with a ``horizon_m``, its horizon; ``FALLBACKS``); the first plan
            that does is followed, else the first plan.
        planner_kwargs: passed to ``LatticePlanner`` (every search of the policy's); with a
            finite ``horizon_m`` the policy plans afresh at every step (receding horizon).

    ``decision_times_s`` lists every ``predict``'s wall time [s], planning included (a plan
    taken from the plan cache adds its search time), ``plans`` counts the plans made and
    ``rescues`` the rescue searches (``RESCUE``).
    """

    def __init__(
        self,
        env,
        seed=None,
        replan_distance_m=0.5,
        replan_heading_rad=math.radians(5.0),
        margin=POLICY_MARGIN,
        fallbacks=FALLBACKS,
        **planner_kwargs,
    ):
        planner_kwargs = {"margin": margin, **planner_kwargs}
        self.env = env.unwrapped
        self.planner = LatticePlanner.from_env(self.env, **planner_kwargs)
        self.replan_distance = replan_distance_m
        self.replan_heading = replan_heading_rad
        self.decision_times_s = []
        self.plans = self.rescues = 0
        self._rescuer = LatticePlanner.from_env(self.env, **{**planner_kwargs, **RESCUE})
        self._fallbacks = tuple(
            LatticePlanner.from_env(self.env, **{**planner_kwargs, **f}) for f in fallbacks
        )
        self._searched = 0.0
        self._solver = SolverJudge(self.env.vehicle)
        self._plan = None
        self._maker = None  # the planner whose search made the plan followed
        self._k = 0
        self._episode = None

    def _off_plan(self, pose) -> bool:
        if self._plan is None or self._k >= len(self._plan.manoeuvres):
            return True
        if self._k > 0 and self.planner.horizon < math.inf:
            return True  # a receding horizon: plan from each new pose
        if self._k == 0:
            return False
        ex, ey, epsi = self._plan.poses[self._k - 1]
        return (
            math.hypot(pose[0] - ex, pose[1] - ey) > self.replan_distance
            or abs(math.remainder(pose[2] - epsi, math.tau)) > self.replan_heading
        )

    def _terrain(self, pose):
        """The terrain the policy plans and checks its moves on with the vehicle at ``pose``
        (x, y, heading) [m, rad]: the true map (a subclass that knows less returns what it
        knows: ``MatchedPlannerPolicy``)."""
        return self.env.terrain

    def _rescue(self, terrain, pose, goal) -> tuple:
        """The move to take when the plan will not do: the first of a short search judged by
        the solver itself (``RESCUE``), whose plan is then followed; if it finds no move, the
        solver's best move that is no dead end (``least_bad``) and a new plan next step."""
        e = self.env
        plan = self._rescuer.plan(terrain, pose, float(e.speed_m_s), goal)
        self.rescues += 1
        self._searched += plan.time_s if self._rescuer.last_cached else 0.0
        if plan.manoeuvres:
            self._plan, self._maker, self._k = plan, self._rescuer, 1
            e.planned_path = plan.path
            return plan.manoeuvres[0]
        self._plan = None
        return self.planner.least_bad(terrain, pose, float(e.speed_m_s), self._solver, goal)

    def _replan(self, terrain, pose, goal) -> None:
        """Search with the planner, then each fallback in turn, up to the first plan that
        reaches the goal (or its horizon); else follow ``_unreached``'s. ``_maker`` is the
        planner whose search made the plan followed."""
        e = self.env
        self._k = 0
        self.plans += 1
        searched = []
        for planner in (self.planner, *self._fallbacks):
            plan = planner.plan(terrain, pose, float(e.speed_m_s), goal)
            self._searched += plan.time_s if planner.last_cached else 0.0
            searched.append((plan, planner))
            if plan.reached or plan.frontier:
                break
        if not (plan.reached or plan.frontier):
            plan = self._unreached([p for p, _ in searched], goal)
            planner = next(q for p, q in searched if p is plan)
        self._plan, self._maker = plan, planner
        e.planned_path = plan.path

    def _unreached(self, plans, goal) -> Plan:
        """The plan to follow when none of ``plans`` (the searches in order) reaches the goal
        (nor its horizon): the first."""
        return plans[0]

    def _plan_is_safe(self, terrain, pose, goal) -> bool:
        """Whether the plan's next ``CHECK_MOVES`` moves (fewer if the plan ends sooner or
        one reaches the goal) are traversable by the solver from the actual ``pose`` (the
        tables judge at bin centres), and, if they are the last moves of a plan that
        reaches the goal, whether they reach the goal circle from there too (the actual
        path, up to the replanning tolerance off the plan's, can miss it)."""
        e, moves = self.env, self._plan.manoeuvres
        speed = float(e.speed_m_s)
        for move in moves[self._k : self._k + CHECK_MOVES]:
            seg = self.planner.drive(terrain, pose, speed, move, self._solver, goal)
            if seg.failed:
                return False
            if seg.closest_m <= self.planner.goal_radius:
                return True
            pose, speed = seg.final_pose, seg.final_speed_m_s
        return not (self._plan.reached and self._k + CHECK_MOVES >= len(moves))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        t0 = time.perf_counter()
        e = self.env
        goal = tuple(e.goal)
        episode = (id(e.terrain), goal)
        if episode != self._episode or (episode_start is not None and bool(np.all(episode_start))):
            self._episode, self._plan = episode, None
        pose = tuple(e.pose)
        self._searched = 0.0
        terrain = self._terrain(pose)
        # a plan of earlier steps has its later moves judged by the tables: check the next
        # CHECK_MOVES with the solver, and plan afresh (its first two moves the solver's) if one fails
        if self._off_plan(pose) or not self._plan_is_safe(terrain, pose, goal):
            self._replan(terrain, pose, goal)
        if self._plan.manoeuvres:
            speed, kappa = self._plan.manoeuvres[self._k]
            self._k += 1
        else:  # no move keeps the margin from here
            speed, kappa = self._rescue(terrain, pose, goal)
        action = e.manoeuvre_to_action(speed, kappa)
        self.decision_times_s.append(time.perf_counter() - t0 + self._searched)
        return action, state
