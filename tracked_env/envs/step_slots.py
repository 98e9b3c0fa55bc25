"""The slots both compiled steps share, numbered once, and the one decoder of their results.

``tracked_env.envs.vector_step`` (TrackedSoftSoil's step) and
``tracked_env.envs.terrain_step`` (TrackedTerrain's) keep, per call, a configuration
vector ``cfg`` (``C_*`` slots), a state row per env (``S_*``) and a result row per env
(``R_*``), all float64. The slots they share are numbered here; each module numbers its own
after them, from ``N_CFG_SHARED``, ``N_STATE_SHARED`` and ``N_RESULT_SHARED``.
``shared_config`` fills the shared configuration slots from a validated
``tracked_env.envs.config.SharedConfig``; ``decode_step`` turns a step's results into what
``step`` returns, the same for the single envs and the native vector envs.
"""

from __future__ import annotations

import numpy as np

from tracked_env.physics.solver import DEFAULT_QUADRATURE, REASONS

# configuration slots
(
    C_SPEED_MIN,
    C_HALF_SPAN,
    C_CURVATURE_MAX,
    C_STRAIGHT,
    C_DT,
    C_GOAL_RADIUS,
    C_PROGRESS,
    C_TIME_PENALTY,
    C_SUCCESS_BONUS,
    C_FAILURE_PENALTY,
    C_COST_THRESHOLD,
    C_MAX_STEPS,
    C_GOAL_MAX,
    C_SPEED_MAX,
    C_RADIUS_MIN,
    C_SPROCKET,
    C_TOL,
    C_ACCEL_MAX,
    C_MASS,
    C_HEADROOM,
    C_TERMINAL,
) = range(21)
N_CFG_SHARED = C_TERMINAL + len(REASONS) + 1
"""V_min [m/s], half the speed span [m/s], 1 / R_min and the straight-running curvature
[1/m], dt [s], the goal radius [m], the reward weights [1/m, 1/s, -, -], the cost
threshold [-], max_steps [segments], the largest goal distance [m], V_max [m/s], R_min [m],
the sprocket radius [m], the solver's tolerance, the ramp's limit |a_x| [m/s^2] (inf: none),
the vehicle's mass [kg], 1.0 when the headroom entry is observed; then ``C_TERMINAL +
code``: 1.0 where the failure of kernel reason code ``code`` terminates."""

# per-env state slots
S_X, S_Y, S_PSI, S_SPEED, S_STEPS, S_LAST_SPEED, S_LAST_KAPPA, S_HEADROOM, S_TRACK = range(9)
N_STATE_SHARED = S_TRACK + 6
"""x, y [m], heading [rad], the vehicle's speed [m/s], steps [segments], the speed the
last segment ended at (commanded; with a ramp, where its rate limit let it get) [m/s] and
its curvature [1/m], its thrust headroom for speeding up [m/s^2]
(``observation.accel_headroom``), its 6 track measurements."""

# per-env step results
(
    R_REWARD,
    R_PROGRESS,
    R_TIME,
    R_SUCCESS_TERM,
    R_FAILURE_TERM,
    R_COST,
    R_ENERGY,
    R_SUCCESS,
    R_OUTCOME,
    R_TERMINATED,
    R_TRUNCATED,
    R_SPEED,
    R_KAPPA,
    R_ACCEL,
) = range(14)
N_RESULT_SHARED = R_ACCEL + 1
"""Reward and its 4 terms, cost [-], energy [J], success, outcome code (``OUTCOME_CODES``,
-1: none), terminated, truncated (0/1), the commanded speed [m/s] and curvature [1/m], the
ramp's a_x [m/s^2]."""

OUTCOME_CODES = ("success", *REASONS, "time_limit", "left_arena")
"""Outcome code -> ``info["outcome"]`` (-1: none); a failure's code is the kernel's reason
code (``REASONS`` in order from 1), so ``tracked_env.envs.episodes.OUTCOMES`` in order."""
OUT_SUCCESS, OUT_TIME_LIMIT, OUT_LEFT_ARENA = 0, len(REASONS) + 1, len(REASONS) + 2

