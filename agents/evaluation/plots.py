"""Pictures of an evaluation (matplotlib; the caller selects the Agg backend).

Every function takes the evaluation's PolicyEpisodes
(:class:`tracked_env.agents.evaluation.episodes.PolicyEpisode`), writes one PNG and
returns its file name (relative to the report).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tracked_env.agents.evaluation.metrics import FAILURE_REASONS, by_policy, is_go

_COLOURS = {
    "ppo": "tab:blue",
    "ppo-pretrained": "tab:blue",
    "random": "tab:gray",
    "naive": "tab:red",
    "oracle": "tab:orange",
    "planner": "tab:green",
}
STRAIGHT_R = 300.0
"""Turning radius [m] at which the maps draw straight running (their right edge)."""
_FAIL_MARK = {
    "immobilised": "X",
    "rollover": "v",
    "lateral_skid": ">",
    "inner_track_skid": "<",
    "longitudinal_skid": "^",
}


def _colour(name: str) -> str:
    return _COLOURS.get(name, "tab:purple")


def draw_all(out: Path, runs, env, main: str | None, training_log=None, terrains=None) -> list[str]:
    """Every picture of the report into ``out``; their file names. ``main``: the evaluated
    policy (None: baselines only; the maps then show the oracle's manoeuvres, or the first
    policy's without the oracle, and there are no trajectories nor terrain maps); the
    trajectories beside the oracle's, where it ran; ``training_log``: EvalCallback's
    ``evaluations.npz`` (drawn when the file exists); ``terrains``: on the terrain envs the
    episodes to draw as terrain maps with ``main``'s path and the information-matched
    planner's, or without it the planner's (:func:`terrain_maps`)."""
    names = list(dict.fromkeys(r.policy for r in runs))
    pictures = gonogo_overlays(out, runs, env, main=main or ("oracle" if "oracle" in names else names[0]))
    if main is not None and "oracle" in names:
        pictures.append(
            trajectories(out / "trajectories.png", runs, main, "oracle", env.unwrapped.goal_radius_m)
        )
    pictures.append(margins(out / "margins.png", runs))
    if main is not None and terrains:
        reference = "planner_matched" if "planner_matched" in names else "planner"
        pictures += terrain_maps(out, runs, terrains, main, reference, env.unwrapped.goal_radius_m)
    if training_log is not None and Path(training_log).is_file():
        pictures.append(training_curve(out / "training_curve.png", training_log))
    return pictures


def gonogo_overlays(out: Path, runs, env, main: str, path_name: str = "gonogo_maps.png") -> list[str]:
    """One panel per evaluation soil: its go/no-go map over turning radius x speed
    (as docs/model.md §8's maps: :func:`tracked_env.design.solve_grid`, coloured by verdict with
    ``tracked_env.design.CATEGORY_COLOURS``) with the manoeuvres ``main`` chose on that
    soil overlaid (dot: go, cross: no-go on the episode's own soil).

    A soil drawn from the training distribution is perturbed per episode: its panel
    maps the first episode's instance, the markers come from all its episodes.
    Straight running and radii beyond ``STRAIGHT_R`` are drawn at the right edge.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from tracked_env import design

    u = env.unwrapped
    speeds = np.linspace(u.speed_min_m_s, u.speed_max_m_s, 30)
    radii = np.geomspace(1.0 / u.curvature_max_1_m, STRAIGHT_R, 36)
    mine = [r for r in runs if r.policy == main]
    soils = sorted({r.run.soil_name for r in mine})
    cols = min(4, len(soils))
    rows = math.ceil(len(soils) / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.0 * cols, 3.3 * rows + 0.8), squeeze=False, constrained_layout=True
    )
    cmap = ListedColormap(design.CATEGORY_COLOURS)
    norm = BoundaryNorm(np.arange(len(design.CATEGORIES) + 1) - 0.5, cmap.N)
    for ax, name in zip(axes.flat, soils):
        on_soil = [r for r in mine if r.run.soil_name == name]
        grid = design.solve_grid(u.vehicle, on_soil[0].run.soil, speeds, radii)
        ax.pcolormesh(radii, speeds, design.category_codes(grid), cmap=cmap, norm=norm, shading="nearest")
        ax.set_xscale("log")
        ax.set_xlim(radii[0] / 1.1, STRAIGHT_R * 1.1)
        steps = [s for r in on_soil for s in r.run.steps]
        speed = np.array([s.info["speed_m_s"] for s in steps])
        kappa = np.abs([s.info["curvature_1_m"] for s in steps])
        radius = np.minimum(1.0 / np.maximum(kappa, 1e-300), STRAIGHT_R)
        go = np.array([is_go(s) for s in steps], dtype=bool)
        ax.scatter(radius[go], speed[go], s=8, c="k", alpha=0.4, lw=0)
        ax.scatter(radius[~go], speed[~go], s=28, c="red", marker="x")
        drawn = on_soil[0].episode.soil is None
        ax.set_title(
            f"{name}: {len(on_soil)} ep{', drawn' if drawn else ''}, {int((~go).sum())}/{go.size} no-go",
            fontsize=8,
        )
        ax.set_xlabel("R [m]", fontsize=8)
        ax.set_ylabel("V [m/s]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(soils) :]:
        ax.set_visible(False)
    handles = [
        Patch(facecolor=c, label=n.replace("_", " "))
        for n, c in zip(design.CATEGORIES, design.CATEGORY_COLOURS)
    ]
    handles += [
        plt.Line2D([], [], ls="", marker="o", color="k", alpha=0.5, label=f"{main}: go"),
        plt.Line2D([], [], ls="", marker="x", color="red", label=f"{main}: no-go"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    fig.suptitle(
        f"Go/no-go maps (left turns; right turns are mirror images) with the manoeuvres "
        f"of {main}; straight running and R > {STRAIGHT_R:g} m at the right edge",
        fontsize=10,
    )
    fig.savefig(out / path_name, dpi=90)
    plt.close(fig)
    return [path_name]


def trajectories(path: Path, runs, main: str, reference: str, goal_radius_m: float, n: int = 6) -> str:
    """Paths of ``main`` and ``reference`` on the same episodes (half drawn, half forced
    soils), with the goal circle of radius ``goal_radius_m`` [m]."""
    import matplotlib.pyplot as plt

    by = {(r.policy, r.episode.index): r for r in runs}
    indices = sorted({r.episode.index for r in runs if r.policy == main})
    drawn = [k for k in indices if by[(main, k)].episode.soil is None]
    forced = [k for k in indices if by[(main, k)].episode.soil is not None]
    pick = (drawn[: n // 2] + forced[: n - n // 2]) if drawn and forced else indices[:n]
    cols = min(3, len(pick))
    rows = math.ceil(len(pick) / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False, constrained_layout=True
    )
    for ax, k in zip(axes.flat, pick):
        for name in (reference, main):
            r = by.get((name, k))
            if r is None:
                continue
            xy = np.array([s.pose[:2] for s in r.run.steps] + [r.run.final_pose[:2]])
            ax.plot(
                xy[:, 0],
                xy[:, 1],
                "-",
                color=_colour(name),
                lw=1.5,
                label=f"{name}: {r.run.outcome} ({r.run.length} steps)",
            )
            ax.plot(xy[-1, 0], xy[-1, 1], _FAIL_MARK.get(r.run.outcome, "o"), color=_colour(name), ms=7)
        r = by[(main, k)]
        ax.add_patch(plt.Circle(r.run.goal, goal_radius_m, color="green", alpha=0.3))
        ax.plot(0, 0, "ks", ms=5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"episode {k} ({r.episode.split}): {r.run.soil_name}", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=7)
    for ax in axes.flat[len(pick) :]:
        ax.set_visible(False)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


MAP_EPISODES = 4
"""Episodes drawn as terrain maps (:func:`map_episodes`)."""


def map_episodes(runs, main: str, n: int = MAP_EPISODES) -> list[int]:
    """Indices of the episodes drawn as terrain maps: the first ``n`` where ``main``
    failed physically, topped up with its first other episodes (all in index order)."""
    mine = sorted((r for r in runs if r.policy == main), key=lambda r: r.episode.index)
    failed = [r.episode.index for r in mine if r.run.outcome in FAILURE_REASONS]
    rest = [r.episode.index for r in mine if r.episode.index not in failed]
    return sorted(failed[:n] + rest[: max(0, n - len(failed))])


def terrain_maps(
    out: Path, runs, terrains: dict, main: str, reference: str, goal_radius_m: float
) -> list[str]:
    """TrackedTerrain-v0: one PNG ``terrain_map_<episode>.png`` per episode of ``terrains``
    (``episode index -> (terrain, start pose)``, :func:`tracked_env.agents.evaluation.episodes.
    episode_terrains`): the map (the renderer's hillshade tinted by the soil colours,
    :func:`tracked_env.envs.render.hillshade`), the paths of ``main`` and ``reference`` on it
    (the poses at the step starts and the final pose), the start, the goal circle of radius
    ``goal_radius_m`` [m] and each path's end (marker by failure reason; a dot otherwise).
    RuntimeError when a recorded run did not start at the terrain's start."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    from tracked_env.envs.render import SOIL_COLOURS, hillshade

    by = {(r.policy, r.episode.index): r for r in runs}
    names = []
    for k, (terrain, start) in sorted(terrains.items()):
        fig, ax = plt.subplots(figsize=(6.4, 6.8), constrained_layout=True)
        x_min, x_max, y_min, y_max = terrain.extent_m
        half = terrain.cell_size_m / 2
        ax.imshow(
            hillshade(terrain),
            origin="lower",
            interpolation="bilinear",
            extent=(x_min - half, x_max + half, y_min - half, y_max + half),
        )
        handles = [
            Patch(fc=SOIL_COLOURS[j % len(SOIL_COLOURS)], ec="black", lw=0.5, label=s.name)
            for j, s in enumerate(terrain.palette)
        ]
        for name in (reference, main):
            r = by.get((name, k))
            if r is None:
                continue
            if tuple(r.run.steps[0].pose) != tuple(start):
                raise RuntimeError(
                    f"episode {k}: {name}'s run started at {r.run.steps[0].pose}, the "
                    f"terrain drawn again at {start}: the episode did not reproduce"
                )
            xy = np.array([s.pose[:2] for s in r.run.steps] + [r.run.final_pose[:2]])
            handles.append(
                ax.plot(
                    xy[:, 0],
                    xy[:, 1],
                    "-",
                    color=_colour(name),
                    lw=1.6,
                    label=f"{name}: {r.run.outcome} ({r.run.length} steps)",
                )[0]
            )
            ax.plot(
                xy[-1, 0],
                xy[-1, 1],
                _FAIL_MARK.get(r.run.outcome, "o"),
                color=_colour(name),
                ms=9,
                mec="black",
            )
        r = by[(main, k)]
        ax.add_patch(plt.Circle(r.run.goal, goal_radius_m, fc="gold", ec="darkgoldenrod", alpha=0.6))
        handles.append(ax.plot(*r.run.goal, "*", color="darkgoldenrod", ms=12, label="goal")[0])
        handles.append(ax.plot(start[0], start[1], "ks", ms=6, label="start")[0])
        ax.set_xlim(x_min, x_max)
        ax.set_ylim(y_min, y_max)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(
            f"episode {k} ({r.episode.split}, seed {r.episode.seed}): {main} vs {reference}\n"
            f"path ends: {', '.join(f'{m} {o}' for o, m in _FAIL_MARK.items())}, o otherwise",
            fontsize=7,
        )
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.08),
            ncol=3,
            fontsize=7,
            frameon=False,
        )
        name = f"terrain_map_{k}.png"
        fig.savefig(out / name, dpi=90)
        plt.close(fig)
        names.append(name)
    return names


def margins(path: Path, runs) -> str:
    """Histogram of the verdict margin of every go action, per policy."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    bins = np.linspace(0.0, 1.0, 41)
    for name, mine in by_policy(runs).items():
        steps = [s for r in mine for s in r.run.steps]
        m = np.array([s.info["verdict"]["margin"] for s in steps if is_go(s)])
        nogo = sum(not is_go(s) for s in steps)
        total = len(steps)
        if m.size:
            ax.hist(
                m,
                bins=bins,
                density=True,
                histtype="step",
                lw=1.6,
                color=_colour(name),
                label=f"{name} (no-go {100 * nogo / total:.1f} % of {total} actions)",
            )
    ax.set_xlabel("margin 1 - max track utilisation [-] (go actions)")
    ax.set_ylabel("density")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name


def training_curve(path: Path, evaluations_npz) -> str:
    """EvalCallback's log: mean episode return and success rate against timesteps."""
    import matplotlib.pyplot as plt

    log = np.load(evaluations_npz)
    steps = log["timesteps"]
    results = log["results"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
    mean, std = results.mean(axis=1), results.std(axis=1)
    a1.plot(steps, mean, color="tab:blue")
    a1.fill_between(steps, mean - std, mean + std, color="tab:blue", alpha=0.2)
    a1.set_xlabel("timesteps")
    a1.set_ylabel("evaluation return (mean +- std)")
    if "successes" in log.files and log["successes"].size:
        a2.plot(steps, 100 * log["successes"].mean(axis=1), color="tab:green")
    a2.set_ylim(-2, 102)
    a2.set_xlabel("timesteps")
    a2.set_ylabel("evaluation success [%]")
    fig.suptitle(f"training curve ({results.shape[1]} validation episodes per point)", fontsize=10)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name
