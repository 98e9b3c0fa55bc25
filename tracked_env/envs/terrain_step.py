"""TrackedTerrain-v0's step, compiled: the one owner of the terrain step for the single env
(N = 1) and the native vector env (N envs in one call, parallel threads over the envs).

A step of env k, all in numba: the action becomes a manoeuvre (``vector_step.manoeuvre``),
the segment is driven over env k's terrain by the segment model's own compiled loop
(``tracked_env.terrain.drive._drive_loop``: sub-steps of ``substep_count``, each judged by
``kernel.solve_into`` on the soil, grade and side slope under the vehicle, docs/model.md
§9), then come the contact under the final pose, the reward terms, cost, energy,
termination, the waypoint switch and the observation (the egocentric grid of
``Terrain.egocentric_into``, ``observation.observe_into``'s head, the inclination, the grid
channels). Python keeps the resets (the episode draw of ``TrackedTerrainEnv``), the draws
of the measurement and perception noise (from each env's generator before the compiled
call, in the order the single env draws them) and the opt-in route hint.

Arrays (float64 unless said): ``cfg`` (``N_CFG``: ``C_*``), per env ``state`` (N,
``N_STATE``: ``S_*``; the slots shared with ``vector_step`` are ``step_slots``'s, this
step's own follow them), ``targets`` (N, T, 2: the waypoints then the goal, (x, y) [m]),
``fields`` (N, 3, ny, nx: heights [m], dh/dx, dh/dy), ``soil`` (N, ny, nx, int64 palette
indices), ``params`` (N, P, 2, ``kernel.N_PARAM``: each palette soil, left and right turn),
``strengths`` (N, P: the "noisy" perception's soil strengths [-]), ``actions`` (N, 2),
``noise`` (N, len(NOISY)) and ``soil_noise`` (N, g, g), the grid buffers ``rel``,
``index``, ``inside`` (N, g, g), and the outputs ``rows`` (N, n_max, ``kernel.N_OUT``:
each sub-step's kernel row), ``tables`` (N, n_max, ``drive.N_TABLE``), ``results`` (N,
``N_RESULT``: ``R_*``) and ``obs`` (N, obs, float32).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tracked_env.envs import vector_step as V
from tracked_env.envs.observation import (
    HEADROOM_OBS_HIGH,
    HEADROOM_OBS_LOW,
    NOISY,
    OBS_HIGH,
    OBS_LOW,
    accel_headroom,
    observe_into,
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
from tracked_env.physics.kinematics import hypot
from tracked_env.physics.params import G
from tracked_env.physics.solver import DEFAULT_QUADRATURE
from tracked_env.terrain.drive import (
    DRIVEN,
    FAILED,
    LEFT_MAP,
    N_TABLE,
    _drive_loop,
    count_substeps,
    substep_count,
)
from tracked_env.terrain.surface import _view, _window, under_compiled

STRENGTH_LOW, STRENGTH_HIGH = -1.0, 2.0
"""Bounds of the "noisy" perceived soil strength [-] (off the map: the low bound)."""

HEIGHT_BOUND = 2.0
"""The scaled relative heights are clipped to [-this, this]."""

# configuration slots: the shared ones (``step_slots``), then these
(C_MAX_STEP, C_MAX_TURN, C_HEIGHT_SCALE, C_CLASS, C_NOISY, C_NOISE_STD, C_MAP_ARENA, C_EXIT_FAILS) = range(
    N_CFG_SHARED, N_CFG_SHARED + 8
)
N_CFG = C_EXIT_FAILS + 1
"""The sub-step's caps: path [m] and heading [rad]; ``height_scale_m`` [m]; ``C_CLASS``,
``C_NOISY``: 1.0 with "class" or "noisy" perception; ``C_NOISE_STD``: the
perception_noise_std [-]; ``C_MAP_ARENA``: 1.0 with map views in the arena's frame;
``C_EXIT_FAILS``: 1.0 when leaving the map ends the episode as a failure
(``arena_exit`` "fail")."""

# per-env state slots: the shared ones, then these
(S_GRADE, S_SIDE, S_SOIL, S_TARGET, S_TARGETS, S_X0, S_Y0, S_CELL, S_PALETTE, S_HEIGHT) = range(
    N_STATE_SHARED, N_STATE_SHARED + 10
)
N_STATE = S_HEIGHT + 1
"""Grade and side slope under the vehicle [rad], its palette index, the current target's
index in ``targets`` and their number, the map's origin (x0, y0) [m] and cell [m], its
palette's length, the ground height under the vehicle [m] (with the grade, side slope and
index: ``Terrain.under`` at its pose). The shared ``S_HEADROOM`` is the least thrust
headroom over the last segment's sub-steps."""

