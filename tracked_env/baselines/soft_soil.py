"""Reference policies for ``TrackedSoftSoil-v0``: random, naive and an oracle planner.

``make_policy(name, env, seed=None)`` returns an object with Stable-Baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True)``, returning
``(action, state)`` with a float32 action of shape (2,). The naive and oracle policies are
privileged: they read ``env.unwrapped`` (pose, goal, soil, vehicle) instead of the
observation, and notice a new episode (a new soil) by themselves.

- ``random``: uniform actions in [-1, 1]^2 from its own seeded generator.
- ``naive``: full speed, the tightest turn towards the goal, straight when the goal lies
  within ``NAIVE_AHEAD_RAD`` of the heading. It ignores the soil.
- ``oracle``: knows the soil. Once per soil it tabulates the solver's go/no-go verdict
  over a speed x curvature grid (the verdict depends only on the soil, V and R, not on the
  pose; left and right turns are mirror images). Each step it considers every grid
  manoeuvre whose margin is at least the required safety margin and picks the one that
  minimises the time to the goal: one segment of it, then the best "turn, then drive
  straight" path (a circle of the fastest safe speed for that curvature until the goal
  is ahead, then straight at the fastest safe straight speed), in closed form.
"""

from __future__ import annotations

import math

import numpy as np

from tracked_env.envs.vector_step import speed_ramp
from tracked_env.physics.kinematics import (
    ARRAY,
    closest_on_arc,
    closest_on_straight,
    rotate_about,
    turn_angle,
    turn_centre,
)
from tracked_env.physics.solver import solve_turns

POLICIES = ("random", "naive", "oracle")
NAIVE_AHEAD_RAD = math.radians(15.0)
"""The naive policy drives straight when the goal bearing is within this angle [rad]."""
RAMP_STEPS = (-1.0, -0.5, -0.25, -0.1, -0.05, 0.05, 0.1, 0.25, 0.5, 1.0)
"""With the speed ramp, the oracle also considers commanding the current speed plus each of
these x a x dt [m/s] (a = min(accel_max, ``RAMP_ACCEL_SCALE_M_S2``)): gentle speed changes
for soils whose thrust reserve carries little acceleration."""
RAMP_ACCEL_SCALE_M_S2 = 2.0
"""[m/s^2] the scale of the oracle's ``RAMP_STEPS`` when the ramp has no (or a larger) limit."""


class RandomPolicy:
    """Uniform random actions from its own ``numpy`` generator (seeded by ``seed``)."""

    def __init__(self, env, seed=None):
        self.rng = np.random.default_rng(seed)
        self.shape = env.action_space.shape

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-1.0, 1.0, self.shape).astype(np.float32), state


class NaivePolicy:
    """Full speed and the tightest turn towards the goal; straight when nearly ahead."""

    def __init__(self, env, seed=None):
        self.env = env.unwrapped

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        env = self.env
        x, y, psi = env.pose
        bearing = math.remainder(math.atan2(env.goal[1] - y, env.goal[0] - x) - psi, math.tau)
        turn = 0.0 if abs(bearing) <= NAIVE_AHEAD_RAD else math.copysign(1.0, bearing)
        return np.array((1.0, turn), np.float32), state


