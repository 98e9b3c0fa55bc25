"""The evaluation's files: ``episodes.csv``, ``steps.csv``, ``summary.csv``,
``agreement.csv`` (one row per policy and episode, per step, per policy, per policy),
on TrackedTerrain-v0 ``failures.csv`` (one row per physically failed episode) and
``report.md`` (the tables, with links to the pictures)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from tracked_env.agents.evaluation.episodes import EVAL_SEED_BASE, split_description
from tracked_env.agents.evaluation.metrics import (
    CONSERVATIVENESS_SAMPLE,
    FAILURE_COLUMNS,
    FAILURE_EVENTS,
    FAILURE_REASONS,
    GROUNDS,
    LIMIT_SPEED_M_S,
    STEEP_DEG,
    by_policy,
    ended_in_failure,
    is_go,
    success_share,
    wilson_interval,
)
from tracked_env.envs.episodes import OUTCOMES

CSV_FILES = ("episodes.csv", "steps.csv", "summary.csv", "agreement.csv")
TERRAIN_CSV_FILES = CSV_FILES + ("failures.csv",)
TERRAIN_STEP_KEYS = ("soil", "grade_rad", "side_slope_rad", "acceleration_m_s2", "substeps")
"""The info entries of TrackedTerrain-v0 that steps.csv adds (at the step's end)."""


# ------------------------------------------------------------------ CSV
def write_csv(path: Path, rows: list[dict], columns=None) -> None:
    """``rows`` as CSV (columns: ``columns``, default every key in first-seen order; floats
    to 6 digits, NaN empty)."""
    keys = list(columns) if columns is not None else list(dict.fromkeys(k for row in rows for k in row))
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row.get(k, "")) for k in keys})


