"""TrackedSoftSoil-v0's and -v1's step, compiled: the one owner of the step logic for the single env
(N = 1) and the native vector env (N envs in one call, parallel threads over the envs).

A step of env k, all in numba: the action becomes a manoeuvre (clipped; speed V [m/s],
signed curvature kappa [1/m]; with ``speed_ramp`` V is the set-point of ``speed_ramp``, the
rate-limited ramp), ``kernel.solve_into`` judges it (the same compiled solver as
``solve_turn``, cold-started), a traversable segment moves the pose
(``kinematics.COMPILED.segment``), then come the reward terms, cost, energy, termination,
truncation and the observation (``observation.observe_into``). Only the resets run in
Python (``SoftSoilBatch.reset_slot``: the soil and goal draws from the env's own
generator, the straight roll-in at V_min), and the measurement noise is drawn there before
the compiled call, from each env's generator in the order the single env draws it.

The arithmetic is the single env's of before, operation for operation, so its trajectories
are the recorded ones (tests/envs/test_v0_reference.py: bit for bit on one machine, to the
last bit a CPU's libm may move across machines); ``hypot`` and ``remainder`` are CPython's
(``tracked_env.physics.kinematics``).

Arrays (float64 unless said): ``cfg`` (``N_CFG``, the ``C_*`` slots), per env ``state``
(N, ``N_STATE``: ``S_*``; the slots shared with ``terrain_step`` are ``step_slots``'s, this
step's own follow them), ``params`` (N, 2, ``kernel.N_PARAM``: left and right turn),
``actions`` (N, 2), ``noise`` (N, len(NOISY)), and the outputs ``verdicts``
(N, ``kernel.N_OUT``), ``results`` (N, ``N_RESULT``: ``R_*``) and ``obs`` (N, obs, float32).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tracked_env.envs.observation import (
    NOISY,
    accel_headroom,
    bounds,
    draw_noise,
    headroom,
    measure,
    observe_into,
    soil_features,
    track_values,
)
from tracked_env.envs.step_slots import (
    C_ACCEL_MAX,
    C_COST_THRESHOLD,
    C_CURVATURE_MAX,
    C_DT,
    C_FAILURE_PENALTY,
    C_GOAL_MAX,
    C_GOAL_RADIUS,
    C_HALF_SPAN,
    C_HEADROOM,
    C_MASS,
    C_MAX_STEPS,
    C_PROGRESS,
    C_RADIUS_MIN,
    C_SPEED_MAX,
    C_SPEED_MIN,
    C_SPROCKET,
    C_STRAIGHT,
    C_SUCCESS_BONUS,
    C_TERMINAL,
    C_TIME_PENALTY,
    C_TOL,
    N_CFG_SHARED,
    N_RESULT_SHARED,
    N_STATE_SHARED,
    OUT_LEFT_ARENA,
    OUT_SUCCESS,
    OUT_TIME_LIMIT,
    R_ACCEL,
    R_COST,
    R_ENERGY,
    R_FAILURE_TERM,
    R_KAPPA,
    R_OUTCOME,
    R_PROGRESS,
    R_REWARD,
    R_SPEED,
    R_SUCCESS,
    R_SUCCESS_TERM,
    R_TERMINATED,
    R_TIME,
    R_TRUNCATED,
    S_HEADROOM,
    S_LAST_KAPPA,
    S_LAST_SPEED,
    S_PSI,
    S_SPEED,
    S_STEPS,
    S_TRACK,
    S_X,
    S_Y,
    shared_config,
)
from tracked_env.physics import kernel as K
from tracked_env.physics.catalogue import load_soil
from tracked_env.physics.kinematics import COMPILED, hypot
from tracked_env.physics.params import G, Soil
from tracked_env.physics.solver import DEFAULT_QUADRATURE, solve_turn

# configuration slots: the shared ones (``step_slots``), then these
C_RAMP, C_ARENA, C_N_SOIL_OBS = range(N_CFG_SHARED, N_CFG_SHARED + 3)
N_CFG = C_N_SOIL_OBS + 1
"""``C_RAMP``: 1.0 with ``speed_ramp``; ``C_ARENA``: the arena's half size [m];
``C_N_SOIL_OBS``: the soil entries observed (0 or 4)."""

# per-env state slots: the shared ones, then the goal x, y [m] and the 4 soil features
S_GX, S_GY, S_SOIL = range(N_STATE_SHARED, N_STATE_SHARED + 3)
N_STATE = S_SOIL + 4

# per-env step results: the shared ones, then the segment's start pose, turn centre and
# angle (for the renderer)
R_X0, R_Y0, R_PSI0, R_OX, R_OY, R_ANGLE = range(N_RESULT_SHARED, N_RESULT_SHARED + 6)
N_RESULT = R_ANGLE + 1


@nb.njit(cache=True)
def manoeuvre(a0, a1, speed_min, half_span, curvature_max):
    """(speed [m/s], signed curvature [1/m]) of the action (a0, a1) [-], each clipped to
    [-1, 1]: V = V_min + (a0 + 1) half_span, kappa = a1 curvature_max."""
    a0 = -1.0 if a0 < -1.0 else 1.0 if a0 > 1.0 else a0
    a1 = -1.0 if a1 < -1.0 else 1.0 if a1 > 1.0 else a1
    return speed_min + (a0 + 1.0) * half_span, a1 * curvature_max


@nb.njit(cache=True)
def speed_ramp(speed_from, command, dt, accel_max):
    """The rate-limited speed set-point, the one drive controller of both envs
    (docs/environment.md, "Speed command"): over a segment of ``dt`` [s] the speed ramps
    linearly from ``speed_from`` towards ``command`` [m/s] at a_x = (command - speed_from)
    / dt, limited to |a_x| <= ``accel_max`` [m/s^2] (inf: no limit, the ramp ends at the
    command). Returns (the speed at the segment's end [m/s], a_x [m/s^2]); unlimited, the
    end speed is ``command`` itself (bit for bit)."""
    accel = (command - speed_from) / dt
    if accel > accel_max:
        return speed_from + accel_max * dt, accel_max
    if accel < -accel_max:
        return speed_from - accel_max * dt, -accel_max
    return command, accel


@nb.njit(cache=True)
def reward_terms(
    d_before, d_after, success, traversable, progress_weight, time_penalty, dt, success_bonus, failure_penalty
):
    """(progress, time, success, failure) reward terms of a step [-]: goal distance before
    and after [m], the success and traversable flags, and the config's weights [1/m, 1/s,
    -, -] and dt [s]."""
    return (
        progress_weight * (d_before - d_after),
        -time_penalty * dt,
        success_bonus if success else 0.0,
        0.0 if traversable else -failure_penalty,
    )


@nb.njit(cache=True)
def step_cost(traversable, u_o, u_i, threshold):
    """1.0 on a failing step or one whose larger track utilisation exceeds ``threshold``."""
    if not traversable:
        return 1.0
    u = u_o if u_o > u_i else u_i
    return 1.0 if u > threshold else 0.0


@nb.njit(cache=True)
def track_energy(f_o, f_i, w_o, w_i, sprocket_m, dt):
    """Sum over tracks of |F r omega| dt [J] (thrust F [N], sprocket speed omega [rad/s];
    over the tracks that have both, NaN: none)."""
    energy = 0.0
    if not math.isnan(f_o) and not math.isnan(w_o):
        energy += abs(f_o * sprocket_m * w_o)
    if not math.isnan(f_i) and not math.isnan(w_i):
        energy += abs(f_i * sprocket_m * w_i)
    return energy * dt


@nb.njit(cache=True)
def segment_cost_energy(rows, threshold, sprocket_m, dt, h):
    """(cost [-], energy [J]) of a terrain step's sub-steps, each of duration ``h`` [s] in a
    step of ``dt`` [s], from their kernel rows (n, ``kernel.N_OUT``): the largest
    ``step_cost`` and the sum of ``track_energy`` x h / dt, in sub-step order."""
    cost, energy = 0.0, 0.0
    for k in range(rows.shape[0]):
        out = rows[k]
        c = step_cost(out[K.O_REASON] == K.TRAVERSABLE, out[K.O_U_O], out[K.O_U_I], threshold)
        cost = c if c > cost else cost
        energy += track_energy(out[K.O_FO], out[K.O_FI], out[K.O_W_O], out[K.O_W_I], sprocket_m, dt) * (
            h / dt
        )
    return cost, energy


@nb.njit(cache=True)
def termination_code(success, reason_code, terminal):
    """The outcome code of a terminating step (success, or a failure whose kernel reason
    code is flagged in ``terminal``, indexed by code), or -1."""
    if success:
        return OUT_SUCCESS
    if reason_code != K.TRAVERSABLE and terminal[reason_code] != 0.0:
        return reason_code
    return -1


@nb.njit(cache=True)
def truncation_code(steps, max_steps, x, y, half):
    """The outcome code of a truncation (``steps`` >= ``max_steps``; the CG (x, y) [m]
    outside the square arena |x|, |y| <= ``half``), or -1."""
    if steps >= max_steps:
        return OUT_TIME_LIMIT
    if not (-half <= x <= half and -half <= y <= half):
        return OUT_LEFT_ARENA
    return -1


@nb.njit(cache=True)
def _observe(k, state, cfg, noise, low, high, obs):
    st = state[k]
    n_soil = int(cfg[C_N_SOIL_OBS])
    extra = np.empty(obs.shape[1] - 12)  # the soil entries, then the headroom / g
    extra[:n_soil] = st[S_SOIL : S_SOIL + n_soil]
    if cfg[C_HEADROOM] != 0.0:
        extra[n_soil] = st[S_HEADROOM] / G
    observe_into(
        st[S_X],
        st[S_Y],
        st[S_PSI],
        st[S_GX],
        st[S_GY],
        st[S_LAST_SPEED],
        st[S_LAST_KAPPA],
        st[S_TRACK : S_TRACK + 6],
        1.0 - st[S_STEPS] / cfg[C_MAX_STEPS],
        extra,
        cfg[C_GOAL_MAX],
        cfg[C_SPEED_MAX],
        cfg[C_RADIUS_MIN],
        noise[k],
        low,
        high,
        obs[k],
    )


@nb.njit(cache=True)
def observe_slot(k, state, cfg, noise, low, high, obs):
    """Write env k's observation into obs[k] (after a reset)."""
    _observe(k, state, cfg, noise, low, high, obs)