class OraclePolicy:
    """Knows the soil; the fastest manoeuvre with a safety margin towards the goal.

    Args:
        env: the environment (``env.unwrapped`` is read).
        margin: required verdict margin 1 - max utilisation [-]. On a soil whose turns up
            to ``4 R_min`` never reach it, half the best margin those turns have is used.
        n_speeds: speeds of the grid, evenly spaced over [V_min, V_max].
        n_curvatures: positive curvatures of the grid: turning radii spaced geometrically
            over [R_min, 25 R_min].
    """

    def __init__(self, env, seed=None, margin=0.2, n_speeds=9, n_curvatures=16):
        self.env = env.unwrapped
        self.margin = margin
        e = self.env
        self.speeds = np.linspace(e.speed_min_m_s, e.speed_max_m_s, n_speeds)
        self.curvatures = 1.0 / np.geomspace(e.radius_min_m, 25.0 * e.radius_min_m, n_curvatures)
        self._soil = None
        self._vehicle = None

    # ------------------------------------------------------------------ per soil
    def _solve(self, vehicle, soil):
        """(turns, straight, moved): the solver over the speed x curvature grid (left turns;
        a right turn is the mirror image), straight running at each speed, and the speed
        [m/s] each grid speed's segment drives at (here the speed itself)."""
        speeds, kappas = self.speeds, self.curvatures
        return (
            solve_turns(vehicle, soil, speeds[:, None], 1.0 / kappas[None, :]),
            solve_turns(vehicle, soil, speeds, np.inf),
            speeds,
        )

    def _tabulate(self, vehicle, soil):
        """Safe manoeuvres of this soil: first-step candidates and the plans' turns."""
        e = self.env
        speeds, kappas = self.speeds, self.curvatures
        turns, straight, moved = self._solve(vehicle, soil)
        t_margin, s_margin, s0 = _margins(turns, straight)
        tight = 1.0 / kappas <= 4.0 * e.radius_min_m
        best = t_margin[:, tight].max()
        need = self.margin if best >= self.margin else max(0.5 * best, 0.0)
        self._need = (need if best > 0 else None, min(need, s_margin.max()))
        ok_t, ok_s = self._safe(t_margin, s_margin)
        self.v_straight = float(speeds[ok_s].max()) if ok_s.any() else float(speeds[0])
        self._set_candidates(speeds, moved, t_margin, s_margin, s0, ok_t, ok_s)
        # plans: for each safe curvature the fastest safe speed (the quickest turn)
        p_speed, p_kappa, p_s0 = [], [], []
        for k in range(kappas.size):
            rows = np.nonzero(ok_t[:, k])[0]
            if rows.size:
                j = rows.max()
                p_speed.append(speeds[j])
                p_kappa.append(kappas[k])
                p_s0.append(s0[j, k])
        self.p_speed, self.p_kappa, self.p_s0 = (np.array(a) for a in (p_speed, p_kappa, p_s0))
        # each plan's left-turn centre O = (s0, R'') in the vehicle frame (pose at the origin)
        self.p_centre = turn_centre(0.0, 0.0, 0.0, 1.0 / self.p_kappa, self.p_s0, 1.0, ARRAY)
        self._soil, self._vehicle = soil, vehicle
        self._ramps = {}

    def _safe(self, t_margin, s_margin):
        """(ok_t, ok_s): the turns and straight runs whose margins meet this soil's
        required margin (``_tabulate``'s; a straight run, where none meets it, any margin
        > 0)."""
        need_t, need_s = self._need
        ok_t = t_margin >= need_t if need_t is not None else t_margin > 0
        ok_s = s_margin >= need_s
        if not ok_s.any():
            ok_s = s_margin > 0
        return ok_t, ok_s

    def _set_candidates(self, commands, moved, t_margin, s_margin, s0, ok_t, ok_s):
        """The first-step candidates: straight at each safe speed, each safe turn both
        ways; ``commands`` [m/s] the speed commanded per row of the margins, ``moved``
        [m/s] the (mean) speed the segment then drives at."""
        kappas = self.curvatures
        iv, ik = np.nonzero(ok_t)
        n_s = int(ok_s.sum())
        self.c_speed = np.concatenate([commands[ok_s], commands[iv], commands[iv]])
        self.c_moved = np.concatenate([moved[ok_s], moved[iv], moved[iv]])
        self.c_kappa = np.concatenate([np.zeros(n_s), kappas[ik], -kappas[ik]])
        self.c_s0 = np.concatenate([np.zeros(n_s), s0[iv, ik], s0[iv, ik]])
        self.c_margin = np.concatenate([s_margin[ok_s], t_margin[iv, ik], t_margin[iv, ik]])

    def _ramp_candidates(self, vehicle, soil, speed_now):
        """With the env's speed ramp: the first-step candidates from ``speed_now`` [m/s],
        each (command, curvature) judged at the a_x and the mean speed of the rate-limited
        ramp it causes (``vector_step.speed_ramp``). Commands: the grid's speeds and
        ``speed_now`` plus ``RAMP_STEPS`` x accel_max x dt (clipped to the speed range).
        Kept per speed_now for the soil."""
        saved = self._ramps.get(speed_now)
        if saved is None:
            e = self.env
            a_max = min(e.accel_max_m_s2, RAMP_ACCEL_SCALE_M_S2)
            nudges = speed_now + np.array(RAMP_STEPS) * a_max * e.dt_s
            commands = np.unique(
                np.concatenate([self.speeds, np.clip(nudges, e.speed_min_m_s, e.speed_max_m_s)])
            )
            reached, accel = ramps(speed_now, commands, e.dt_s, e.accel_max_m_s2)
            moved = 0.5 * (speed_now + reached)
            turns = solve_turns(
                vehicle, soil, moved[:, None], 1.0 / self.curvatures[None, :], acceleration=accel[:, None]
            )
            straight = solve_turns(vehicle, soil, moved, np.inf, acceleration=accel)
            t_margin, s_margin, s0 = _margins(turns, straight)
            ok_t, ok_s = self._safe(t_margin, s_margin)
            self._set_candidates(commands, moved, t_margin, s_margin, s0, ok_t, ok_s)
            saved = self._ramps[speed_now] = (
                self.c_speed,
                self.c_moved,
                self.c_kappa,
                self.c_s0,
                self.c_margin,
            )
        self.c_speed, self.c_moved, self.c_kappa, self.c_s0, self.c_margin = saved

    # ------------------------------------------------------------------ geometry
    def _time_to_goal(self, gx, gy):
        """Least time [s] of "turn, then straight" from poses whose goal is at (gx, gy) [m]
        in the vehicle frame (arrays of the same shape); inf where no plan reaches it."""
        e = self.env
        rg, vs = e.goal_radius_m, self.v_straight
        d = np.hypot(gx, gy)
        inside = d <= rg
        # straight on: the line along the heading passes through the goal circle
        reach = np.sqrt(np.maximum(rg * rg - gy * gy, 0.0))
        direct = np.where((np.abs(gy) < rg) & (gx + reach > 0), np.maximum(gx - reach, 0.0) / vs, np.inf)
        best = np.where(inside, 0.0, direct)
        if self.p_kappa.size == 0:
            return best
        gx_, gy_ = gx[..., None], gy[..., None]
        s0, r2 = self.p_centre
        omega = self.p_speed * self.p_kappa
        for sign in (1.0, -1.0):
            # left turn about O = (s0, R''); a right turn is the mirror image (y -> -y)
            qx, qy = gx_ - s0, sign * gy_ - r2
            dq = np.hypot(qx, qy)
            lam = np.sqrt(np.maximum(dq * dq - r2 * r2, 0.0))
            # the straight leaves tangentially to the circle of radius R'' about O
            arc = (np.arctan2(qy, qx) - np.arctan2(lam, r2) + 0.5 * math.pi) % math.tau
            t = arc / omega + np.maximum(lam + s0 - rg, 0.0) / vs
            t = np.where(dq > r2, t, np.inf)
            best = np.minimum(best, t.min(axis=-1))
        return best

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        e = self.env
        if e.soil is not self._soil or e.vehicle is not self._vehicle:
            self._tabulate(e.vehicle, e.soil)
        if e.speed_ramp:
            self._ramp_candidates(e.vehicle, e.soil, e.speed_m_s)
        return self._choose(state)

    def _choose(self, state):
        """The best candidate of the current tables (``predict``'s return value)."""
        e = self.env
        x, y, psi = e.pose
        gxw, gyw = e.goal
        dt = e.dt_s
        command, v, kap, s0 = self.c_speed, self.c_moved, self.c_kappa, self.c_s0
        if v.size == 0:  # nothing is traversable with a margin: creep straight on (ramped:
            # hold the speed, a_x = 0)
            creep = e.speed_m_s if e.speed_ramp else e.speed_min_m_s
            return e.manoeuvre_to_action(creep, 0.0), state
        # pose after one segment of each candidate, in the current vehicle frame (the pose
        # at the origin, heading 0); a straight candidate has sigma 0 and a dummy radius 1 m
        turn = np.abs(kap) > 0
        sign = np.sign(kap)
        radius = 1.0 / np.abs(np.where(turn, kap, 1.0))
        ox, oy = turn_centre(0.0, 0.0, 0.0, radius, s0, sign, ARRAY)
        ang = turn_angle(v, radius, sign, dt)
        tx, ty = rotate_about(0.0, 0.0, ox, oy, ang, ARRAY)
        nx, ny = np.where(turn, tx, v * dt), np.where(turn, ty, 0.0)
        # goal in the vehicle frame now and after the segment
        cp, sp = math.cos(psi), math.sin(psi)
        dx, dy = gxw - x, gyw - y
        g0x, g0y = cp * dx + sp * dy, -sp * dx + cp * dy
        rx, ry = g0x - nx, g0y - ny
        c, s = np.cos(ang), np.sin(ang)
        gx, gy = c * rx + s * ry, -s * rx + c * ry
        # closest approach during the segment (straight: projection; turn: the arc about O)
        closest = np.where(
            turn,
            closest_on_arc(0.0, 0.0, tx, ty, ox, oy, radius, sign, ang, g0x, g0y, ARRAY),
            closest_on_straight(0.0, 0.0, 0.0, v * dt, g0x, g0y, ARRAY),
        )
        reached = closest <= e.goal_radius_m
        cost = dt + self._time_to_goal(gx, gy)
        cost = np.where(reached, -v - 1e-3 * self.c_margin, cost)
        j = int(np.argmin(cost))
        if not np.isfinite(cost[j]):  # goal inside every safe circle: drive straight on
            return e.manoeuvre_to_action(self.v_straight, 0.0), state
        return e.manoeuvre_to_action(float(command[j]), float(kap[j])), state


