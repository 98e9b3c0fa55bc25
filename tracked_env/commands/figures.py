"""``tracked-env figures``: the paper's Figs 2, 6, 7, 8 and 12 (docs/model.md §8) as PNGs."""

from __future__ import annotations

HELP = "the paper's Figs 2, 6, 7, 8 and 12 and the slope limits per soil as PNGs"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, help="output folder (created if missing)")


def run(args) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from tracked_env import design

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, draw in tqdm(design.FIGURES.items(), desc="figures", unit="fig"):
        written.append(draw(out / name))
    for path in written:
        print(f"wrote {path}")
    return 0
