"""Where a result came from: the source checkout's git commit and the library versions.

Written into a training run's ``meta.json`` and an evaluation's ``report.md``.
"""

from __future__ import annotations

import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

PACKAGES = ("tracked-env", "stable-baselines3", "torch", "gymnasium", "numpy")
"""Distributions whose versions :func:`versions` reports."""


def git_commit() -> str | None:
    """The source checkout's commit (with ``-dirty`` if it has local changes), or None."""
    src = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=src, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=src,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("-dirty" if dirty else "")


def versions() -> dict:
    """Python and library versions (distribution name -> version, None if not installed)."""
    out = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out
