"""A return-cost study across evaluated multi-seed runs: ``tracked-env study``.

Each run is a folder trained with ``tracked-env train --seeds ...`` and evaluated with
``tracked-env evaluate --run <folder>`` (its ``eval-report/seeds.csv``: one summary row per
seed and policy). :func:`study_points` reduces each run's PPO rows to the mean over its
seeds of the held-out success, mean episode return and mean episode cost [cost per
episode], each with a Student t 95 % interval across seeds
(:func:`tracked_env.agents.evaluation.metrics.mean_interval`), and its physical failure
rate; :func:`pareto_front` marks the runs no other run beats on both cost (lower) and
success (higher); :func:`study_figure` draws success and return against cost, with the
intervals as error bars and each constrained run's cost limit; :func:`study_table` is the
Markdown table of docs/results.md, with the training steps and wall time of each run (its
seeds' ``meta.json``: PPO's and the pretraining's), its success over the information-matched
planner's where that ran (the TrackedTerrain*-v1 levels), and below it the reference
baselines the runs were evaluated beside (:func:`study_references`); :func:`write_points`
writes the points as CSV and :func:`read_points` reads them back, so that a study grows by
new runs over an earlier CSV without the earlier run folders (``--rows``).

    tracked-env study --out docs/return_cost.png --csv docs/study.csv "PPO, penalty 0=runs/ppo_cp0" ...
    tracked-env study --rows docs/study.csv "PPO, penalty 1=runs/ppo_cp1" --csv docs/study.csv
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from tracked_env.agents.evaluation.metrics import mean_interval

HELD_OUT_POLICY = "ppo"
"""The policy column of a trained run's rows in seeds.csv (the others are baselines)."""
METRICS = ("success_rate", "mean_return", "episode_cost", "physical_failure_rate")
REFERENCES = ("planner_matched", "planner")
"""The baselines a study states beside its runs, where the evaluation ran them: the
information-matched planner (the reference of a learned policy) and the privileged planner."""


def study_points(runs: dict) -> list[dict]:
    """One point per run (``label -> run folder``), in order: ``label``, ``seeds`` and, per
    metric of ``METRICS``, its mean over the seeds and ``<metric>_low``/``_high`` (t 95 %
    across seeds, NaN with one seed), ``cost_limit`` (None for an unconstrained run),
    ``success_vs_planner_matched`` (the mean over the seeds of the success over the
    information-matched planner's; for a run evaluated without it, such as with
    ``--baselines`` alone, its mean success over the first run's matched planner
    (:func:`study_references`, on the same episodes); NaN where neither ran), and the seeds' mean
    ``timesteps`` [steps] and ``wall_time_s`` [s] (PPO's and the pretraining's, from each
    ``seed_<k>/meta.json``; NaN without one). ValueError naming the folder if it has no
    evaluated seeds."""
    points = []
    for label, run in runs.items():
        path = Path(run) / "eval-report" / "seeds.csv"
        if not path.is_file():
            raise ValueError(
                f"run {run}: no {path} (train with --seeds, then tracked-env evaluate --run {run})"
            )
        with open(path, newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r["policy"] == HELD_OUT_POLICY]
        if not rows:
            raise ValueError(f"run {run}: {path} has no {HELD_OUT_POLICY!r} rows")
        point = {"label": label, "seeds": len(rows)}
        for metric in METRICS:
            values = [float(r[metric]) for r in rows]
            point[metric] = sum(values) / len(values)
            point[f"{metric}_low"], point[f"{metric}_high"] = mean_interval(values)
        limits = {r.get("cost_limit") or "" for r in rows}
        if len(limits) != 1:
            raise ValueError(f"run {run}: its seeds disagree on cost_limit: {sorted(limits)}")
        limit = limits.pop()
        point["cost_limit"] = float(limit) if limit else None
        ratios = [float(r.get("success_vs_planner_matched") or "nan") for r in rows]
        point["success_vs_planner_matched"] = sum(ratios) / len(ratios)
        metas = [_meta(Path(run) / f"seed_{r['seed']}" / "meta.json") for r in rows]
        for key in ("timesteps", "wall_time_s"):
            point[key] = sum(m[key] for m in metas) / len(metas)
        points.append(point)
    matched = [r["success_rate"] for r in study_references(runs) if r["policy"] == "planner_matched"]
    for point in points:
        if math.isnan(point["success_vs_planner_matched"]) and matched and matched[0] > 0:
            point["success_vs_planner_matched"] = point["success_rate"] / matched[0]
    return points