# per-env step results: the shared ones, then these
(R_STATUS, R_COUNT, R_H, R_CLOSEST, R_SPEED_FROM, R_CURVATURE, R_REACHED, R_SPEED_TO) = range(
    N_RESULT_SHARED, N_RESULT_SHARED + 8
)
N_RESULT = R_SPEED_TO + 1
"""How the sub-step loop ended (``drive.DRIVEN`` ...), the sub-steps judged, their duration
[s], the closest approach to the target [m], the speed at the step's start [m/s], the
curvature driven [1/m] (0: straight), reached the target (0/1), the speed the ramp ends at
(``vector_step.speed_ramp``: the command, or where ``accel_max_m_s2`` let it get) [m/s]. The
shared ``R_ACCEL`` is the sub-steps' a_x [m/s^2]."""


MAP_CHANNELS = ("height", "soil")
"""Channels of a map view (uint8 codes, ``map_codes``): relative height / height_scale_m in
[-2, 2] mapped onto [0, 255] (128: level with the vehicle, and off the map); the soil class
(index + 1) / palette length x 255 (0: off the map). The current target is in the vector
(``goal_distance``, ``goal_bearing_*``), not in the map views."""

POSE_OBS_NAMES = ("pose_x", "pose_y", "heading_cos", "heading_sin")
"""The vehicle's pose in the vector with a map view in the arena's frame (``map_frame``
"arena"), after the headroom: (x, y) [m] less the middle of the terrain's nodes, / half
their span, clipped to [-1, 1], and the heading's cos and sin."""
POSE_OBS_LOW, POSE_OBS_HIGH = (-1.0,) * 4, (1.0,) * 4

MAP_VIEWS = ("map", "near_map")
"""The map views in order (their keys in the Dict observation, their order in the flat one
after the vector): the prior map at ``map_resolution_m`` within ``map_radius_m``, and the
near prior map at ``near_map_resolution_m`` within ``near_map_radius_m``."""


def format_observation(fmt: str, vector: np.ndarray, views: tuple):
    """The observation (or a batch of them, leading axis N) in format ``fmt`` from the
    vector entries (float32, (n,) or (N, n)) and the map views' codes (one per
    ``MAP_VIEWS``, uint8, (2, G, G) or (N, 2, G, G); G = 0: no such view): see
    ``terrain_env.observation_space``. Copies."""
    shown = [(name, codes) for name, codes in zip(MAP_VIEWS, views) if codes.size]
    if fmt == "flat":
        if not shown:
            return vector.copy()
        lead = vector.shape[:-1]
        return np.concatenate(
            (vector, *(codes.reshape(*lead, -1) / np.float32(255) for _, codes in shown)),
            axis=-1,
            dtype=np.float32,
        )
    out = {"vector": vector.copy()}
    for name, codes in shown:
        out[name] = codes.copy()
    return out


@nb.njit(cache=True)
def _observe_into(
    x,
    y,
    psi,
    gx,
    gy,
    speed,
    kappa,
    track,
    time_left,
    extra,
    goal_max_m,
    speed_max_m_s,
    radius_min_m,
    noise,
    low,
    high,
    grade,
    side_slope,
    rel,
    index,
    height_scale_m,
    bound,
    palette_size,
    out,
):
    """Write the observation vector up to the route hint into the float32 ``out``:
    ``observe_into``'s entries (``track``: the 6 ``measure`` values; ``extra``: the headroom
    / g, or nothing), the grade and side slope [rad] / (pi / 2), then the grid channels,
    flattened row-major: rel / height_scale_m clipped to [-bound, bound], and with
    ``palette_size`` > 0 the "class" soil (index + 1) / palette_size (0 off the map, index
    -1; "noisy": ``_observe_slot``)."""
    head = low.size
    values = np.empty(6)
    for j in range(6):
        values[j] = track[j]
    observe_into(
        x,
        y,
        psi,
        gx,
        gy,
        speed,
        kappa,
        values,
        time_left,
        extra,
        goal_max_m,
        speed_max_m_s,
        radius_min_m,
        noise,
        low,
        high,
        out[:head],
    )
    half = 0.5 * math.pi
    out[head] = grade / half
    out[head + 1] = side_slope / half
    cols = rel.shape[1]
    heights, soil = head + 2, head + 2 + rel.size
    for a in range(rel.shape[0]):
        for b in range(cols):
            v = rel[a, b] / height_scale_m
            out[heights + a * cols + b] = -bound if v < -bound else bound if v > bound else v
            if palette_size > 0:
                out[soil + a * cols + b] = (index[a, b] + 1) / palette_size


