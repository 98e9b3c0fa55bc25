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

On TrackedTerrain-v0 also: the terrain at every physical failure (:func:`failure_rows`:
soil, grade, side slope; soil-change, soft-patch and steep events, :class:`WeakSoils`,
``STEEP_DEG``) and the agreement along the path by the ground under the vehicle
(:func:`path_agreement`).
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
    low end clipped at 0: costs are non-negative), ``cost_limit`` and ``verdict``: "met"
    when the mean is at most the limit, else "violated";
    ``certain``: whether the whole interval lies on that side of the limit."""
    costs = [r.run.cost for r in runs]
    if not costs:
        raise ValueError("cost_against_limit needs at least one episode, got none")
    mean = sum(costs) / len(costs)
    lo, hi = mean_interval(costs)
    lo = max(lo, 0.0) if lo == lo else lo
    met = mean <= cost_limit
    return {
        "episode_cost": mean,
        "ci_low": lo,
        "ci_high": hi,
        "cost_limit": cost_limit,
        "verdict": "met" if met else "violated",
        "certain": bool(hi <= cost_limit if met else lo > cost_limit),
    }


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
        row = {
            "policy": name,
            "episodes": n,
            "success_rate": tallied["rates"]["success"],
            "success_ci_low": lo,
            "success_ci_high": hi,
        }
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


def fastest_traversable_speed(
    vehicle, soil, curvatures, speed_min: float, speed_max: float, straight: float
) -> np.ndarray:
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
                u.vehicle,
                r.run.soil,
                [r.run.steps[k].info["curvature_1_m"] for k in ks],
                u.speed_min_m_s,
                u.speed_max_m_s,
                u.straight_curvature_1_m,
            )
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
        row = {
            "policy": name,
            "actions": len(steps),
            "nogo_share": float(nogo.mean()),
            "nogo_actions": int(nogo.sum()),
            "nogo_ended_in_failure": int((nogo & failed).sum()),
        }
        for reason in FAILURE_REASONS:
            row[f"nogo_{reason}"] = sum(1 for s in steps if s.info["verdict"]["reason"] == reason)
        for q in (5, 25, 50, 75, 95):
            row[f"margin_p{q}"] = float(np.percentile(margins, q)) if margins.size else float("nan")
        by_key = {(r.episode.index, k): s for r in mine for k, s in enumerate(r.run.steps)}
        ratios = np.array(
            [
                by_key[(e, k)].info["speed_m_s"] / vs
                for (p, e, k), vs in vstar.items()
                if p == name and np.isfinite(vs)
            ]
        )
        row["conservativeness_steps"] = int(ratios.size)
        for q in (10, 50, 90):
            row[f"speed_ratio_p{q}"] = float(np.percentile(ratios, q)) if ratios.size else float("nan")
        row["speed_ratio_mean"] = float(ratios.mean()) if ratios.size else float("nan")
        rows.append(row)
    return rows


# ------------------------------------------------------------------ TrackedTerrain-v0
STEEP_DEG = 15.0
"""|grade| or |side slope| [deg] from which the ground under the vehicle counts as steep: at or
beyond the straight-running climb of the weak soils of the env's default palette on Kar's
vehicle (clayey-soil-55 11.8 deg, ehlert-sandy-loam-soft 13.3, kar-dry-sand-soft 16.3 deg),
so on such a slope the slope alone may defeat a weak soil."""

LIMIT_SPEED_M_S = 1.0
"""Speed [m/s] of the straight run whose climb (:func:`tracked_env.slope_limits`,
``max_grade_up_deg``) ranks the palette soils (:class:`WeakSoils`)."""

GROUNDS = ("steep", "weak", "other")
"""The ground under the vehicle at a step's end: steep (:data:`STEEP_DEG`), else a weak soil
(:class:`WeakSoils`), else other (neither)."""


class WeakSoils:
    """Which soils of a terrain palette are weak: those whose straight-running climb at
    ``LIMIT_SPEED_M_S`` on level ground (``tracked_env.slope_limits(vehicle, soil).
    max_grade_up_deg``; 0 deg when the vehicle cannot run straight on it at all) lies
    strictly below the median climb of the palette's soils (each soil counted once,
    whatever its patch weight). A one-soil palette has none; the env's default palette's are
    kar-dry-sand-soft, ehlert-sandy-loam-soft and clayey-soil-55 (below 18.75 deg). The
    climbs are computed once per soil."""

    def __init__(self, vehicle):
        self.vehicle = vehicle
        self._climb: dict = {}

    def climb_rad(self, soil) -> float:
        """The soil's straight-running climb [rad]."""
        if soil not in self._climb:
            from tracked_env import slope_limits

            deg = slope_limits(self.vehicle, soil, LIMIT_SPEED_M_S).max_grade_up_deg
            self._climb[soil] = math.radians(deg or 0.0)
        return self._climb[soil]

    def median_climb_rad(self, palette) -> float:
        """The median climb [rad] of the palette's distinct soils."""
        return float(np.median([self.climb_rad(s) for s in dict.fromkeys(palette)]))

    def names(self, palette) -> set[str]:
        """Names of the palette's weak soils (the evaluation env does not perturb soils,
        ``soil_perturbation`` being training-only, so a name is one soil)."""
        median = self.median_climb_rad(palette)
        return {s.name for s in palette if self.climb_rad(s) < median}

    def by_name(self, palette) -> dict:
        """``soil name -> Soil`` of the palette."""
        return {s.name: s for s in palette}