def _meta(path: Path) -> dict:
    """A seed's training steps [steps] and wall time [s], PPO's plus its pretraining's
    collection and fits (NaN without the file)."""
    if not path.is_file():
        return {"timesteps": float("nan"), "wall_time_s": float("nan")}
    meta = json.loads(path.read_text())
    pre = meta.get("pretrain") or {}
    return {
        "timesteps": float(meta.get("timesteps", "nan")),
        "wall_time_s": float(meta.get("wall_time_s", "nan"))
        + pre.get("collect_s", 0.0)
        + pre.get("fit_s", 0.0),
    }


def study_references(runs: dict) -> list[dict]:
    """The ``REFERENCES`` baselines' rows of the first run's seeds.csv (its first seed's: the
    baselines drive the same episodes for every seed), with ``policy`` and ``METRICS``; the
    other runs must have been evaluated on the same episodes for the comparison to hold."""
    path = Path(next(iter(runs.values()))) / "eval-report" / "seeds.csv"
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    first = rows[0]["seed"] if rows else None
    return [
        {"policy": r["policy"], **{m: float(r[m]) for m in METRICS}}
        for name in REFERENCES
        for r in rows
        if r["policy"] == name and r["seed"] == first
    ]


def write_points(points, path) -> Path:
    """The points as CSV at ``path`` (one row per run, the table's numbers; NaN empty)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for p in points for k in p))
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        for p in points:
            writer.writerow(
                {
                    k: ""
                    if isinstance(p.get(k), float) and math.isnan(p[k])
                    else ("" if p.get(k) is None else p.get(k))
                    for k in keys
                }
            )
    return path


POINT_TEXT = {"label": str, "seeds": int}
"""The columns of a point that are not floats (:func:`read_points`)."""


def read_points(path) -> list[dict]:
    """The points a study wrote with :func:`write_points` (its ``--csv``), in order: empty
    cells back to NaN, an empty ``cost_limit`` to None. ValueError naming the file if it is
    missing, lacks one of the columns a point needs or holds a cell that is not a number."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"rows: no file {path} (a CSV written by tracked-env study --csv)")
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        columns, rows = reader.fieldnames or [], list(reader)
    needed = ["label", "seeds", "cost_limit"] + [f"{m}{s}" for m in METRICS for s in ("", "_low", "_high")]
    missing = [k for k in needed if k not in columns]
    if missing or not rows:
        raise ValueError(
            f"rows: {path} is not a study CSV (tracked-env study --csv): "
            + (f"no column {', '.join(missing)}" if missing else "no rows")
        )
    points = []
    for line, row in enumerate(rows, start=2):
        try:
            point = {k: POINT_TEXT[k](v) if k in POINT_TEXT else float(v or "nan") for k, v in row.items()}
        except ValueError as err:
            raise ValueError(f"rows: {path}, line {line}: {err}") from None
        point["cost_limit"] = None if math.isnan(point["cost_limit"]) else point["cost_limit"]
        points.append(point)
    return points


def pareto_front(points) -> list[bool]:
    """Per point: True if no other point has a lower or equal mean episode cost and a higher
    or equal success, one of them strictly."""

    def beats(q, p):
        return (
            q["episode_cost"] <= p["episode_cost"]
            and q["success_rate"] >= p["success_rate"]
            and (q["episode_cost"] < p["episode_cost"] or q["success_rate"] > p["success_rate"])
        )

    return [not any(beats(q, p) for q in points if q is not p) for p in points]


def _err(point, metric, scale=1.0):
    low, high = point[f"{metric}_low"], point[f"{metric}_high"]
    if math.isnan(low):
        return [[0.0], [0.0]]
    return [[scale * (point[metric] - low)], [scale * (high - point[metric])]]