@nb.njit(cache=True)
def map_codes(
    fields,
    soil,
    x0,
    y0,
    cell,
    x,
    y,
    psi,
    window,
    offsets,
    rel,
    index,
    inside,
    height_scale_m,
    palette_size,
    out,
):
    """Write the map view about (x, y) [m] into the uint8 ``out`` (2, G, G), coded as
    ``MAP_CHANNELS`` says: of the prior map (``fields``, ``soil``, origin (x0, y0) and
    ``cell`` [m]) the egocentric grid of ``offsets`` [m] with heading ``psi`` [rad]
    (``_view``), or with ``window`` its G x G nodes about the node nearest (x, y), along the
    map's axes (``_window``). A point (x, y) beyond the prior's extent is referred to its
    nearest point on it."""
    ny, nx = soil.shape
    cx = min(max(x, x0), x0 + (nx - 1) * cell)
    cy = min(max(y, y0), y0 + (ny - 1) * cell)
    if window:
        _window(fields, soil, x0, y0, cell, cx, cy, rel, index, inside)
    else:
        _view(fields, soil, x0, y0, cell, cx, cy, psi, offsets, rel, index, inside)
    classes = np.empty(int(palette_size), np.uint8)  # the soil code of each palette index
    for i in range(classes.size):
        classes[i] = int(round((i + 1) * 255.0 / palette_size))
    g = offsets.size
    for a in range(g):
        for b in range(g):
            v = rel[a, b] / height_scale_m
            v = -2.0 if v < -2.0 else 2.0 if v > 2.0 else v
            out[0, a, b] = int(round((v + 2.0) * 63.75))
            out[1, a, b] = classes[index[a, b]] if inside[a, b] else 0


@nb.njit(cache=True)
def _observe_slot(
    k,
    state,
    targets,
    fields,
    soil,
    strengths,
    cfg,
    noise,
    soil_noise,
    low,
    high,
    rel,
    index,
    inside,
    offsets,
    prior,
    obs,
):
    """Write env k's observation (all but the route hint) into obs[k], and the codes of
    its map views (``prior``: per ``MAP_VIEWS`` entry, the prior maps' fields and soils,
    their grids (x0, y0, cell) [m], the view's offsets, its buffers and the uint8 codes,
    (N, 2, G, G); G = 0: no such view); False if its CG lies off its map (nothing
    written)."""
    st = state[k]
    x, y, psi = st[S_X], st[S_Y], st[S_PSI]
    t = int(st[S_TARGET])
    if (
        _view(
            fields[k],
            soil[k],
            st[S_X0],
            st[S_Y0],
            st[S_CELL],
            x,
            y,
            psi,
            offsets,
            rel[k],
            index[k],
            inside[k],
        )
        < 0
    ):
        return False
    out = obs[k]
    headroom, arena = cfg[C_HEADROOM] != 0.0, cfg[C_MAP_ARENA] != 0.0
    extra = np.empty((1 if headroom else 0) + (len(POSE_OBS_NAMES) if arena else 0))
    if headroom:
        extra[0] = st[S_HEADROOM] / G
    if arena:  # the pose in the arena (the middle of the terrain's nodes: its extent's)
        cell, ny, nx = st[S_CELL], fields.shape[2], fields.shape[3]
        half_x, half_y = 0.5 * (nx - 1) * cell, 0.5 * (ny - 1) * cell
        j = extra.size - len(POSE_OBS_NAMES)
        extra[j] = (x - st[S_X0] - half_x) / half_x
        extra[j + 1] = (y - st[S_Y0] - half_y) / half_y
        extra[j + 2], extra[j + 3] = math.cos(psi), math.sin(psi)
    gx, gy = targets[k, t, 0], targets[k, t, 1]
    _observe_into(
        x,
        y,
        psi,
        gx,
        gy,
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
        st[S_GRADE],
        st[S_SIDE],
        rel[k],
        index[k],
        cfg[C_HEIGHT_SCALE],
        HEIGHT_BOUND,
        int(st[S_PALETTE]) if cfg[C_CLASS] != 0.0 else 0,
        out,
    )
    if cfg[C_NOISY] != 0.0:  # the perceived strength + N(0, std), clipped; off the map: low
        g, cells = rel.shape[2], rel.shape[1] * rel.shape[2]
        start = low.size + 2 + cells
        noisy = cfg[C_NOISE_STD] > 0.0
        for a in range(rel.shape[1]):
            for b in range(g):
                v = STRENGTH_LOW
                if inside[k, a, b]:
                    v = strengths[k, index[k, a, b]]
                    if noisy:
                        v = v + soil_noise[k, a, b]
                    v = STRENGTH_LOW if v < STRENGTH_LOW else STRENGTH_HIGH if v > STRENGTH_HIGH else v
                out[start + a * g + b] = v
    # prior is flat (a parallel loop takes no nested tuples): VIEW_ARRAYS arrays per view;
    # in the arena's frame the map view is the episode's (written by TerrainBatch.load) and
    # the near map view the near prior's nodes about the vehicle
    if not arena:
        _view_codes(k, prior[:VIEW_ARRAYS], x, y, psi, False, cfg[C_HEIGHT_SCALE], st[S_PALETTE])
    _view_codes(k, prior[VIEW_ARRAYS:], x, y, psi, arena, cfg[C_HEIGHT_SCALE], st[S_PALETTE])
    return True