def ramps(speed_now: float, commands, dt_s: float, accel_max_m_s2: float) -> tuple:
    """(reached speeds [m/s], a_x [m/s^2]) arrays of the env's rate-limited ramp
    (``vector_step.speed_ramp``) from ``speed_now`` [m/s] to each of ``commands`` [m/s]."""
    out = np.array([speed_ramp(speed_now, float(v), dt_s, accel_max_m_s2) for v in commands])
    return out[:, 0], out[:, 1]


def _margins(turns, straight):
    """(turn margins, straight margins, turn-centre shifts s0 [m]) of the solver's batches:
    margin 1 - max utilisation, -1 where not traversable; s0 0 there."""
    t_margin = np.where(turns.traversable, turns.margin.filled(-1.0), -1.0)
    s_margin = np.where(straight.traversable, straight.margin.filled(-1.0), -1.0)
    return t_margin, s_margin, turns.turn_centre_shift_m.filled(0.0)


def make_policy(name: str, env, seed=None):
    """A policy by name ("random", "naive" or "oracle") for ``env`` (see module doc)."""
    classes = {"random": RandomPolicy, "naive": NaivePolicy, "oracle": OraclePolicy}
    if name not in classes:
        raise ValueError(f"policy must be one of {POLICIES}, got {name!r}")
    return classes[name](env, seed=seed)
