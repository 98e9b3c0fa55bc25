"""Learning curves of several training runs on one figure: each run's EvalCallback success
(``eval/evaluations.npz``, the validation episodes of its training distribution, every
``eval_freq`` steps) against training steps.

    python benchmarks/learning_curves.py "no map views=runs/easy_ppo/seed_0" \
        "both map views=runs/easy_ppo_maps/seed_0" --out docs/terrain_v1_easy_curves.png

Prints each run's last point and its mean over the last five; a run folder of
``tracked-env train --seeds`` is given as its ``seed_<k>`` folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def curve(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(timesteps [steps], success [-]) of a run's evaluations (FileNotFoundError naming the
    file when the run has none)."""
    path = Path(run) / "eval" / "evaluations.npz"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no evaluations (a run folder of tracked-env train)")
    log = np.load(path)
    return log["timesteps"], log["successes"].mean(axis=1)


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", metavar="LABEL=RUN", help="a label and a run folder")
    parser.add_argument("--out", required=True, help="the figure (PNG)")
    parser.add_argument("--title", default="", help="the figure's title")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    for item in args.runs:
        label, sep, run = item.rpartition("=")
        if not sep or not label:
            parser.error(f"expected LABEL=RUN, got {item!r}")
        steps, success = curve(Path(run))
        ax.plot(steps / 1e6, 100 * success, "-", lw=1.5, label=label)
        print(
            f"{label}: {100 * success[-1]:.0f} % at {steps[-1]:,} steps, last five "
            f"{100 * success[-5:].mean():.0f} %"
        )
    ax.set_xlabel("training steps [millions]")
    ax.set_ylabel("validation success [%]")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(args.title, fontsize=9)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