@nb.njit(cache=True)
def _step_one(k, actions, state, params, cfg, yn, yw, xn, xw, noise, low, high, verdicts, results, obs):
    st, res, out = state[k], results[k], verdicts[k]
    speed, kappa = manoeuvre(
        actions[k, 0], actions[k, 1], cfg[C_SPEED_MIN], cfg[C_HALF_SPAN], cfg[C_CURVATURE_MAX]
    )
    left = kappa > 0.0
    reached, moved, accel = speed, speed, 0.0
    if cfg[C_RAMP] != 0.0:  # a rate-limited ramp from the vehicle's speed: its mean speed, a_x
        reached, accel = speed_ramp(st[S_SPEED], speed, cfg[C_DT], cfg[C_ACCEL_MAX])
        moved = 0.5 * (st[S_SPEED] + reached)
    if abs(kappa) <= cfg[C_STRAIGHT]:
        radius, turn = math.inf, 0  # straight running: the left-turn convention
    else:
        radius, turn = 1.0 / abs(kappa), 0 if left else 1
    K.solve_into(
        params[k, turn],
        moved,
        radius,
        0.0,
        0.0,
        accel,
        K.GENERAL,
        0.0,
        yn,
        yw,
        xn,
        xw,
        cfg[C_TOL],
        math.nan,
        out,
    )
    code = int(out[K.O_REASON])
    traversable = code == K.TRAVERSABLE
    x, y, psi, gx, gy = st[S_X], st[S_Y], st[S_PSI], st[S_GX], st[S_GY]
    d_before = closest = hypot(gx - x, gy - y)
    ox, oy, angle = x, y, 0.0
    if traversable:
        nx, ny, npsi, ox, oy, angle, closest = COMPILED.segment(
            x, y, psi, moved, radius, out[K.O_S0], 1.0 if left else -1.0, cfg[C_DT], gx, gy
        )
        st[S_X], st[S_Y], st[S_PSI] = nx, ny, npsi
        st[S_SPEED] = reached
    res[R_X0], res[R_Y0], res[R_PSI0], res[R_OX], res[R_OY], res[R_ANGLE] = x, y, psi, ox, oy, angle
    st[S_STEPS] += 1.0
    st[S_LAST_SPEED], st[S_LAST_KAPPA] = reached, kappa
    st[S_TRACK : S_TRACK + 6] = track_values(
        out[K.O_FO],
        out[K.O_FI],
        out[K.O_FMAX_O],
        out[K.O_FMAX_I],
        out[K.O_I_O],
        out[K.O_I_I],
        out[K.O_MU_T],
        out[K.O_MARGIN],
        traversable,
        left,
    )
    st[S_HEADROOM] = accel_headroom(
        out[K.O_FO], out[K.O_FI], out[K.O_FMAX_O], out[K.O_FMAX_I], accel, cfg[C_MASS], traversable
    )
    success = traversable and closest <= cfg[C_GOAL_RADIUS]
    progress, time_term, success_term, failure_term = reward_terms(
        d_before,
        hypot(gx - st[S_X], gy - st[S_Y]),
        success,
        traversable,
        cfg[C_PROGRESS],
        cfg[C_TIME_PENALTY],
        cfg[C_DT],
        cfg[C_SUCCESS_BONUS],
        cfg[C_FAILURE_PENALTY],
    )
    res[R_REWARD] = progress + time_term + success_term + failure_term
    res[R_PROGRESS], res[R_TIME] = progress, time_term
    res[R_SUCCESS_TERM], res[R_FAILURE_TERM] = success_term, failure_term
    res[R_COST] = step_cost(traversable, out[K.O_U_O], out[K.O_U_I], cfg[C_COST_THRESHOLD])
    res[R_ENERGY] = track_energy(
        out[K.O_FO], out[K.O_FI], out[K.O_W_O], out[K.O_W_I], cfg[C_SPROCKET], cfg[C_DT]
    )
    res[R_SUCCESS] = 1.0 if success else 0.0
    outcome = termination_code(success, code, cfg[C_TERMINAL:N_CFG_SHARED])
    res[R_TERMINATED] = 1.0 if outcome >= 0 else 0.0
    if outcome < 0:
        outcome = truncation_code(st[S_STEPS], cfg[C_MAX_STEPS], st[S_X], st[S_Y], cfg[C_ARENA])
    res[R_TRUNCATED] = 1.0 if outcome >= 0 and res[R_TERMINATED] == 0.0 else 0.0
    res[R_OUTCOME] = outcome
    res[R_SPEED], res[R_KAPPA], res[R_ACCEL] = speed, kappa, accel
    _observe(k, state, cfg, noise, low, high, obs)