_OUTCOMES = np.array((*OUTCOME_CODES, None), dtype=object)  # code -1: the last, None
_FAILURES = np.array((None, *REASONS), dtype=object)  # kernel reason code -> info["failure"]


def terminal_flags(terminal_failures) -> np.ndarray:
    """The ``C_TERMINAL`` slots: 1.0 at the kernel reason code of each terminal failure."""
    flags = np.zeros(len(REASONS) + 1)
    for code, reason in enumerate(REASONS, start=1):
        flags[code] = float(reason in terminal_failures)
    return flags


def shared_config(cfg, size: int) -> np.ndarray:
    """A configuration vector of ``size`` slots, the shared ones filled from ``cfg`` (a
    validated ``SharedConfig``), the step module's own left 0 for it to fill."""
    c = np.zeros(size)
    c[C_SPEED_MIN], c[C_HALF_SPAN] = cfg.speed_min_m_s, 0.5 * (cfg.speed_max_m_s - cfg.speed_min_m_s)
    c[C_CURVATURE_MAX], c[C_STRAIGHT] = cfg.curvature_max_1_m, cfg.straight_curvature_1_m
    c[C_DT], c[C_GOAL_RADIUS] = cfg.dt_s, cfg.goal_radius_m
    c[C_PROGRESS], c[C_TIME_PENALTY] = cfg.progress_weight_per_m, cfg.time_penalty_per_s
    c[C_SUCCESS_BONUS], c[C_FAILURE_PENALTY] = cfg.success_bonus, cfg.failure_penalty
    c[C_COST_THRESHOLD], c[C_MAX_STEPS] = cfg.cost_threshold, cfg.max_steps
    c[C_GOAL_MAX], c[C_SPEED_MAX] = cfg.goal_distance_m[1], cfg.speed_max_m_s
    c[C_RADIUS_MIN], c[C_SPROCKET] = cfg.radius_min_m, cfg.vehicle.sprocket_radius_m
    c[C_TOL], c[C_ACCEL_MAX] = DEFAULT_QUADRATURE.tol, cfg.accel_max_m_s2
    c[C_MASS], c[C_HEADROOM] = cfg.vehicle.mass_kg, float(cfg.observe_headroom)
    c[C_TERMINAL:N_CFG_SHARED] = terminal_flags(cfg.terminal_failures)
    return c


def decode_step(r, reason, soil, verdict: dict | None = None) -> tuple:
    """(reward, terminated, truncated, info) of a step from its results ``r``, indexed by
    the ``R_*`` slots: one env's row as a list (the single env: Python numbers) or N envs'
    columns (``results.T``: arrays, the native vector env); ``reason``: the kernel reason
    code of each verdict (``info["failure"]``: None or the reason), ``soil``: the soil
    name(s), ``verdict``: the single env's verdict dict (None: left out). ``info`` holds
    ``reward_terms`` (progress, time, success, failure), ``cost`` [-], ``is_success``,
    ``failure``, ``outcome`` (``OUTCOME_CODES``, None while the episode goes on), the
    verdict, ``soil``, ``energy_j`` [J], ``speed_m_s`` [m/s] and ``curvature_1_m`` [1/m]
    (the commanded manoeuvre after clipping) and ``acceleration_m_s2`` (the ramp's a_x
    [m/s^2]; 0 without one)."""
    info = {
        "reward_terms": {
            "progress": r[R_PROGRESS],
            "time": r[R_TIME],
            "success": r[R_SUCCESS_TERM],
            "failure": r[R_FAILURE_TERM],
        },
        "cost": r[R_COST],
        "is_success": r[R_SUCCESS] == 1.0,
        "failure": _FAILURES[reason],
        "outcome": _OUTCOMES[int(r[R_OUTCOME]) if isinstance(r, list) else r[R_OUTCOME].astype(int)],
    }
    if verdict is not None:
        info["verdict"] = verdict
    info.update(
        soil=soil,
        energy_j=r[R_ENERGY],
        speed_m_s=r[R_SPEED],
        curvature_1_m=r[R_KAPPA],
        acceleration_m_s2=r[R_ACCEL],
    )
    return r[R_REWARD], r[R_TERMINATED] == 1.0, r[R_TRUNCATED] == 1.0, info
