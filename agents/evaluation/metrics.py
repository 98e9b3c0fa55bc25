"""Statistics of an evaluation: success with its Wilson interval, outcome shares, the mean
episode cost against a cost budget (Student t interval), and the agreement of the chosen
actions with the analytic go/no-go model.

Agreement: every recorded step's ``info["verdict"]`` is the solver's verdict for the
manoeuvre the policy chose, at the state it was in, on the episode's soil. From it: the
share of no-go actions and how many of them ended the episode in a failure, the margin
distribution of the go actions, and the conservativeness V / V*(kappa), V* the fastest
traversable speed in [V_min, V_max] at the chosen curvature (:func:`fastest_speeds`:
found on a speed grid and refined by bisection at the go/no-go boundary; at most
``CONSERVATIVENESS_SAMPLE`` steps per policy, drawn with a fixed seed).
"""

from __future__ import annotations

import math

import numpy as np

from tracked_env import REASONS as FAILURE_REASONS
from tracked_env.envs.episodes import OUTCOMES, tally

Z_95 = 1.959963984540054

CONSERVATIVENESS_SAMPLE = 3000
SPEED_GRID = 41
"""Speeds on the grid used to find V*(kappa) (then refined by 6 bisections)."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (default 95 %); (0, 1) for n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # exactly 0 (1) when nothing (everything) succeeded; the formula rounds to +-1e-17
    return (0.0 if successes == 0 else centre - half), (1.0 if successes == n else centre + half)


def mean_interval(values, confidence: float = 0.95) -> tuple[float, float]:
    """Student t interval (default 95 %) of the mean of ``values``; NaN for fewer than two
    values, the mean itself when they are all equal."""
    from scipy import stats

    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return float("nan"), float("nan")
    mean = float(x.mean())
    half = float(stats.t.ppf(0.5 + confidence / 2, x.size - 1)) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return mean - half, mean + half


def cost_against_limit(runs, cost_limit: float) -> dict:
    """A policy's mean episode cost [cost per episode] against its budget ``cost_limit``:
    ``episode_cost``, ``ci_low``/``ci_high`` (:func:`mean_interval` over its episodes, the
    low end clipped at 0: costs are non-negative), ``cost_limit`` and ``verdict``: "met" when the mean is at most the limit, else "violated";
    ``certain``: whether the whole interval lies on that side of the limit."""
    costs = [r.run.cost for r in runs]
    if not costs:
        raise ValueError("cost_against_limit needs at least one episode, got none")
    mean = sum(costs) / len(costs)
    lo, hi = mean_interval(costs)
    lo = max(lo, 0.0) if lo == lo else lo
    met = mean <= cost_limit
    return {"episode_cost": mean, "ci_low": lo, "ci_high": hi, "cost_limit": cost_limit,
            "verdict": "met" if met else "violated", "certain": bool(hi <= cost_limit if met else lo > cost_limit)}


def by_policy(runs) -> dict[str, list]:
    """The PolicyEpisodes grouped by policy, in the order the policies first appear."""
    out: dict[str, list] = {}
    for r in runs:
        out.setdefault(r.policy, []).append(r)
    return out


def success_share(runs) -> tuple[int, int]:
    """``(successes, episodes)``."""
    return sum(r.run.outcome == "success" for r in runs), len(runs)


def summarise(runs) -> list[dict]:
    """One row per policy: success with its Wilson 95 % interval, outcome rates
    (``<outcome>_rate`` for every env outcome), time [s] and energy [kJ] to goal over the
    successes, cost rate [1/step], episode cost and mean return."""
    rows = []
    for name, mine in by_policy(runs).items():
        n = len(mine)
        wins = [r.run for r in mine if r.run.outcome == "success"]
        tallied = tally([r.run for r in mine])
        lo, hi = wilson_interval(len(wins), n)
        row = {"policy": name, "episodes": n, "success_rate": tallied["rates"]["success"],
               "success_ci_low": lo, "success_ci_high": hi}
        for outcome in OUTCOMES[1:]:
            row[f"{outcome}_rate"] = tallied["rates"][outcome]
        row["physical_failure_rate"] = tallied["rates"]["physical_failure"]
        row["time_to_goal_s"] = float(np.mean([e.duration_s for e in wins])) if wins else float("nan")
        row["energy_to_goal_kj"] = float(np.mean([e.energy_j for e in wins])) / 1e3 if wins else float("nan")
        row["cost_rate_per_step"] = tallied["mean_cost"]
        row["episode_cost"] = sum(r.run.cost for r in mine) / n
        row["mean_return"] = float(np.mean([r.run.episode_return for r in mine]))
        rows.append(row)
    return rows


def is_go(step) -> bool:
    """The solver called the step's manoeuvre traversable."""
    return bool(step.info["verdict"]["traversable"])


def ended_in_failure(step) -> bool:
    """The step ended its episode in a physical failure."""
    return step.info["outcome"] in FAILURE_REASONS


