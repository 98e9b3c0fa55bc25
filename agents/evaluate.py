"""Evaluate a policy and the baselines on a fixed held-out set of episodes.

    tracked-env evaluate (--run runs/<name> | --pretrained) [--episodes N] [--soils ...] [--out DIR]

Every policy (the PPO policy, then the ``random``, ``naive`` and ``oracle`` baselines
of :mod:`tracked_env.baselines`) drives the same episodes: same reset seed, same
soil, hence the same goal. The evaluation set is the same for every run: seeds from
``EVAL_SEED_BASE`` on (above every training seed), and the env's default soil
distribution, whatever soils the run trained on. Its episodes (:func:`evaluation_episodes`)
are split into

- ``drawn``: the soil is drawn (and perturbed) by the env from its default
  distribution, and
- ``held-out``: the soil is forced to one of ``HELD_OUT_SOILS``, catalogue soils
  outside the default distribution (the report flags any the run trained on).

The evaluation env takes the run's env_kwargs except ``TRAINING_ONLY_KWARGS``
(training soils and reward weights): the observation, the dynamics and the episode
rules stay those the policy was trained with.

Written into ``--out`` (default: the run folder's ``eval-report/``):

- ``report.md``: outcome table per policy (success with a 95 % Wilson interval,
  failures by reason, time to goal [s], energy [kJ], cost rate [1/step]), the same
  per soil, and the agreement with the analytic go/no-go model;
- ``episodes.csv`` (one row per policy and episode), ``steps.csv`` (one row per
  step), ``summary.csv`` and ``agreement.csv`` (one row per policy);
- pictures: ``gonogo_<soil>.png`` (the soil's speed x radius go/no-go map with the
  chosen manoeuvres overlaid), ``trajectories.png`` (policy vs oracle on the same
  episodes), ``margins.png`` (margin distributions), ``training_curve.png``.

Agreement with the analytic model: every step's ``info["verdict"]`` is the solver's
verdict for the manoeuvre the policy chose, at the state it was in, on the
episode's soil. From it: the share of no-go actions and how many of them ended the
episode in a failure, the margin distribution of the go actions, and the
conservativeness V / V*(kappa), V* the fastest traversable speed in [V_min, V_max]
at the chosen curvature (found on a speed grid and refined by bisection at the
go/no-go boundary; at most ``CONSERVATIVENESS_SAMPLE`` steps per policy, drawn with
a fixed seed).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracked_env import REASONS as FAILURE_REASONS

OUTCOMES = ("success",) + FAILURE_REASONS + ("timeout", "left_arena")
BASELINES = ("random", "naive", "oracle")

EVAL_SEED_BASE = 2_000_000
"""Episode k of the evaluation set resets with seed EVAL_SEED_BASE + k (training seeds
are at most agents.config.MAX_TRAIN_SEED plus the callback's offset)."""

TRAINING_ONLY_KWARGS = ("soils", "soil_perturbation", "progress_weight_per_m", "time_penalty_per_s",
                        "success_bonus", "failure_penalty")
"""Env kwargs of a run that the evaluation leaves at their defaults: the training soil
distribution and the reward weights (the evaluation's metrics do not use the reward)."""

HELD_OUT_SOILS = ("sandy-loam-22", "heavy-clay-40", "lete-sand", "upland-sandy-loam-51")
"""Catalogue soils outside the env's default soil distribution (evaluation only)."""

DEFAULT_EPISODES = 200
HELD_OUT_SHARE = 0.25
"""Share of the default evaluation episodes on HELD_OUT_SOILS."""

CONSERVATIVENESS_SAMPLE = 3000
SPEED_GRID = 41
"""Speeds on the grid used to find V*(kappa) (then refined by 6 bisections)."""

Z_95 = 1.959963984540054


# ------------------------------------------------------------------ the evaluation set
@dataclass(frozen=True)
class EvalEpisode:
    """One evaluation episode: reset seed, forced soil (None: drawn by the env) and split."""

    index: int
    seed: int
    soil: str | None
    split: str  # "drawn", "held-out" or "given"


def evaluation_episodes(n: int = DEFAULT_EPISODES, soils=None) -> list[EvalEpisode]:
    """The fixed evaluation set: ``n`` episodes with seeds ``EVAL_SEED_BASE + k``.

    Without ``soils``: the first ``n - round(HELD_OUT_SHARE n)`` episodes draw their
    soil from the env's default distribution, the rest cycle through ``HELD_OUT_SOILS``.
    With ``soils`` (names or YAML paths): every episode forces one, cycling.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"episodes [-] must be an integer >= 1, got {n!r}")
    if soils:
        return [EvalEpisode(k, EVAL_SEED_BASE + k, str(soils[k % len(soils)]), "given")
                for k in range(n)]
    n_held = round(HELD_OUT_SHARE * n) if n > 1 else 0
    n_train = n - n_held
    return ([EvalEpisode(k, EVAL_SEED_BASE + k, None, "drawn") for k in range(n_train)]
            + [EvalEpisode(k, EVAL_SEED_BASE + k, HELD_OUT_SOILS[(k - n_train) % len(HELD_OUT_SOILS)],
                           "held-out") for k in range(n_train, n)])


# ------------------------------------------------------------------ statistics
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


# ------------------------------------------------------------------ running episodes
@dataclass
class EpisodeRun:
    """What one policy did in one episode (SI units)."""

    policy: str
    episode: EvalEpisode
    soil_name: str
    soil: object  # the episode's Soil (perturbed when drawn)
    goal: tuple
    goal_radius_m: float
    outcome: str
    steps: int
    time_s: float
    energy_j: float
    cost: float
    ret: float
    poses: list  # (x, y, heading) after reset and after each step
    step_rows: list  # dicts, one per step


def run_episode(env, policy, name: str, ep: EvalEpisode) -> EpisodeRun:
    """Run ``policy`` (SB3 ``predict`` interface, deterministic) for one episode."""
    u = env.unwrapped
    obs, info = env.reset(seed=ep.seed, options={"soil": ep.soil} if ep.soil else None)
    poses = [tuple(u.pose)]
    rows = []
    state, start = None, True
    energy = cost = ret = 0.0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]),
                                       deterministic=True)
        start = False
        speed, kappa = u.action_to_manoeuvre(action)
        obs, reward, terminated, truncated, info = env.step(action)
        v = info["verdict"]
        util = max(v["utilisation_outer"] or 0.0, v["utilisation_inner"] or 0.0) \
            if v["traversable"] else float("nan")
        rows.append({"policy": name, "episode": ep.index, "step": len(rows), "x_m": poses[-1][0],
                     "y_m": poses[-1][1], "heading_rad": poses[-1][2], "speed_m_s": speed,
                     "curvature_1_m": kappa, "traversable": bool(v["traversable"]),
                     "reason": v["reason"] or "", "margin": v["margin"] if v["traversable"] else float("nan"),
                     "utilisation": util, "cost": info["cost"], "energy_j": info["energy_j"],
                     "ended_in_failure": bool(terminated and info["failure"] is not None)})
        poses.append(tuple(u.pose))
        energy += info["energy_j"]
        cost += info["cost"]
        ret += float(reward)
        if terminated or truncated:
            break
    if info["is_success"]:
        outcome = "success"
    elif terminated:
        outcome = info["failure"]
    else:  # truncated: the time limit, or out of the arena
        x, y, _ = u.pose
        half = u.arena_half_size_m
        outcome = "timeout" if abs(x) <= half and abs(y) <= half else "left_arena"
    return EpisodeRun(name, ep, u.soil_name, u.soil, tuple(u.goal), u.goal_radius_m, outcome, len(rows),
                      len(rows) * u.dt_s, energy, cost, ret, poses, rows)


def run_policies(policies: dict, env_kwargs: dict, episodes: list[EvalEpisode],
                 env_id: str = "TrackedSoftSoil-v0", progress: bool = True) -> list[EpisodeRun]:
    """Run each ``name -> policy factory(env)`` on all episodes, each in its own env."""
    import gymnasium
    from tqdm import tqdm

    import tracked_env  # noqa: F401  (registers the env)

    runs = []
    bar = tqdm(total=len(policies) * len(episodes), desc="evaluating", unit="ep", disable=not progress)
    for name, factory in policies.items():
        env = gymnasium.make(env_id, **env_kwargs)
        policy = factory(env)
        for ep in episodes:
            bar.set_postfix_str(name)
            runs.append(run_episode(env, policy, name, ep))
            bar.update()
        env.close()
    bar.close()
    return runs


# ------------------------------------------------------------------ metrics
def summarise(runs: list[EpisodeRun]) -> list[dict]:
    """One row per policy: success with its Wilson 95 % interval, outcome rates, means."""
    rows = []
    for name in dict.fromkeys(r.policy for r in runs):
        mine = [r for r in runs if r.policy == name]
        n = len(mine)
        wins = [r for r in mine if r.outcome == "success"]
        lo, hi = wilson_interval(len(wins), n)
        row = {"policy": name, "episodes": n, "success_rate": len(wins) / n,
               "success_ci_low": lo, "success_ci_high": hi}
        for outcome in OUTCOMES[1:]:
            row[f"{outcome}_rate"] = sum(r.outcome == outcome for r in mine) / n
        row["physical_failure_rate"] = sum(r.outcome in FAILURE_REASONS for r in mine) / n
        row["time_to_goal_s"] = float(np.mean([r.time_s for r in wins])) if wins else float("nan")
        row["energy_to_goal_kj"] = float(np.mean([r.energy_j for r in wins])) / 1e3 if wins else float("nan")
        steps = sum(r.steps for r in mine)
        row["cost_rate_per_step"] = sum(r.cost for r in mine) / steps
        row["episode_cost"] = sum(r.cost for r in mine) / n
        row["mean_return"] = float(np.mean([r.ret for r in mine]))
        rows.append(row)
    return rows


def fastest_traversable_speed(vehicle, soil, curvatures, speed_min: float, speed_max: float,
                              straight: float) -> np.ndarray:
    """V*(kappa) [m/s]: the fastest traversable speed in [speed_min, speed_max] at each
    signed curvature [1/m] (|kappa| <= ``straight``: straight running); NaN where none.

    A grid of SPEED_GRID speeds finds the fastest traversable grid speed; 6 bisections
    between it and the next (no-go) grid speed refine it (to grid step / 64).
    """
    from tracked_env.physics.solver import solve_turns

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


def agreement(runs: list[EpisodeRun], env) -> list[dict]:
    """Per policy: agreement of its chosen actions with the analytic go/no-go verdicts."""
    u = env.unwrapped
    v_min, _ = u.action_to_manoeuvre(np.array([-1.0, 0.0]))
    v_max, k_max = u.action_to_manoeuvre(np.array([1.0, 1.0]))
    straight = 1e-4 * k_max  # the env drives |kappa| <= 1e-4 / R_min straight
    rows = []
    for name in dict.fromkeys(r.policy for r in runs):
        mine = [r for r in runs if r.policy == name]
        steps = [(r, s) for r in mine for s in r.step_rows]
        trav = np.array([s["traversable"] for _, s in steps])
        failed = np.array([s["ended_in_failure"] for _, s in steps])
        margins = np.array([s["margin"] for _, s in steps if s["traversable"]])
        nogo = ~trav
        row = {"policy": name, "actions": len(steps), "nogo_share": float(nogo.mean()),
               "nogo_actions": int(nogo.sum()), "nogo_ended_in_failure": int((nogo & failed).sum())}
        for reason in FAILURE_REASONS:
            row[f"nogo_{reason}"] = sum(1 for _, s in steps if s["reason"] == reason)
        for q in (5, 25, 50, 75, 95):
            row[f"margin_p{q}"] = float(np.percentile(margins, q)) if margins.size else float("nan")
        # conservativeness on a fixed-seed sample of the steps
        rng = np.random.default_rng(0)
        pick = np.sort(rng.choice(len(steps), min(len(steps), CONSERVATIVENESS_SAMPLE), replace=False))
        ratios = []
        by_run: dict = {}
        for k in pick:
            run, s = steps[k]
            by_run.setdefault(id(run), (run, []))[1].append(s)
        for run, chosen in by_run.values():
            vstar = fastest_traversable_speed(u.vehicle, run.soil, [s["curvature_1_m"] for s in chosen],
                                              v_min, v_max, straight)
            for s, vs in zip(chosen, vstar):
                s["fastest_traversable_speed_m_s"] = vs
                if np.isfinite(vs):
                    ratios.append(s["speed_m_s"] / vs)
        ratios = np.array(ratios)
        row["conservativeness_steps"] = int(ratios.size)
        for q in (10, 50, 90):
            row[f"speed_ratio_p{q}"] = float(np.percentile(ratios, q)) if ratios.size else float("nan")
        row["speed_ratio_mean"] = float(ratios.mean()) if ratios.size else float("nan")
        rows.append(row)
    return rows


# ------------------------------------------------------------------ output
def _write_csv(path: Path, rows: list[dict]) -> None:
    keys = list(dict.fromkeys(k for row in rows for k in row))
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row.get(k, "")) for k in keys})


def _fmt(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


def _pct(x: float) -> str:
    return "-" if x != x else f"{100 * x:.1f} %"


def _num(x: float, digits: int = 1) -> str:
    return "-" if x != x else f"{x:.{digits}f}"


def write_report(out: Path, title: str, source: str, env_id: str, env_kwargs: dict,
                 eval_kwargs: dict, trained_on: set, episodes: list[EvalEpisode],
                 runs: list[EpisodeRun], summary: list[dict], agree: list[dict],
                 pictures: list[str], seconds: float) -> Path:
    """``report.md``: the tables and links to the pictures."""
    lines = [f"# Evaluation: {title}", "",
             f"- policy: {source}",
             f"- environment: `{env_id}`, evaluation env_kwargs `{json.dumps(eval_kwargs)}` "
             f"(trained with `{json.dumps(env_kwargs)}`)",
             f"- episodes: {len(episodes)} per policy, reset seeds {episodes[0].seed}..{episodes[-1].seed} "
             f"(never used in training); every policy drives the same episodes",
             ]
    for split in dict.fromkeys(ep.split for ep in episodes):
        mine = [r for r in runs if r.policy == runs[0].policy and r.episode.split == split]
        soils = sorted({r.soil_name for r in mine})
        new = [s for s in soils if s not in trained_on]
        what = {"drawn": "soil drawn from the env's default distribution",
                "held-out": "soil forced to one of HELD_OUT_SOILS",
                "given": "soil forced by --soils"}[split]
        lines.append(f"- {split}: {len(mine)} episodes, {what}: {', '.join(soils)}; "
                     f"never seen in training: {', '.join(new) if new else 'none'}")
    from tracked_env.agents.provenance import git_commit, versions
    lines += [f"- code: tracked-env {versions()['tracked-env']}, git {git_commit()}; "
              f"wall time {seconds:.0f} s", "",
              "## Outcomes", "",
              "Success with its 95 % Wilson interval; failure shares by reason; time to goal and "
              "energy (sum of |thrust x sprocket speed x r| x dt) are means over successful "
              "episodes; cost rate is info['cost'] per step.", "",
              "| policy | success [95 % CI] | "
              + " | ".join(o.replace("_", " ") for o in OUTCOMES[1:])
              + " | time to goal [s] | energy [kJ] | cost rate [1/step] |",
              "|---|" + "---|" * (len(OUTCOMES) + 3)]
    for s in summary:
        lines.append(
            f"| {s['policy']} | {_pct(s['success_rate'])} [{_pct(s['success_ci_low'])}, "
            f"{_pct(s['success_ci_high'])}] | " + " | ".join(
                _pct(s[f"{o}_rate"]) for o in OUTCOMES[1:])
            + f" | {_num(s['time_to_goal_s'])} | {_num(s['energy_to_goal_kj'])} | "
              f"{_num(s['cost_rate_per_step'], 3)} |")
    splits_present = list(dict.fromkeys(ep.split for ep in episodes))
    if len(splits_present) > 1:
        lines += ["", "Success by split:", "",
                  "| policy | " + " | ".join(f"{sp} [95 % CI]" for sp in splits_present) + " |",
                  "|---|" + "---|" * len(splits_present)]
        for name in dict.fromkeys(r.policy for r in runs):
            cells = []
            for sp in splits_present:
                mine = [r for r in runs if r.policy == name and r.episode.split == sp]
                k = sum(r.outcome == "success" for r in mine)
                lo, hi = wilson_interval(k, len(mine))
                cells.append(f"{_pct(k / len(mine))} [{_pct(lo)}, {_pct(hi)}] (n = {len(mine)})")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    # per soil
    soils = list(dict.fromkeys(r.soil_name for r in runs))
    names = list(dict.fromkeys(r.policy for r in runs))
    lines += ["", "## Success by soil", "",
              "| soil | split | seen in training | episodes | " + " | ".join(names) + " |",
              "|---|---|---|---|" + "---|" * len(names)]
    for soil in sorted(soils):
        first = [r for r in runs if r.soil_name == soil and r.policy == names[0]]
        split = "/".join(sorted({r.episode.split for r in first}))
        cells = []
        for name in names:
            mine = [r for r in runs if r.soil_name == soil and r.policy == name]
            cells.append(_pct(sum(r.outcome == "success" for r in mine) / len(mine)))
        seen = "yes" if soil in trained_on else "no"
        lines.append(f"| {soil} | {split} | {seen} | {len(first)} | " + " | ".join(cells) + " |")
    lines += ["", "## Agreement with the analytic go/no-go model", "",
              "At every visited state, the solver's verdict for the chosen manoeuvre on the "
              "episode's soil. No-go share: actions the model calls no-go; of those, how many "
              "ended the episode in a failure (the env's terminal_failures). Margin: 1 - max "
              "track utilisation of the go actions. Speed ratio: chosen speed / fastest "
              f"traversable speed at the chosen curvature (sample of up to "
              f"{CONSERVATIVENESS_SAMPLE} steps per policy; 1 = as fast as the soil allows).", "",
              "| policy | actions | no-go share | no-go -> failure | margin p5 / p50 / p95 "
              "| speed ratio p10 / p50 / p90 |",
              "|---|---|---|---|---|---|"]
    for a in agree:
        lines.append(
            f"| {a['policy']} | {a['actions']} | {_pct(a['nogo_share'])} | "
            f"{a['nogo_ended_in_failure']} / {a['nogo_actions']} | "
            f"{_num(a['margin_p5'], 2)} / {_num(a['margin_p50'], 2)} / {_num(a['margin_p95'], 2)} | "
            f"{_num(a['speed_ratio_p10'], 2)} / {_num(a['speed_ratio_p50'], 2)} / "
            f"{_num(a['speed_ratio_p90'], 2)} |")
    lines += ["", "## Pictures", ""]
    lines += [f"![{p}]({p})" for p in pictures]
    lines += ["", "CSV: `episodes.csv`, `steps.csv`, `summary.csv`, `agreement.csv`.", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


# ------------------------------------------------------------------ the whole evaluation
def evaluation_env_kwargs(env_kwargs: dict) -> dict:
    """The run's env_kwargs without ``TRAINING_ONLY_KWARGS``."""
    return {k: v for k, v in env_kwargs.items() if k not in TRAINING_ONLY_KWARGS}


def evaluate(policy, env_kwargs: dict, out, *, episodes: list[EvalEpisode] | None = None,
             env_id: str = "TrackedSoftSoil-v0", title: str = "ppo", source: str = "",
             training_log=None, baselines=BASELINES, progress: bool = True) -> Path:
    """Run ``policy`` and ``baselines`` on ``episodes``; write the report into ``out``.

    ``policy``: anything with SB3's ``predict`` (None: baselines only); ``env_kwargs``:
    those it was trained with (the evaluation env drops ``TRAINING_ONLY_KWARGS``).
    ``training_log``: an EvalCallback ``evaluations.npz`` for the training curve (None:
    no curve). Returns the path of ``report.md``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import gymnasium

    import tracked_env  # noqa: F401
    from tracked_env.agents import plots
    from tracked_env.baselines import make_policy

    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    episodes = episodes or evaluation_episodes()
    eval_kwargs = evaluation_env_kwargs(env_kwargs)
    probe = gymnasium.make(env_id, **eval_kwargs)
    model = getattr(policy, "model", None)
    if model is not None and model.observation_space.shape != probe.observation_space.shape:
        raise ValueError(f"the policy expects observations of shape {model.observation_space.shape}, "
                         f"the env {env_id} with env_kwargs {eval_kwargs} gives "
                         f"{probe.observation_space.shape}")
    trained_on = training_soil_names(env_kwargs)

    policies = {}
    if policy is not None:
        policies[title] = lambda env: policy
    for b in baselines:
        policies[b] = lambda env, b=b: make_policy(b, env, seed=EVAL_SEED_BASE)
    runs = run_policies(policies, eval_kwargs, episodes, env_id=env_id, progress=progress)

    summary = summarise(runs)
    agree = agreement(runs, probe)
    _write_csv(out / "summary.csv", summary)
    _write_csv(out / "agreement.csv", agree)
    _write_csv(out / "episodes.csv", [
        {"policy": r.policy, "episode": r.episode.index, "seed": r.episode.seed, "split": r.episode.split,
         "soil": r.soil_name, "soil_in_training": r.soil_name in trained_on, "goal_x_m": r.goal[0],
         "goal_y_m": r.goal[1], "outcome": r.outcome, "steps": r.steps, "time_s": r.time_s,
         "energy_j": r.energy_j, "cost": r.cost, "return": r.ret}
        for r in runs])
    _write_csv(out / "steps.csv", [s for r in runs for s in r.step_rows])

    pictures = plots.gonogo_overlays(out, runs, probe, main=title if policy is not None else "oracle")
    if policy is not None:
        pictures.append(plots.trajectories(out / "trajectories.png", runs, title, "oracle"))
    pictures.append(plots.margins(out / "margins.png", runs))
    if training_log is not None and Path(training_log).is_file():
        pictures.append(plots.training_curve(out / "training_curve.png", training_log))
    probe.close()
    return write_report(out, title, source, env_id, env_kwargs, eval_kwargs, trained_on, episodes,
                        runs, summary, agree, pictures, time.perf_counter() - start)


def training_soil_names(env_kwargs: dict) -> set[str]:
    """Names of the soils the env draws from with ``env_kwargs`` (catalogue bases included)."""
    from tracked_env import load_soil
    from tracked_env.envs.soft_soil import DEFAULT_SOILS

    names = set()
    for entry in env_kwargs.get("soils") or DEFAULT_SOILS:
        if isinstance(entry, dict):
            names.add(entry.get("name") or "")
            entry = entry["soil"]
        names.add(load_soil(entry).name if isinstance(entry, str) else getattr(entry, "name", ""))
    return names - {""}


# ------------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a training run folder (runs/<name>)")
    src.add_argument("--pretrained", action="store_true",
                     help="the policy shipped in agents/pretrained/ (default env settings)")
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES,
                        help=f"episodes per policy (default {DEFAULT_EPISODES})")
    parser.add_argument("--soils", nargs="+", metavar="SOIL",
                        help="force these soils (catalogue names or YAML paths), cycling; "
                             "default: the held-out set (the env's default distribution + HELD_OUT_SOILS)")
    parser.add_argument("--out", help="output folder (default: <run>/eval-report, or "
                                      "eval-pretrained with --pretrained)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """CLI entry: evaluate, print the outcome table and where the report is."""
    import yaml

    from tracked_env.agents.config import SCHEMA, validate_ppo_config
    from tracked_env.agents.policy import PPOPolicy

    if args.pretrained:
        policy = PPOPolicy.pretrained()
        cfg = {"env_id": SCHEMA["env_id"].default, "env_kwargs": {}}  # the default env
        out = Path(args.out or "eval-pretrained")
        source, training_log, title = "agents/pretrained (shipped)", None, "ppo-pretrained"
    else:
        run_dir = Path(args.run)
        if not (run_dir / "config.yaml").is_file():
            raise ValueError(f"--run {run_dir}: not a training run folder (no config.yaml)")
        cfg = validate_ppo_config(yaml.safe_load((run_dir / "config.yaml").read_text()),
                                  str(run_dir / "config.yaml"))
        policy = PPOPolicy.from_dir(run_dir)
        out = Path(args.out) if args.out else run_dir / "eval-report"
        source, training_log, title = str(run_dir), run_dir / "eval" / "evaluations.npz", "ppo"
    episodes = evaluation_episodes(args.episodes, args.soils)
    report = evaluate(policy, cfg["env_kwargs"], out, episodes=episodes, env_id=cfg["env_id"],
                      title=title, source=source, training_log=training_log,
                      progress=not args.no_progress)
    with open(report.parent / "summary.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            print(f"{row['policy']:>16}: success {100 * float(row['success_rate']):5.1f} % "
                  f"[{100 * float(row['success_ci_low']):.1f}, {100 * float(row['success_ci_high']):.1f}], "
                  f"physical failures {100 * float(row['physical_failure_rate']):5.1f} %, "
                  f"cost rate {float(row['cost_rate_per_step']):.3f} /step")
    print(f"report: {report}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.evaluate", description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except ValueError as exc:
        print(f"agents.evaluate: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
