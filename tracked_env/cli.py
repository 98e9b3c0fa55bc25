"""The ``tracked-env`` command line.

Each subcommand lives in its own module, which provides ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only
when their command runs, so ``tracked-env predict`` never imports torch.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# command name -> (module, one-line help)
_COMMANDS = {
    "predict": ("tracked_env.commands.predict", "go/no-go verdict and track forces for one steady turn"),
    "map": ("tracked_env.commands.gonogo_map", "go/no-go map over speed x turning radius (PNG + CSV)"),
    "figures": ("tracked_env.commands.figures", "the paper's Figs 2, 6, 7, 8 and 12 as PNGs"),
    "train": ("tracked_env.commands.train", "train PPO on TrackedSoftSoil-v0 from a YAML config (runs/<name>/)"),
    "evaluate": ("tracked_env.commands.evaluate", "evaluate a trained or the shipped policy against the baselines (report.md)"),
    "rollout": ("tracked_env.commands.rollout", "one TrackedSoftSoil-v0 episode with a baseline policy (PNG or GIF)"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported to add its arguments."""
    parser = argparse.ArgumentParser(
        prog="tracked-env",
        description="Skid-steered tracked vehicles on soft soil: turn solver, "
                    "Gymnasium environment and agents (SI units).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in _COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        if name == command:
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    args = build_parser(command).parse_args(argv)
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except ValueError as exc:  # bad input: a clear message, no traceback
        print(f"tracked-env {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