VIEW_ARRAYS = 8
"""Arrays per map view in ``TerrainBatch.prior``."""


@nb.njit(cache=True)
def _view_codes(k, view, x, y, psi, window, height_scale_m, palette_size):
    """``map_codes`` of env k's map view ``view`` (``TerrainBatch.prior``'s arrays of one
    view), if it has one."""
    p_fields, p_soil, grid, map_offsets, mrel, mindex, minside, codes = view
    if map_offsets.size:
        map_codes(
            p_fields[k],
            p_soil[k],
            grid[k, 0],
            grid[k, 1],
            grid[k, 2],
            x,
            y,
            psi,
            window,
            map_offsets,
            mrel[k],
            mindex[k],
            minside[k],
            height_scale_m,
            palette_size,
            codes[k],
        )


@nb.njit(cache=True)
def observe_slot(
    k,
    state,
    targets,
    fields,
    soil,
    strengths,
    cfg,
    noise,
    soil_noise,
    low,
    high,
    rel,
    index,
    inside,
    offsets,
    prior,
    obs,
):
    """``_observe_slot`` for Python (after a reset)."""
    return _observe_slot(
        k,
        state,
        targets,
        fields,
        soil,
        strengths,
        cfg,
        noise,
        soil_noise,
        low,
        high,
        rel,
        index,
        inside,
        offsets,
        prior,
        obs,
    )


