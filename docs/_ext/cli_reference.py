"""The ``tracked-env`` parser with every command's arguments, for the CLI reference page.

``tracked_env.cli.build_parser`` adds the arguments of the one command that runs (so that a
command imports only its own module); the reference needs them all. sphinx-argparse reads
the help texts as reST, so they are escaped as the docstrings are (``plain_docstrings``).
"""

import importlib

from plain_docstrings import plain

from tracked_env.cli import build_parser, commands


def parser():
    """``tracked-env``'s parser with the arguments of every command, core and plug-in."""
    full = build_parser()
    subparsers = full._subparsers._group_actions[0].choices  # argparse keeps them there
    for name, (module, _help) in commands().items():
        importlib.import_module(module).add_arguments(subparsers[name])
        for action in subparsers[name]._actions:
            action.help = plain(action.help) if action.help else action.help
    return full
