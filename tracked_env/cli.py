"""The ``tracked-env`` command line.

Each subcommand lives in its own module, which provides ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only
when their command runs, so ``tracked-env predict`` never imports torch.

The core's own commands are listed here; commands of other layers (``train`` and
``evaluate`` of ``tracked_env.agents``) are found through the entry-point group
``tracked_env.commands`` (see pyproject.toml), so the core never imports them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import entry_points

ENTRY_POINT_GROUP = "tracked_env.commands"

# the core's commands: name -> (module, one-line help)
_CORE_COMMANDS = {
    "predict": ("tracked_env.commands.predict", "go/no-go verdict and track forces for one steady turn"),
    "map": (
        "tracked_env.commands.gonogo_map",
        "go/no-go map over speed x turning radius or grade x side slope, or P(go) (PNG + CSV)",
    ),
    "figures": (
        "tracked_env.commands.figures",
        "the paper's Figs 2, 6, 7, 8 and 12 and the slope limits per soil as PNGs",
    ),
    "rollout": (
        "tracked_env.commands.rollout",
        "one episode of a registered env with a baseline policy (PNG or GIF)",
    ),
    "limits": (
        "tracked_env.commands.limits",
        "steepest grades and side slope, hardest acceleration and braking, running straight",
    ),
    "fit-soil": (
        "tracked_env.commands.fit_soil",
        "fit c, phi, K (and n, k_c, k_phi) to measured soil tests: soil.yaml, uncertainty.yaml",
    ),
}


def commands() -> dict[str, tuple[str, str]]:
    """Every command: name -> (module, one-line help); the core's, then the plug-ins'.

    A plug-in's command module must stay light to import (its ``HELP`` is read here; the
    heavy imports go inside ``run``)."""
    found = dict(_CORE_COMMANDS)
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        if ep.name not in found:
            found[ep.name] = (ep.value, importlib.import_module(ep.value).HELP)
    return found


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported to add its arguments."""
    parser = argparse.ArgumentParser(
        prog="tracked-env",
        description="Skid-steered tracked vehicles on soft soil: turn solver, "
        "Gymnasium environments and agents (SI units).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in commands().items():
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
