"""The pictures of the TrackedTerrain-v1 benchmark cards (docs/environment.md, "Levels").

For each level: test task ``--task`` driven by the privileged planner (the rendered map with
its path and the planned route), beside what the agent sees at the start: the map view's
and the near map view's channels (relative height and soil class of the arena's prior map
at 120 / 36 m, and of the 2 m prior map about the vehicle, both in the arena's frame) and
the local grid (relative height and perceived soil class).

    python benchmarks/level_cards.py [--task 0] [--out docs]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tracked_env.baselines import make_policy  # noqa: E402
from tracked_env.envs.episodes import run_episode  # noqa: E402
from tracked_env.registration import LEVELS  # noqa: E402


def card(level: str, task: int, out: Path) -> Path:
    """Draw level ``level``'s card picture of test task ``task`` into ``out``; its path."""
    env_id = f"TrackedTerrain{level.title()}-v1"
    env = gym.make(env_id, split="test", render_mode="rgb_array")
    u = env.unwrapped
    obs, _ = env.reset(seed=0, options={"task": task})
    g = u.grid_shape[0]
    cells = g * g
    head = u.obs_names.index("height_0_0")
    local = obs["vector"][head : head + 2 * cells].reshape(2, g, g)
    episode = run_episode(env, make_policy("planner", env, seed=0), seed=0, options={"task": task})
    frame = env.render()
    env.close()
    fig = plt.figure(figsize=(16.5, 6.2), dpi=100)
    grid = fig.add_gridspec(2, 5, width_ratios=[2.2, 1, 1, 1, 1])
    ax = fig.add_subplot(grid[:, 0])
    ax.imshow(frame)
    ax.set_axis_off()
    ax.set_title(
        f"{env_id}, test task {task}: planner, {episode.outcome} in {episode.length} steps", fontsize=9
    )
    palette = len(u.terrain.palette)
    soil = {"cmap": "tab10", "vmin": -0.5, "vmax": 9.5}
    panels = []  # (image, title, style, extent [m], its frame's axes' centre or None)
    for name, title in (("map", "map view"), ("near_map", "near map view")):
        m, cell = obs[name], u.map_cells[name]
        off = m[1] == 0  # cells off the map
        heights = np.ma.masked_where(off, (m[0] / 63.75 - 2.0) * u.height_scale_m)  # float codes
        classes = np.ma.masked_where(off, np.rint(m[1].astype(float) * palette / 255.0) - 1)
        half = (m.shape[1] // 2) * cell + cell / 2
        arena = ("the middle" if name == "map" else "the vehicle") if u.config.map_frame == "arena" else None
        panels += [
            (heights, f"{title}: relative height [m]", {"cmap": "terrain"}, (-half, half) * 2, arena),
            (classes, f"{title}: soil class", soil, (-half, half) * 2, arena),
        ]
    r = (g // 2) * u.perception_resolution_m + u.perception_resolution_m / 2
    panels += [
        (
            local[0] * u.height_scale_m,
            "local grid: relative height [m]",
            {"cmap": "terrain"},
            (-r, r, -r, r),
            None,
        ),
        (np.rint(local[1] * palette) - 1, "local grid: soil class", soil, (-r, r, -r, r), None),
    ]
    for k, (image, title, style, ext, arena) in enumerate(panels):
        a = fig.add_subplot(grid[k // 4, 1 + k % 4])
        # the arena's frame: rows along +x, columns along +y, shown with +y up; the vehicle's:
        # rows forward, columns left, shown with forward up and the vehicle's left on the left
        shown = a.imshow(image.T if arena else np.flip(image, axis=1), origin="lower", extent=ext, **style)
        if style["cmap"] == "terrain":
            fig.colorbar(shown, ax=a, fraction=0.046, pad=0.04).ax.tick_params(labelsize=6)
        a.set_title(title, fontsize=8)
        a.set_xlabel(f"x from {arena} [m]" if arena else "right [m]", fontsize=7)
        a.set_ylabel(f"y from {arena} [m]" if arena else "forward [m]", fontsize=7)
        a.tick_params(labelsize=6)
    a = fig.add_subplot(grid[1, 3:])
    a.set_axis_off()
    colours = plt.get_cmap("tab10")
    a.text(0, 0.95, "soil classes (palette index); white: off the map", fontsize=7, va="top")
    for k, s in enumerate(u.terrain.palette):
        a.text(0, 0.85 - 0.09 * k, f"{k}  {s.name}", fontsize=7, va="top", color=colours(k))
    fig.tight_layout()
    path = out / f"terrain_v1_{level}.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", type=int, default=0, help="test-split task index")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs")
    parser.add_argument("--levels", nargs="*", choices=sorted(LEVELS), help="default: all")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    for level in args.levels or LEVELS:
        print(card(level, args.task, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