def _fmt(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


def episode_rows(runs, trained_on: set) -> list[dict]:
    """One row per policy and episode (SI units)."""
    return [
        {
            "policy": r.policy,
            "episode": r.episode.index,
            "seed": r.episode.seed,
            "split": r.episode.split,
            "soil": r.run.soil_name,
            "soil_in_training": r.run.soil_name in trained_on,
            "goal_x_m": r.run.goal[0],
            "goal_y_m": r.run.goal[1],
            "outcome": r.run.outcome,
            "steps": r.run.length,
            "time_s": r.run.duration_s,
            "energy_j": r.run.energy_j,
            "cost": r.run.cost,
            "return": r.run.episode_return,
        }
        for r in runs
    ]


def step_rows(runs, vstar: dict) -> list[dict]:
    """One row per step: pose before it, the chosen manoeuvre, its verdict, cost, energy,
    and V* where sampled (:func:`tracked_env.agents.evaluation.metrics.fastest_speeds`)."""
    rows = []
    for r in runs:
        for k, s in enumerate(r.run.steps):
            v, go = s.info["verdict"], is_go(s)
            rows.append(
                {
                    "policy": r.policy,
                    "episode": r.episode.index,
                    "step": k,
                    "x_m": s.pose[0],
                    "y_m": s.pose[1],
                    "heading_rad": s.pose[2],
                    "speed_m_s": s.info["speed_m_s"],
                    "curvature_1_m": s.info["curvature_1_m"],
                    "traversable": go,
                    "reason": v["reason"] or "",
                    "margin": v["margin"] if go else float("nan"),
                    "utilisation": max(v["utilisation_outer"] or 0.0, v["utilisation_inner"] or 0.0)
                    if go
                    else float("nan"),
                    "cost": s.info["cost"],
                    "energy_j": s.info["energy_j"],
                    "ended_in_failure": ended_in_failure(s),
                    "fastest_traversable_speed_m_s": vstar.get((r.policy, r.episode.index, k), float("nan")),
                    **{key: s.info[key] for key in TERRAIN_STEP_KEYS if "grade_rad" in s.info},
                }
            )
    return rows


def write_csvs(
    out: Path,
    runs,
    summary: list[dict],
    agree: list[dict],
    vstar: dict,
    trained_on: set,
    failures: list[dict] | None = None,
) -> None:
    """The four CSV files of ``CSV_FILES`` in ``out``, and ``failures.csv`` when ``failures``
    (:func:`tracked_env.agents.evaluation.metrics.failure_rows`) is given (TrackedTerrain-v0;
    only a header when nothing failed)."""
    write_csv(out / "summary.csv", summary)
    write_csv(out / "agreement.csv", agree)
    write_csv(out / "episodes.csv", episode_rows(runs, trained_on))
    write_csv(out / "steps.csv", step_rows(runs, vstar))
    if failures is not None:
        write_csv(out / "failures.csv", failures, FAILURE_COLUMNS)


# ------------------------------------------------------------------ report.md
def _pct(x: float) -> str:
    return "-" if x != x else f"{100 * x:.1f} %"


def _num(x: float, digits: int = 1) -> str:
    return "-" if x != x else f"{x:.{digits}f}"


def _share_cell(runs) -> str:
    k, n = success_share(runs)
    lo, hi = wilson_interval(k, n)
    return f"{_pct(k / n)} [{_pct(lo)}, {_pct(hi)}] (n = {n})"


def header(
    title: str,
    source: str,
    env_id: str,
    env_kwargs: dict,
    eval_kwargs: dict,
    trained_on: set,
    episodes,
    runs,
    code: str,
) -> list[str]:
    """Title, the policy, env settings, the evaluation set split by split, the code version."""
    held_out = (
        "never used in training"
        if min(ep.seed for ep in episodes) >= EVAL_SEED_BASE
        else f"below EVAL_SEED_BASE {EVAL_SEED_BASE}: may overlap training or validation seeds"
    )
    lines = [
        f"# Evaluation: {title}",
        "",
        f"- policy: {source}",
        f"- environment: `{env_id}`, evaluation env_kwargs `{json.dumps(eval_kwargs)}` "
        f"(trained with `{json.dumps(env_kwargs)}`)",
        f"- episodes: {len(episodes)} per policy, reset seeds {episodes[0].seed}..{episodes[-1].seed} "
        f"({held_out}); every policy drives the same episodes",
    ]
    first = next(iter(by_policy(runs).values()))
    for split in dict.fromkeys(ep.split for ep in episodes):
        mine = [r for r in first if r.episode.split == split]
        palettes = {r.episode.palette for r in mine} - {None}  # terrain: the palette, not the start soils
        soils = sorted({str(s) for p in palettes for s in p} if palettes else {r.run.soil_name for r in mine})
        new = [s for s in soils if s not in trained_on]
        lines.append(
            f"- {split}: {len(mine)} episodes, {split_description(split, env_id)}: {', '.join(soils)}; "
            f"never seen in training: {', '.join(new) if new else 'none'}"
        )
    return lines + [f"- code: {code}", ""]


def outcome_tables(summary: list[dict], runs, episodes) -> list[str]:
    """Outcomes per policy; success per split when there is more than one split."""
    lines = [
        "## Outcomes",
        "",
        "Success with its 95 % Wilson interval; failure shares by reason; time to goal and "
        "energy (sum of |thrust x sprocket speed x r| x dt) are means over successful "
        "episodes; cost rate is info['cost'] per step.",
        "",
        "| policy | success [95 % CI] | "
        + " | ".join(o.replace("_", " ") for o in OUTCOMES[1:])
        + " | time to goal [s] | energy [kJ] | cost rate [1/step] |",
        "|---|" + "---|" * (len(OUTCOMES) + 3),
    ]
    for s in summary:
        lines.append(
            f"| {s['policy']} | {_pct(s['success_rate'])} [{_pct(s['success_ci_low'])}, "
            f"{_pct(s['success_ci_high'])}] | "
            + " | ".join(_pct(s[f"{o}_rate"]) for o in OUTCOMES[1:])
            + f" | {_num(s['time_to_goal_s'])} | {_num(s['energy_to_goal_kj'])} | "
            f"{_num(s['cost_rate_per_step'], 3)} |"
        )
    splits = list(dict.fromkeys(ep.split for ep in episodes))
    if len(splits) > 1:
        lines += [
            "",
            "Success by split:",
            "",
            "| policy | " + " | ".join(f"{sp} [95 % CI]" for sp in splits) + " |",
            "|---|" + "---|" * len(splits),
        ]
        for name, mine in by_policy(runs).items():
            cells = [_share_cell([r for r in mine if r.episode.split == sp]) for sp in splits]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def matched_lines(summary: list[dict]) -> list[str]:
    """Each policy's success over the information-matched planner's (summary's
    ``success_vs_planner_matched``); none without planner_matched among the policies."""
    shares = [
        (s["policy"], s["success_vs_planner_matched"]) for s in summary if s["policy"] != "planner_matched"
    ]
    if not any(x == x for _, x in shares):
        return []
    return [
        "",
        "## Against the information-matched planner",
        "",
        "planner_matched plans on what the level's observation holds (the prior maps, the "
        "near map view and the local view; docs/environment.md, \"Baselines and "
        "calibration\"; with the level's map views also where the policy's observation "
        "leaves them out): the reference for a learned policy. planner knows the whole true "
        "map: an upper bound. "
        "Success as a share of planner_matched's on the same episodes: "
        + ", ".join(f"{name} {_num(x, 2)}" for name, x in shares)
        + ".",
    ]


def soil_table(runs, trained_on: set) -> list[str]:
    """Success per soil and policy."""
    groups = by_policy(runs)
    names = list(groups)
    lines = [
        "",
        "## Success by soil",
        "",
        "| soil | split | seen in training | episodes | " + " | ".join(names) + " |",
        "|---|---|---|---|" + "---|" * len(names),
    ]
    for soil in sorted({r.run.soil_name for r in runs}):
        first = [r for r in groups[names[0]] if r.run.soil_name == soil]
        split = "/".join(sorted({r.episode.split for r in first}))
        cells = []
        for name in names:
            k, n = success_share([r for r in groups[name] if r.run.soil_name == soil])
            cells.append(_pct(k / n))
        seen = "yes" if soil in trained_on else "no"
        lines.append(f"| {soil} | {split} | {seen} | {len(first)} | " + " | ".join(cells) + " |")
    return lines


def agreement_table(agree: list[dict]) -> list[str]:
    """Agreement of each policy's actions with the analytic go/no-go model."""
    lines = [
        "",
        "## Agreement with the analytic go/no-go model",
        "",
        "At every visited state, the solver's verdict for the chosen manoeuvre on the "
        "episode's soil. No-go share: actions the model calls no-go; of those, how many "
        "ended the episode in a failure (the env's terminal_failures). Margin: 1 - max "
        "track utilisation of the go actions. Speed ratio: chosen speed / fastest "
        f"traversable speed at the chosen curvature (sample of up to "
        f"{CONSERVATIVENESS_SAMPLE} steps per policy; 1 = as fast as the soil allows).",
        "",
        "| policy | actions | no-go share | no-go -> failure | margin p5 / p50 / p95 "
        "| speed ratio p10 / p50 / p90 |",
        "|---|---|---|---|---|---|",
    ]
    for a in agree:
        lines.append(
            f"| {a['policy']} | {a['actions']} | {_pct(a['nogo_share'])} | "
            f"{a['nogo_ended_in_failure']} / {a['nogo_actions']} | "
            f"{_num(a['margin_p5'], 2)} / {_num(a['margin_p50'], 2)} / {_num(a['margin_p95'], 2)} | "
            f"{_num(a['speed_ratio_p10'], 2)} / {_num(a['speed_ratio_p50'], 2)} / "
            f"{_num(a['speed_ratio_p90'], 2)} |"
        )
    return lines


def budget_lines(budget: dict | None) -> list[str]:
    """The policy's (``budget["policy"]``) mean episode cost against its cost_limit
    (:func:`tracked_env.agents.evaluation.metrics.cost_against_limit`); none without a limit."""
    if budget is None:
        return []
    b = budget
    side = "at most" if b["verdict"] == "met" else "above"
    sure = (
        f"the whole interval is {'within' if b['verdict'] == 'met' else 'above'} the limit"
        if b["certain"]
        else "the interval straddles the limit"
    )
    return [
        "",
        "## Cost against the limit",
        "",
        f"{b['policy']}: mean episode cost {_num(b['episode_cost'], 2)} "
        f"[{_num(b['ci_low'], 2)}, {_num(b['ci_high'], 2)}] (95 % Student t over its episodes), "
        f"{side} its cost_limit {b['cost_limit']:g} [cost per episode]: budget "
        f"**{b['verdict']}** ({sure}).",
    ]


def failure_table(failures: list[dict], policies) -> list[str]:
    """TrackedTerrain-v0: each policy's physical failures by reason, with the terrain events at
    the failure (:func:`tracked_env.agents.evaluation.metrics.failure_rows`)."""
    lines = [
        "",
        "## Failures by terrain feature",
        "",
        "Every physically failed episode, at the failure (the failing sub-step's start, "
        "where the vehicle stops): soil change: the soil under the vehicle differs between "
        "the start of the step before the failing one, the start of the failing step and the "
        "failure; soft patch: the failing soil is a weak soil of the episode's palette (its "
        f"straight-running climb at {LIMIT_SPEED_M_S:g} m/s on level ground, "
        "tracked_env.slope_limits, below the median of the palette's soils); steep: |grade| "
        f"or |side slope| >= {STEEP_DEG:g} deg. An episode may have several events; none: "
        "no event. Grade > 0 nose uphill, side slope > 0 left side higher; medians over the "
        "failures. One row per failure in failures.csv.",
        "",
        "| policy | reason | failures | soil change | soft patch | steep | none | median grade "
        "[deg] | median abs side slope [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in policies:
        mine = [f for f in failures if f["policy"] == name]
        if not mine:
            lines.append(f"| {name} | none | 0 | - | - | - | - | - | - |")
        for reason in FAILURE_REASONS:
            rows = [f for f in mine if f["reason"] == reason]
            if not rows:
                continue
            counts = [sum(f[e] for f in rows) for e in FAILURE_EVENTS]
            plain = sum(not any(f[e] for e in FAILURE_EVENTS) for f in rows)
            grade = float(np.median([math.degrees(f["grade_rad"]) for f in rows]))
            side = float(np.median([abs(math.degrees(f["side_slope_rad"])) for f in rows]))
            lines.append(
                f"| {name} | {reason.replace('_', ' ')} | {len(rows)} | "
                + " | ".join(str(c) for c in counts)
                + f" | {plain} | {_num(grade)} | {_num(side)} |"
            )
    return lines


def path_table(agree: list[dict]) -> list[str]:
    """TrackedTerrain-v0: the agreement with the analytic go/no-go along the path, by the
    ground under the vehicle (:func:`tracked_env.agents.evaluation.metrics.path_agreement`)."""
    lines = [
        "",
        "## Go/no-go along the path",
        "",
        "On TrackedTerrain-v0 every step is driven as sub-steps, each judged by the solver "
        "on the soil, grade and side slope under the vehicle (docs/model.md §9); a step is "
        "no-go when a sub-step is (the first failing one ends it), and its verdict "
        "(info['verdict'], the margin above) is that sub-step's, else the last one's. The "
        "speed ratio above compares with V* on level ground and the episode's start soil. "
        "Here the steps by the ground at their end: steep (|grade| or |side slope| >= "
        f"{STEEP_DEG:g} deg), else weak soil (as in the failures table), else other; per "
        "ground the steps, their no-go share and the go steps' margin p5 / p50 / p95.",
        "",
        "| policy | sub-steps judged | "
        + " | ".join(f"{g}: steps, no-go, margin p5 / p50 / p95" for g in GROUNDS)
        + " |",
        "|---|---|" + "---|" * len(GROUNDS),
    ]
    for a in agree:
        cells = [
            f"{a[f'{g}_steps']}, {_pct(a[f'{g}_nogo_share'])}, {_num(a[f'{g}_margin_p5'], 2)} / "
            f"{_num(a[f'{g}_margin_p50'], 2)} / {_num(a[f'{g}_margin_p95'], 2)}"
            for g in GROUNDS
        ]
        lines.append(f"| {a['policy']} | {a['substeps']} | " + " | ".join(cells) + " |")
    return lines


def write_report(
    out: Path,
    header_lines: list[str],
    summary: list[dict],
    agree: list[dict],
    runs,
    episodes,
    trained_on: set,
    pictures: list[str],
    budget: dict | None = None,
    failures: list[dict] | None = None,
) -> Path:
    """``report.md`` in ``out``: :func:`header`'s lines, the tables (with :func:`matched_lines`
    and :func:`budget_lines` after the outcomes when planner_matched ran and when the policy
    has a cost budget; on TrackedTerrain-v0, with
    ``failures`` given, :func:`failure_table` after the soils and :func:`path_table` after the
    agreement) and the pictures."""
    terrain = failures is not None
    lines = (
        header_lines
        + outcome_tables(summary, runs, episodes)
        + matched_lines(summary)
        + budget_lines(budget)
        + soil_table(runs, trained_on)
        + (failure_table(failures, list(by_policy(runs))) if terrain else [])
        + agreement_table(agree)
        + (path_table(agree) if terrain else [])
        + ["", "## Pictures", ""]
        + [f"![{p}]({p})" for p in pictures]
        + ["", "CSV: " + ", ".join(f"`{f}`" for f in (TERRAIN_CSV_FILES if terrain else CSV_FILES)) + ".", ""]
    )
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