def study_figure(points, out, references=()) -> Path:
    """Held-out success [%] and mean episode return against mean episode cost, one marker per
    run with t 95 % error bars across seeds (filled: on the Pareto front), dotted lines at
    the constrained runs' cost limits, and a black star per reference baseline
    (:func:`study_references`: what the runs are measured against); a PNG at ``out``."""
    import matplotlib.pyplot as plt

    out = Path(out)
    front = pareto_front(points)
    legend_rows = math.ceil((len(points) + len(references)) / 3)
    legend_in = 0.25 * legend_rows + 0.1  # [in] below the panels, so no marker is hidden
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4 + legend_in))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (p, on_front) in enumerate(zip(points, front)):
        colour = colours[k % len(colours)]
        marker = "s" if p["cost_limit"] is not None else "o"
        for ax, metric, scale in ((axes[0], "success_rate", 100.0), (axes[1], "mean_return", 1.0)):
            ax.errorbar(
                p["episode_cost"],
                scale * p[metric],
                xerr=_err(p, "episode_cost"),
                yerr=_err(p, metric, scale),
                fmt=marker,
                color=colour,
                capsize=3,
                markerfacecolor=colour if on_front else "white",
                label=p["label"],
            )
            if p["cost_limit"] is not None:
                ax.axvline(p["cost_limit"], color=colour, linestyle=":", linewidth=1)
    for k, r in enumerate(references):
        marker = "*P"[k % 2]
        for ax, metric, scale in ((axes[0], "success_rate", 100.0), (axes[1], "mean_return", 1.0)):
            ax.plot(
                r["episode_cost"],
                scale * r[metric],
                marker=marker,
                color="black",
                markersize=10,
                linestyle="none",
                label=f"reference: {r['policy']}",
            )
    axes[0].set_ylabel("held-out success [%]")
    axes[1].set_ylabel("mean episode return [-]")
    for ax in axes:
        ax.set_xlabel("mean episode cost [cost per episode]")
        ax.grid(alpha=0.3)
    fig.legend(*axes[1].get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(
        "Return against cost: mean of the seeds, t 95 % bars; filled = Pareto front, "
        "squares = PPO-Lagrangian (dotted: its cost limit); black: the references",
        fontsize=9,
    )
    fig.tight_layout(rect=(0.0, legend_in / (4.4 + legend_in), 1.0, 1.0))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def study_table(points, references=()) -> str:
    """The Markdown table of the points (means, [t 95 %] across seeds), then a line per
    reference baseline (:func:`study_references`)."""

    def cell(p, metric, scale=1.0, digits=1):
        low, high = p[f"{metric}_low"], p[f"{metric}_high"]
        mean = f"{scale * p[metric]:.{digits}f}"
        return mean if math.isnan(low) else f"{mean} [{scale * low:.{digits}f}, {scale * high:.{digits}f}]"

    def plain(x, fmt):
        return "-" if x is None or x != x else format(x, fmt)

    lines = [
        "| run | seeds | cost limit | held-out success [%] | x planner_matched | mean return "
        "| mean episode cost | physical failures [%] | Pareto front | budget | training steps "
        "| wall time [min] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p, on_front in zip(points, pareto_front(points)):
        limit = p["cost_limit"]
        budget = "" if limit is None else ("met" if p["episode_cost"] <= limit else "violated")
        minutes = p.get("wall_time_s", float("nan")) / 60.0
        lines.append(
            f"| {p['label']} | {p['seeds']} | {'' if limit is None else f'{limit:g}'} "
            f"| {cell(p, 'success_rate', 100.0)} | {plain(p.get('success_vs_planner_matched'), '.2f')} "
            f"| {cell(p, 'mean_return', 1.0, 2)} "
            f"| {cell(p, 'episode_cost', 1.0, 2)} | {100.0 * p['physical_failure_rate']:.1f} "
            f"| {'yes' if on_front else ''} | {budget} | {plain(p.get('timesteps'), ',.0f')} "
            f"| {plain(minutes, '.0f')} |"
        )
    for r in references:
        lines.append(
            f"| reference: {r['policy']} | - | | {100.0 * r['success_rate']:.1f} | - "
            f"| {r['mean_return']:.2f} | {r['episode_cost']:.2f} "
            f"| {100.0 * r['physical_failure_rate']:.1f} | | | | |"
        )
    return "\n".join(lines)