def is_steep(grade_rad: float, side_slope_rad: float) -> bool:
    """|grade| or |side slope| [rad] at least ``STEEP_DEG``."""
    limit = math.radians(STEEP_DEG)
    return abs(grade_rad) >= limit or abs(side_slope_rad) >= limit


def ground(step, weak_names: set) -> str:
    """The step's ground (a ``GROUNDS`` entry) from its info: the grade, side slope and soil
    under the vehicle at the step's end (for a failing step, at the failure)."""
    info = step.info
    if is_steep(info["grade_rad"], info["side_slope_rad"]):
        return "steep"
    return "weak" if info["soil"] in weak_names else "other"


FAILURE_EVENTS = ("soil_change", "soft_patch", "steep")
"""The events of a :func:`failure_rows` row, in the report's order."""
FAILURE_COLUMNS = (
    "policy",
    "episode",
    "seed",
    "reason",
    "step",
    "x_m",
    "y_m",
    "heading_rad",
    "speed_m_s",
    "curvature_1_m",
    "acceleration_m_s2",
    "soil",
    "soil_before",
    "grade_rad",
    "side_slope_rad",
    "soil_climb_rad",
    "palette_median_climb_rad",
) + FAILURE_EVENTS
"""The columns of :func:`failure_rows` (failures.csv), SI units."""


def failure_rows(runs, weak: WeakSoils) -> list[dict]:
    """One row per physically failed episode (TrackedTerrain-v0): the terrain at the failure,
    read from the failing (last) step's info: soil, grade and side slope under the vehicle
    there [rad] (the failing sub-step is judged at its start, where the vehicle stops), the
    failing soil's climb and the palette's median climb [rad] (:class:`WeakSoils`), and the
    events

    - ``soil_change``: the soil name under the vehicle differs between the start of the
      step before the failing one (the reset soil when the first step fails), the start of
      the failing step and the failure (the soils at step boundaries: a patch entered and
      left within a step is not seen);
    - ``soft_patch``: the failing soil is one of the palette's weak soils;
    - ``steep``: |grade| or |side slope| at the failure is at least ``STEEP_DEG``.
    """
    rows = []
    for r in runs:
        if r.run.outcome not in FAILURE_REASONS:
            continue
        steps = r.run.steps
        k = len(steps) - 1
        soils = [r.run.soil_name] + [s.info["soil"] for s in steps]
        window = soils[max(0, k - 1) : k + 2]
        info = steps[k].info
        soil = weak.by_name(r.terrain_palette)[info["soil"]]
        climb, median = weak.climb_rad(soil), weak.median_climb_rad(r.terrain_palette)
        x, y, heading = r.run.final_pose
        rows.append(
            {
                "policy": r.policy,
                "episode": r.episode.index,
                "seed": r.episode.seed,
                "reason": r.run.outcome,
                "step": k,
                "x_m": x,
                "y_m": y,
                "heading_rad": heading,
                "speed_m_s": info["speed_m_s"],
                "curvature_1_m": info["curvature_1_m"],
                "acceleration_m_s2": info["acceleration_m_s2"],
                "soil": info["soil"],
                "soil_before": window[0],
                "grade_rad": info["grade_rad"],
                "side_slope_rad": info["side_slope_rad"],
                "soil_climb_rad": climb,
                "palette_median_climb_rad": median,
                "soil_change": len(set(window)) > 1,
                "soft_patch": climb < median,
                "steep": is_steep(info["grade_rad"], info["side_slope_rad"]),
            }
        )
    return rows


def path_agreement(runs, weak: WeakSoils) -> list[dict]:
    """Per policy (TrackedTerrain-v0), the agreement with the analytic go/no-go along the path,
    from the recorded infos (no solver call): ``substeps`` judged in all; per ``GROUNDS``
    entry g the ``g_steps`` ending on it, the share of them no-go (``g_nogo_share``: a step is
    no-go when one of its sub-steps is, info['verdict'] being the first failing sub-step's
    verdict, else the last one's) and the go steps' margin percentiles ``g_margin_p5`` /
    ``_p50`` / ``_p95``."""
    rows = []
    for name, mine in by_policy(runs).items():
        row = {"substeps": sum(s.info["substeps"] for r in mine for s in r.run.steps)}
        labelled = []
        for r in mine:
            names = weak.names(r.terrain_palette)
            labelled += [(ground(s, names), s) for s in r.run.steps]
        for g in GROUNDS:
            steps = [s for lab, s in labelled if lab == g]
            margins = np.array([s.info["verdict"]["margin"] for s in steps if is_go(s)])
            row[f"{g}_steps"] = len(steps)
            row[f"{g}_nogo_share"] = (
                (sum(not is_go(s) for s in steps) / len(steps)) if steps else float("nan")
            )
            for q in (5, 50, 95):
                row[f"{g}_margin_p{q}"] = float(np.percentile(margins, q)) if margins.size else float("nan")
        rows.append({"policy": name, **row})
    return rows
