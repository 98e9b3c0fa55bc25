"""Subcommands of the ``tracked-env`` CLI (see tracked_env/cli.py)."""