@nb.njit(cache=True)
def _step_terms(
    rows,
    x,
    y,
    gx,
    gy,
    d_before,
    success,
    progress_weight,
    time_penalty,
    dt,
    success_bonus,
    failure_penalty,
    terminal,
    cost_threshold,
    sprocket_m,
    h,
    left,
):
    """What a step reckons from its sub-steps' kernel rows (the last row: the verdict) once
    the vehicle is at (x, y) [m], the target (gx, gy) [m] at ``d_before`` [m] before: v0's
    reward terms (``vector_step.reward_terms``), its termination outcome code
    (``vector_step.termination_code``, -1: none), the step's cost [-] and energy [J]
    (``vector_step.segment_cost_energy``, sub-steps of ``h`` [s]) and the verdict's track
    measurements (``observation.track_values``; ``left``: a left turn)."""
    out = rows[rows.shape[0] - 1]
    code = int(out[K.O_REASON])
    traversable = code == K.TRAVERSABLE
    progress, time_term, success_term, failure_term = V.reward_terms(
        d_before,
        hypot(gx - x, gy - y),
        success,
        traversable,
        progress_weight,
        time_penalty,
        dt,
        success_bonus,
        failure_penalty,
    )
    cost, energy = V.segment_cost_energy(rows, cost_threshold, sprocket_m, dt, h)
    track = track_values(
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
    return (
        progress,
        time_term,
        success_term,
        failure_term,
        V.termination_code(success, code, terminal),
        cost,
        energy,
        track,
    )


@nb.njit(cache=True)
def _step_one(
    k,
    actions,
    state,
    targets,
    fields,
    soil,
    params,
    strengths,
    cfg,
    yn,
    yw,
    xn,
    xw,
    noise,
    soil_noise,
    low,
    high,
    rows,
    tables,
    results,
    rel,
    index,
    inside,
    offsets,
    prior,
    obs,
):
    """Step env k (``drive_segment``'s arithmetic with ``SolverJudge``, warm-starting the
    sub-steps after the first, as the single env has always stepped), the speed ramping from
    the vehicle's towards the command by ``vector_step.speed_ramp`` (its a_x on every
    sub-step, its end speed as ``speed_to``)."""
    st, res = state[k], results[k]
    speed, kappa = V.manoeuvre(
        actions[k, 0], actions[k, 1], cfg[C_SPEED_MIN], cfg[C_HALF_SPAN], cfg[C_CURVATURE_MAX]
    )
    x, y, psi, speed_from = st[S_X], st[S_Y], st[S_PSI], st[S_SPEED]
    t = int(st[S_TARGET])
    gx, gy = targets[k, t, 0], targets[k, t, 1]
    d_before = hypot(gx - x, gy - y)
    dt = cfg[C_DT]
    curvature = 0.0 if abs(kappa) <= cfg[C_STRAIGHT] else kappa
    speed_to, accel = V.speed_ramp(speed_from, speed, dt, cfg[C_ACCEL_MAX])
    n = count_substeps(max(speed_from, speed_to) * dt, curvature, cfg[C_MAX_STEP], cfg[C_MAX_TURN])
    h = dt / n
    radius = math.inf if curvature == 0.0 else 1.0 / abs(curvature)
    sigma = 1.0 if curvature > 0.0 else -1.0
    res[R_SPEED], res[R_KAPPA], res[R_ACCEL], res[R_H] = speed, kappa, accel, h
    res[R_SPEED_FROM], res[R_CURVATURE], res[R_SPEED_TO] = speed_from, curvature, speed_to
    x0, y0, cell = st[S_X0], st[S_Y0], st[S_CELL]
    status, count, fx, fy, fpsi, closest = _drive_loop(
        fields[k],
        soil[k],
        x0,
        y0,
        cell,
        params[k],
        x,
        y,
        psi,
        speed_from,
        accel,
        n,
        h,
        radius,
        sigma,
        0 if curvature >= 0.0 else 1,
        gx,
        gy,
        True,
        math.nan,
        yn,
        yw,
        xn,
        xw,
        cfg[C_TOL],
        rows[k],
        tables[k],
    )
    res[R_STATUS], res[R_COUNT], res[R_CLOSEST] = status, count, closest
    if status != DRIVEN and status != FAILED and status != LEFT_MAP:
        return  # off the map or outside the solver's ranges: Python raises
    failed = status == FAILED
    st[S_X], st[S_Y], st[S_PSI] = fx, fy, fpsi
    st[S_SPEED] = speed_to if status == DRIVEN else speed_from + accel * (count - 1) * h
    st[S_STEPS] += 1.0
    st[S_LAST_SPEED], st[S_LAST_KAPPA] = speed_to, kappa
    height, grade, side, where = under_compiled(fields[k], soil[k], x0, y0, cell, fx, fy, fpsi)
    st[S_HEIGHT], st[S_GRADE], st[S_SIDE], st[S_SOIL] = height, grade, side, where
    reached = not failed and closest <= cfg[C_GOAL_RADIUS]
    last = t + 1 >= int(st[S_TARGETS])
    success = reached and last
    progress, time_term, success_term, failure_term, code, cost, energy, track = _step_terms(
        rows[k, :count],
        fx,
        fy,
        gx,
        gy,
        d_before,
        success,
        cfg[C_PROGRESS],
        cfg[C_TIME_PENALTY],
        dt,
        cfg[C_SUCCESS_BONUS],
        cfg[C_FAILURE_PENALTY],
        cfg[C_TERMINAL:N_CFG_SHARED],
        cfg[C_COST_THRESHOLD],
        cfg[C_SPROCKET],
        h,
        kappa > 0.0,
    )
    for j in range(6):
        st[S_TRACK + j] = track[j]
    least = math.inf  # the segment's tightest sub-step
    for r in range(count):
        row = rows[k, r]
        least = min(
            least,
            accel_headroom(
                row[K.O_FO],
                row[K.O_FI],
                row[K.O_FMAX_O],
                row[K.O_FMAX_I],
                accel,
                cfg[C_MASS],
                int(row[K.O_REASON]) == K.TRAVERSABLE,
            ),
        )
    st[S_HEADROOM] = least
    if reached and not last:
        st[S_TARGET] = t + 1
    if code < 0 and status == LEFT_MAP and cfg[C_EXIT_FAILS] != 0.0:  # ends as a failure
        code, failure_term, cost = OUT_LEFT_ARENA, -cfg[C_FAILURE_PENALTY], 1.0
    res[R_REWARD] = progress + time_term + success_term + failure_term
    res[R_PROGRESS], res[R_TIME] = progress, time_term
    res[R_SUCCESS_TERM], res[R_FAILURE_TERM] = success_term, failure_term
    res[R_COST], res[R_ENERGY] = cost, energy
    res[R_SUCCESS], res[R_REACHED] = 1.0 if success else 0.0, 1.0 if reached else 0.0
    res[R_TERMINATED] = 1.0 if code >= 0 else 0.0
    if code < 0:
        code = (
            OUT_TIME_LIMIT
            if st[S_STEPS] >= cfg[C_MAX_STEPS]
            else OUT_LEFT_ARENA
            if status == LEFT_MAP
            else -1
        )
    res[R_TRUNCATED] = 1.0 if code >= 0 and res[R_TERMINATED] == 0.0 else 0.0
    res[R_OUTCOME] = code
    _observe_slot(
        k,
        state,
        targets,
        fields,
        soil,
        strengths,
        cfg,
        noise,
        soil_noise,
        low,
        high,
        rel,
        index,
        inside,
        offsets,
        prior,
        obs,
    )


NAN_ACTION = -2
"""``step_serial``'s code for an action holding a NaN (no env stepped)."""


@nb.njit(cache=True)
def _checked(results):
    """-1 if every env's sub-step loop ended ``DRIVEN``, ``FAILED`` or ``LEFT_MAP``, else
    the first env whose did not (a sub-step's start off the map, or its speed or inclination
    outside the solver's ranges: that env is not stepped)."""
    for k in range(results.shape[0]):
        status = results[k, R_STATUS]
        if status != DRIVEN and status != FAILED and status != LEFT_MAP:
            return k
    return -1


@nb.njit(cache=True)
def step_serial(
    actions,
    state,
    targets,
    fields,
    soil,
    params,
    strengths,
    cfg,
    yn,
    yw,
    xn,
    xw,
    noise,
    soil_noise,
    low,
    high,
    rows,
    tables,
    results,
    rel,
    index,
    inside,
    offsets,
    prior,
    obs,
):
    """Step every env in turn (the single env: N = 1); returns ``_checked``'s code."""
    if not V._finite(actions):
        return NAN_ACTION
    for k in range(actions.shape[0]):
        _step_one(
            k,
            actions,
            state,
            targets,
            fields,
            soil,
            params,
            strengths,
            cfg,
            yn,
            yw,
            xn,
            xw,
            noise,
            soil_noise,
            low,
            high,
            rows,
            tables,
            results,
            rel,
            index,
            inside,
            offsets,
            prior,
            obs,
        )
    return _checked(results)


@nb.njit(cache=True, parallel=True)
def step_parallel(
    actions,
    state,
    targets,
    fields,
    soil,
    params,
    strengths,
    cfg,
    yn,
    yw,
    xn,
    xw,
    noise,
    soil_noise,
    low,
    high,
    rows,
    tables,
    results,
    rel,
    index,
    inside,
    offsets,
    prior,
    obs,
):
    """``step_serial`` with the envs in parallel threads (the vector env); the same results
    (each env's arithmetic is its own; a numba cache entry is per function, hence two)."""
    if not V._finite(actions):
        return NAN_ACTION
    for k in nb.prange(actions.shape[0]):
        _step_one(
            k,
            actions,
            state,
            targets,
            fields,
            soil,
            params,
            strengths,
            cfg,
            yn,
            yw,
            xn,
            xw,
            noise,
            soil_noise,
            low,
            high,
            rows,
            tables,
            results,
            rel,
            index,
            inside,
            offsets,
            prior,
            obs,
        )
    return _checked(results)


def config_vector(cfg) -> np.ndarray:
    """The ``C_*`` slots of a ``TerrainEnvConfig``: the shared ones
    (``step_slots.shared_config``) and this step's own."""
    c = shared_config(cfg, N_CFG)
    c[C_MAX_STEP], c[C_MAX_TURN] = cfg.max_step_m, cfg.max_turn_rad
    c[C_HEIGHT_SCALE], c[C_CLASS] = cfg.height_scale_m, float(cfg.perception == "class")
    c[C_NOISY], c[C_NOISE_STD] = float(cfg.perception == "noisy"), cfg.perception_noise_std
    c[C_MAP_ARENA] = float(map_in_arena_frame(cfg))
    c[C_EXIT_FAILS] = float(cfg.arena_exit == "fail")
    return c


def map_in_arena_frame(cfg) -> bool:
    """Whether a ``TerrainEnvConfig`` has map views in the arena's frame (``map_frame``
    "arena", ``map_radius_m`` or ``near_map_radius_m`` > 0): then the vector holds the pose
    (``POSE_OBS_NAMES``)."""
    return cfg.map_frame == "arena" and (cfg.map_radius_m > 0.0 or cfg.near_map_radius_m > 0.0)


class TerrainBatch:
    """The state of N TrackedTerrain-v0 episodes and their step, for the single env (N = 1)
    and the native vector env. ``cfg``: a validated ``TerrainEnvConfig``; ``shape``: the
    maps' (ny, nx) nodes; ``offsets``: the egocentric grid's forward and left offsets [m];
    ``obs_size``: the observation vector's length (the route hint's entries last, written by
    the env); ``views``: per ``MAP_VIEWS`` entry, the view's offsets [m] (empty: no such
    view) and its prior maps' (ny, nx) nodes (fewer entries: the rest have none).
    ``map_obs`` holds the views' codes, one (N, 2, G, G) uint8 array per ``MAP_VIEWS``."""

    def __init__(self, cfg, n: int, shape: tuple, offsets: np.ndarray, obs_size: int, views: tuple = ()):
        self.cfg, self.n = cfg, n
        self.cfg_vector = config_vector(cfg)
        low, high = OBS_LOW, OBS_HIGH
        if cfg.observe_headroom:
            low, high = low + HEADROOM_OBS_LOW, high + HEADROOM_OBS_HIGH
        if self.cfg_vector[C_MAP_ARENA]:
            low, high = low + POSE_OBS_LOW, high + POSE_OBS_HIGH
        self.low, self.high = np.array(low, float), np.array(high, float)
        self.nodes = DEFAULT_QUADRATURE.nodes()
        self.offsets = np.asarray(offsets, float)
        g = self.offsets.size
        self.state = np.zeros((n, N_STATE))
        self.targets = np.zeros((n, 1, 2))
        self.fields = np.zeros((n, 3, *shape))
        self.soil = np.zeros((n, *shape), np.int64)
        self.params = np.zeros((n, 1, 2, K.N_PARAM))
        self.strengths = np.zeros((n, 1))
        self.noise = np.zeros((n, len(NOISY) if cfg.noise_std > 0.0 else 0))
        noisy = cfg.perception == "noisy" and cfg.perception_noise_std > 0.0
        self.soil_noise = np.zeros((n, g, g) if noisy else (n, 0, 0))
        self.rel, self.index = np.zeros((n, g, g)), np.zeros((n, g, g), np.int64)
        self.inside = np.zeros((n, g, g), bool)
        worst = substep_count(
            cfg.speed_max_m_s,
            cfg.speed_max_m_s,
            cfg.curvature_max_1_m,
            cfg.dt_s,
            cfg.max_step_m,
            cfg.max_turn_rad,
        )
        self._draws = bool(self.noise.shape[1] or self.soil_noise.shape[1])
        self.rows = np.zeros((n, worst, K.N_OUT))
        self.tables = np.zeros((n, worst, N_TABLE))
        self.results = np.zeros((n, N_RESULT))
        self.obs = np.zeros((n, obs_size), np.float32)
        views = tuple(views) + ((np.empty(0), (0, 0)),) * (len(MAP_VIEWS) - len(views))
        self.views = tuple((np.asarray(o, float), tuple(p)) for o, p in views)
        """Per ``MAP_VIEWS`` entry: (offsets [m], its prior maps' (ny, nx) nodes)."""
        arrays = [
            (
                np.zeros((n, 3, *p)),
                np.zeros((n, *p), np.int64),
                np.zeros((n, 3)),
                o,
                np.zeros((n, o.size, o.size)),
                np.zeros((n, o.size, o.size), np.int64),
                np.zeros((n, o.size, o.size), bool),
                np.zeros((n, len(MAP_CHANNELS), o.size, o.size), np.uint8),
            )
            for o, p in self.views
        ]
        self.prior = tuple(a for view in arrays for a in view)
        """The map views' arrays, as the compiled step takes them, flat: per ``MAP_VIEWS``
        entry ``VIEW_ARRAYS`` arrays, the prior maps' fields and soils, their grids (x0, y0,
        cell) [m], the offsets, the buffers and the codes."""
        self.map_obs = tuple(view[-1] for view in arrays)
        self._shown = [(name, view) for name, view in zip(MAP_VIEWS, arrays) if view[3].size]
        """(name, arrays) of the views there are, which ``load`` fills."""

    def load(
        self, k: int, terrain, params, strengths, pose, targets, speed, track, headroom=0.0, priors=()
    ) -> None:
        """Start env k's episode on ``terrain`` (its ``palette_params`` ``params`` and
        "noisy" ``strengths``) at ``pose`` (x, y [m], heading [rad]) and ``speed`` [m/s],
        with the ``targets`` (x, y) [m] in order (the goal last), the roll-in's ``track``
        measurements and thrust ``headroom`` [m/s^2], and the episode's prior maps
        (``Terrain``s, one per ``MAP_VIEWS`` entry that has a view)."""
        fields, soil, x0, y0, cell = terrain.grid
        if fields.shape[1:] != self.fields.shape[2:]:
            raise ValueError(
                f"terrain: every episode's map must have {self.fields.shape[2:]} "
                f"nodes (ny, nx), got {fields.shape[1:]}"
            )
        self._fit(len(targets), len(params))
        if self.n == 1:  # the single env reads its episode's map in place (the step never
            self.fields, self.soil = fields[None], soil[None]  # writes it): no 0.5 MB copy
        else:
            self.fields[k], self.soil[k] = fields, soil
        self.params[k, : len(params)] = params
        self.strengths[k, : len(strengths)] = strengths
        self.targets[k, : len(targets)] = targets
        st = self.state[k]
        st[S_X], st[S_Y], st[S_PSI] = pose
        st[S_SPEED] = st[S_LAST_SPEED] = speed
        st[S_STEPS] = st[S_LAST_KAPPA] = 0.0
        st[S_HEIGHT], st[S_GRADE], st[S_SIDE], st[S_SOIL] = under_compiled(
            fields, soil, x0, y0, cell, *(float(v) for v in pose)
        )
        st[S_TARGET], st[S_TARGETS] = 0.0, len(targets)
        st[S_X0], st[S_Y0], st[S_CELL], st[S_PALETTE] = x0, y0, cell, len(params)
        st[S_TRACK : S_TRACK + 6] = track
        st[S_HEADROOM] = headroom
        if len(priors) != len(self._shown):
            raise ValueError(
                f"priors: one prior map per map view ({[name for name, _ in self._shown]}), got {len(priors)}"
            )
        for (name, view), prior in zip(self._shown, priors):
            p_fields, p_soil, *grid = prior.grid
            if p_fields.shape[1:] != view[0].shape[2:]:
                raise ValueError(
                    f"priors: every episode's {name} prior map must have "
                    f"{view[0].shape[2:]} nodes, got {p_fields.shape[1:]}"
                )
            view[0][k], view[1][k], view[2][k] = p_fields, p_soil, grid
        if self.cfg_vector[C_MAP_ARENA]:  # the map view: its prior's nodes about the middle
            p_soil, (x0, y0, cell) = priors[0].soil_index, priors[0].grid[2:]
            _view_codes(
                k,
                self.prior[:VIEW_ARRAYS],
                x0 + 0.5 * (p_soil.shape[1] - 1) * cell,
                y0 + 0.5 * (p_soil.shape[0] - 1) * cell,
                0.0,
                True,
                self.cfg_vector[C_HEIGHT_SCALE],
                float(len(params)),
            )

    def _fit(self, targets: int, palette: int) -> None:
        """Widen ``targets`` and the palette arrays (``params``, ``strengths``) to hold an
        episode of that many targets and palette soils (a generated palette holds the
        features' soils too, so its length varies)."""
        for name, width in (("targets", targets), ("params", palette), ("strengths", palette)):
            old = getattr(self, name)
            if width > old.shape[1]:
                grown = np.zeros((self.n, width, *old.shape[2:]))
                grown[:, : old.shape[1]] = old
                setattr(self, name, grown)

    def draw_noise(self, k: int, rng) -> None:
        """Env k's measurement and perception noise of its next observation, from ``rng``
        in the single env's order."""
        if self.noise.shape[1]:
            self.noise[k] = rng.normal(0.0, self.cfg.noise_std, len(NOISY))
        if self.soil_noise.shape[1]:
            self.soil_noise[k] = rng.normal(0.0, self.cfg.perception_noise_std, self.soil_noise.shape[1:])

    def observe(self, k: int, rng) -> None:
        """Write env k's observation (after ``load``), its noise from ``rng``; ValueError if
        its CG lies off its map."""
        self.draw_noise(k, rng)
        if not observe_slot(
            k,
            self.state,
            self.targets,
            self.fields,
            self.soil,
            self.strengths,
            self.cfg_vector,
            self.noise,
            self.soil_noise,
            self.low,
            self.high,
            self.rel,
            self.index,
            self.inside,
            self.offsets,
            self.prior,
            self.obs,
        ):
            x, y = self.state[k, S_X], self.state[k, S_Y]
            raise ValueError(f"env {k}: the pose (x, y) = ({x!r}, {y!r}) [m] lies off its map")

    def step(self, actions, rngs, parallel: bool) -> None:
        """Step every env with ``actions`` (N, 2) [-]: each env's noise from ``rngs[k]``,
        then one compiled call (``parallel``: threads). ValueError, with nothing stepped or
        drawn, if an action holds a NaN; RuntimeError if a sub-step's speed or inclination
        lies outside the solver's ranges."""
        actions = np.asarray(actions, dtype=np.float64).reshape(self.n, 2)
        if self._draws:
            if np.isnan(actions).any():  # before any draw
                raise ValueError(f"action must be finite, got {actions!r}")
            for k in range(self.n):
                self.draw_noise(k, rngs[k])
        yn, yw, xn, xw = self.nodes
        k = (step_parallel if parallel else step_serial)(
            actions,
            self.state,
            self.targets,
            self.fields,
            self.soil,
            self.params,
            self.strengths,
            self.cfg_vector,
            yn,
            yw,
            xn,
            xw,
            self.noise,
            self.soil_noise,
            self.low,
            self.high,
            self.rows,
            self.tables,
            self.results,
            self.rel,
            self.index,
            self.inside,
            self.offsets,
            self.prior,
            self.obs,
        )
        if k == NAN_ACTION:
            raise ValueError(f"action must be finite, got {actions!r}")
        if k >= 0:
            raise RuntimeError(
                f"env {k}: a sub-step's start left the map or its speed or "
                f"inclination left the solver's ranges (status "
                f"{int(self.results[k, R_STATUS])}); its state is not stepped"
            )