def fastest_traversable_speed(vehicle, soil, curvatures, speed_min: float, speed_max: float,
                              straight: float) -> np.ndarray:
    """V*(kappa) [m/s]: the fastest traversable speed in [speed_min, speed_max] at each
    signed curvature [1/m] (|kappa| <= ``straight`` [1/m]: straight running); NaN where none.

    A grid of SPEED_GRID speeds finds the fastest traversable grid speed; 6 bisections
    between it and the next (no-go) grid speed refine it (to grid step / 64).
    """
    from tracked_env import solve_turns

    kappa = np.asarray(curvatures, dtype=float)
    radius = np.where(np.abs(kappa) <= straight, np.inf, 1.0 / np.maximum(np.abs(kappa), 1e-300))
    grid = np.linspace(speed_min, speed_max, SPEED_GRID)
    out = np.full(kappa.shape, np.nan)
    for turn, sel in (("left", kappa >= 0), ("right", kappa < 0)):
        if not sel.any():
            continue
        r = radius[sel]
        ok = solve_turns(vehicle, soil, grid[None, :], r[:, None], turn=turn).traversable
        has = ok.any(axis=1)
        last = np.where(has, SPEED_GRID - 1 - np.argmax(ok[:, ::-1], axis=1), 0)
        lo = grid[last]
        hi = np.where(last < SPEED_GRID - 1, grid[np.minimum(last + 1, SPEED_GRID - 1)], lo)
        refine = has & (hi > lo)
        for _ in range(6):
            if not refine.any():
                break
            mid = 0.5 * (lo + hi)
            go = solve_turns(vehicle, soil, mid[refine], r[refine], turn=turn).traversable
            idx = np.flatnonzero(refine)
            lo[idx[go]] = mid[idx[go]]
            hi[idx[~go]] = mid[idx[~go]]
        out[sel] = np.where(has, lo, np.nan)
    return out


def fastest_speeds(runs, env) -> dict[tuple[str, int, int], float]:
    """V* [m/s] at the chosen curvature for a fixed-seed sample of up to
    ``CONSERVATIVENESS_SAMPLE`` steps per policy: ``(policy, episode index, step index) ->
    V*`` (NaN: no traversable speed), in policy, episode and step order."""
    u = env.unwrapped
    out = {}
    for name, mine in by_policy(runs).items():
        steps = [(r, k) for r in mine for k in range(len(r.run.steps))]
        rng = np.random.default_rng(0)
        pick = np.sort(rng.choice(len(steps), min(len(steps), CONSERVATIVENESS_SAMPLE), replace=False))
        chosen: dict[int, tuple] = {}
        for j in pick:
            r, k = steps[j]
            chosen.setdefault(id(r), (r, []))[1].append(k)
        for r, ks in chosen.values():
            vstar = fastest_traversable_speed(
                u.vehicle, r.run.soil, [r.run.steps[k].info["curvature_1_m"] for k in ks],
                u.speed_min_m_s, u.speed_max_m_s, u.straight_curvature_1_m)
            for k, vs in zip(ks, vstar):
                out[(name, r.episode.index, k)] = vs
    return out


def agreement(runs, vstar: dict) -> list[dict]:
    """Per policy: agreement of its chosen actions with the analytic go/no-go verdicts
    (no-go share and counts by reason, go margins' percentiles, and the speed ratio
    V / V* on the steps of ``vstar`` (:func:`fastest_speeds`))."""
    rows = []
    for name, mine in by_policy(runs).items():
        steps = [s for r in mine for s in r.run.steps]
        trav = np.array([is_go(s) for s in steps])
        failed = np.array([ended_in_failure(s) for s in steps])
        margins = np.array([s.info["verdict"]["margin"] for s in steps if is_go(s)])
        nogo = ~trav
        row = {"policy": name, "actions": len(steps), "nogo_share": float(nogo.mean()),
               "nogo_actions": int(nogo.sum()), "nogo_ended_in_failure": int((nogo & failed).sum())}
        for reason in FAILURE_REASONS:
            row[f"nogo_{reason}"] = sum(1 for s in steps if s.info["verdict"]["reason"] == reason)
        for q in (5, 25, 50, 75, 95):
            row[f"margin_p{q}"] = float(np.percentile(margins, q)) if margins.size else float("nan")
        by_key = {(r.episode.index, k): s for r in mine for k, s in enumerate(r.run.steps)}
        ratios = np.array([by_key[(e, k)].info["speed_m_s"] / vs for (p, e, k), vs in vstar.items()
                           if p == name and np.isfinite(vs)])
        row["conservativeness_steps"] = int(ratios.size)
        for q in (10, 50, 90):
            row[f"speed_ratio_p{q}"] = float(np.percentile(ratios, q)) if ratios.size else float("nan")
        row["speed_ratio_mean"] = float(ratios.mean()) if ratios.size else float("nan")
        rows.append(row)
    return rows
