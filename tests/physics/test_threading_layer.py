"""The threading layer of the package's parallel batches (tracked_env/physics/kernel.py):
TBB where the ``tbb`` dependency is installed (Linux x86_64), else numba's workqueue, never
OpenMP; NUMBA_THREADING_LAYER, when set, decides. Each case runs in a fresh interpreter,
since numba fixes its layer at the first parallel launch of a process."""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys

PROBE = """
import numba, numpy as np, tracked_env as te
te.solve_turns(te.load_vehicle("kar"), te.load_soil("kar-dry-sand"), np.full(64, 2.0),
               np.full(64, 10.0))
print(numba.threading_layer())
"""


def _layer(**env) -> str:
    environ = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    out = subprocess.run(
        [sys.executable, "-c", PROBE],
        env={**environ, **env},
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return out.stdout.strip().splitlines()[-1]


def _tbb_installed() -> bool:
    try:
        importlib.metadata.version("tbb")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


def test_tbb_where_installed_else_the_workqueue():
    assert _layer() == ("tbb" if _tbb_installed() and sys.platform == "linux" else "workqueue")


def test_numba_threading_layer_decides_when_set():
    assert _layer(NUMBA_THREADING_LAYER="workqueue") == "workqueue"