@nb.njit(cache=True)
def _finite(actions):
    for k in range(actions.shape[0]):
        if math.isnan(actions[k, 0]) or math.isnan(actions[k, 1]):
            return False
    return True


@nb.njit(cache=True)
def step_serial(actions, state, params, cfg, yn, yw, xn, xw, noise, low, high, verdicts, results, obs):
    """Step every env in turn (the single env: N = 1); False, with nothing stepped, if an
    action holds a NaN."""
    if not _finite(actions):
        return False
    for k in range(actions.shape[0]):
        _step_one(k, actions, state, params, cfg, yn, yw, xn, xw, noise, low, high, verdicts, results, obs)
    return True


@nb.njit(cache=True, parallel=True)
def step_parallel(actions, state, params, cfg, yn, yw, xn, xw, noise, low, high, verdicts, results, obs):
    """``step_serial`` with the envs in parallel threads (the vector env); the same results
    (each env's arithmetic is its own). Its own function: a numba cache entry is per
    function, so one function compiled twice would load the other's build."""
    if not _finite(actions):
        return False
    for k in nb.prange(actions.shape[0]):
        _step_one(k, actions, state, params, cfg, yn, yw, xn, xw, noise, low, high, verdicts, results, obs)
    return True


def config_vector(cfg) -> np.ndarray:
    """The ``C_*`` slots of an ``EnvConfig``: the shared ones (``step_slots.shared_config``)
    and this step's own."""
    c = shared_config(cfg, N_CFG)
    c[C_RAMP], c[C_ARENA] = float(cfg.speed_ramp), cfg.arena_half_size_m
    c[C_N_SOIL_OBS] = 4.0 if cfg.observe_soil else 0.0
    return c


class SoftSoilBatch:
    """The state of N TrackedSoftSoil-v0 episodes and their step, for the single env (N = 1)
    and the native vector env. ``cfg``: a validated ``EnvConfig``."""

    def __init__(self, cfg, n: int):
        self.cfg, self.n = cfg, n
        self.cfg_vector = config_vector(cfg)
        low, high = bounds(cfg.observe_soil, cfg.observe_headroom)
        self.low, self.high = np.array(low, float), np.array(high, float)
        self.nodes = DEFAULT_QUADRATURE.nodes()
        self.state = np.zeros((n, N_STATE))
        self.params = np.zeros((n, 2, K.N_PARAM))
        self.noise = np.zeros((n, len(NOISY) if cfg.noise_std > 0.0 else 0))
        self.verdicts = np.zeros((n, K.N_OUT))
        self.results = np.zeros((n, N_RESULT))
        self.obs = np.zeros((n, len(low)), np.float32)
        self.soils: list = [None] * n
        """Each env's ``Soil`` (perturbed when drawn)."""
        self.roll_ins: list = [None] * n
        """Each env's ``TurnResult`` of the straight roll-in at V_min after its reset."""

    def reset_slot(self, k: int, rng, options: dict | None = None) -> None:
        """Start env k's episode: its soil and goal (drawn from ``rng`` unless
        ``options`` force them: ``{"soil": Soil or name, "goal": (x, y) [m]}``), the pose at
        the origin heading +x and the straight roll-in at V_min; writes obs[k]."""
        cfg, st = self.cfg, self.state[k]
        options = options or {}
        unknown = set(options) - {"soil", "goal"}
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {sorted(unknown)}; valid: soil, goal")
        if options.get("soil") is not None:
            s = options["soil"]
            soil = s if isinstance(s, Soil) else load_soil(s)
        else:
            soil = cfg.soils.draw(rng, cfg.soil_perturbation)
        half = cfg.arena_half_size_m
        if options.get("goal") is not None:
            gx, gy = (float(v) for v in options["goal"])
            if not (abs(gx) <= half and abs(gy) <= half):
                raise ValueError(
                    f"reset option goal [m] must lie inside the arena "
                    f"|x|, |y| <= {half:g}, got {options['goal']!r}"
                )
        else:
            d = float(rng.uniform(*cfg.goal_distance_m))
            bearing = float(rng.uniform(-math.pi, math.pi))
            gx, gy = d * math.cos(bearing), d * math.sin(bearing)
        self.soils[k] = soil
        self.params[k, 0] = K.pack(cfg.vehicle, soil, "left")
        self.params[k, 1] = K.pack(cfg.vehicle, soil, "right")
        if cfg.observe_soil:
            st[S_SOIL : S_SOIL + 4] = soil_features(cfg.vehicle, soil, cfg.speed_min_m_s)
        # the vehicle starts rolling straight at V_min: the first observation carries that
        # straight run's track measurements (thrust demand against F_max, slips)
        roll_in = solve_turn(cfg.vehicle, soil, cfg.speed_min_m_s, math.inf)
        self.roll_ins[k] = roll_in
        st[S_X] = st[S_Y] = st[S_PSI] = st[S_STEPS] = st[S_LAST_KAPPA] = 0.0
        st[S_GX], st[S_GY] = gx, gy
        st[S_SPEED] = st[S_LAST_SPEED] = cfg.speed_min_m_s
        st[S_TRACK : S_TRACK + 6] = measure(roll_in, left=False)
        st[S_HEADROOM] = headroom(roll_in, cfg.vehicle.mass_kg)
        if self.noise.shape[1]:
            self.noise[k] = draw_noise(rng, cfg.noise_std)
        observe_slot(k, self.state, self.cfg_vector, self.noise, self.low, self.high, self.obs)

    def step(self, actions, rngs, parallel: bool) -> None:
        """Step every env with ``actions`` (N, 2) [-]: noise from ``rngs[k]`` (the envs'
        generators) when ``noise_std`` > 0, then one compiled call (``parallel``: threads).
        ValueError, with nothing stepped, if an action holds a NaN."""
        actions = np.asarray(actions, dtype=np.float64).reshape(self.n, 2)
        if self.noise.shape[1]:
            if np.isnan(actions).any():  # before any draw
                raise ValueError(f"action must be finite, got {actions!r}")
            std = self.cfg.noise_std
            for k in range(self.n):
                self.noise[k] = rngs[k].normal(0.0, std, len(NOISY))
        yn, yw, xn, xw = self.nodes
        if not (step_parallel if parallel else step_serial)(
            actions,
            self.state,
            self.params,
            self.cfg_vector,
            yn,
            yw,
            xn,
            xw,
            self.noise,
            self.low,
            self.high,
            self.verdicts,
            self.results,
            self.obs,
        ):
            raise ValueError(f"action must be finite, got {actions!r}")
