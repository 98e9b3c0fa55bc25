"""Task banks of TrackedTerrain-v1: finite sets of verified episodes, in the style of Procgen.

A bank holds, per split (``SPLITS``: train, val, test, disjoint), the seeds of its maps
and each map's task: the start (x, y [m], heading [rad]), the start speed [m/s] and the
goal (x, y) [m]. Map k of a split is the episode that ``draw_task`` draws from
``numpy.random.default_rng(seed)`` with the bank's env keywords; the bank builder
(``benchmarks/build_task_bank.py``) kept it only where the start's roll-in is traversable
and the planner's full search (``detour_check="full"``) found a safe route to the goal.
A map is generated at its first use in a process and kept in memory (``MAP_CACHE``), so a
reset from a bank copies arrays and generates nothing after warm-up.

The file (``.npz``, numpy's zip of arrays; the shipped ones in ``BANK_DIR``) holds, per
split s: ``s_seeds`` (n,) int64, ``s_tasks`` (n, 6) float64 (start x, y, heading, speed,
goal x, y), ``s_digests`` (n, 2) float64 (the map's mean height [m] and mean soil index,
checked when a map is generated: a map that no longer regenerates, after a change of the
generator, is an error naming the file, never a silent substitute); and ``meta``, a JSON
string: ``config`` (the env keywords the tasks depend on, ``BANK_KEYS``, as validated),
``level``, ``build`` (how, when, at which commit, how long). docs/environment.md, "Task
banks", says how the shipped banks were built.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracked_env.config import ConfigError

BANK_DIR = Path(__file__).resolve().parent / "data" / "banks"
"""The shipped banks: ``<name>.npz`` (``task_bank=<name>``)."""

SPLITS = ("train", "val", "test")

BANK_KEYS = (
    "vehicle",
    "dt_s",
    "speed_min_m_s",
    "speed_max_m_s",
    "radius_min_m",
    "goal_radius_m",
    "accel_max_m_s2",
    "soils",
    "soil_perturbation",
    "goal_distance_m",
    "start_speed_m_s",
    "terrain_config",
    "features",
    "features_per_episode",
    "edge_margin_m",
    "max_step_m",
    "max_turn_deg",
)
"""The env keywords a bank's tasks depend on (the draw, the roll-in and the planner's
check); an env with a bank must have the bank's values of all of them."""

DIGEST_RTOL = 1e-9
"""Relative tolerance of a regenerated map's digest (last-bit differences of an FFT
library are no change of the map)."""


def canonical(values: dict) -> str:
    """The JSON text of the ``BANK_KEYS`` entries of validated env keywords (sorted keys;
    inf as the string "inf")."""

    def plain(v):
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        return v

    return json.dumps({k: plain(values[k]) for k in BANK_KEYS}, sort_keys=True)


@dataclass(frozen=True)
class TaskBank:
    """A loaded task bank (module doc). ``seeds[s]``, ``tasks[s]``, ``digests[s]``: split s's
    arrays; ``config``: the canonical JSON of its env keywords; ``meta``: the rest."""

    path: str
    seeds: dict
    tasks: dict
    digests: dict
    config: str
    meta: dict

    @classmethod
    def load(cls, name_or_path: str, where: str) -> "TaskBank":
        """The bank ``name_or_path``: a shipped bank's name (``BANK_DIR``/<name>.npz) or the
        path of an ``.npz`` file. ConfigError naming the file if it is missing, corrupt or
        not a bank."""
        path = Path(name_or_path)
        if path.suffix != ".npz":
            path = BANK_DIR / f"{name_or_path}.npz"
            if not path.is_file():
                names = sorted(p.stem for p in BANK_DIR.glob("*.npz"))
                raise ConfigError(
                    f"{where}: task_bank must be a shipped bank ({', '.join(names)}) "
                    f"or the path of a bank .npz file, got {name_or_path!r}"
                )
        key = str(path.resolve())
        if key in _BANKS:
            return _BANKS[key]
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise ConfigError(
                f"{where}: task_bank file {path} cannot be read as a bank (.npz): {exc}"
            ) from None
        try:
            meta = json.loads(str(arrays["meta"]))
            config = json.dumps(meta["config"], sort_keys=True)
            seeds = {s: arrays[f"{s}_seeds"].astype(np.int64) for s in SPLITS}
            tasks = {s: arrays[f"{s}_tasks"].astype(np.float64) for s in SPLITS}
            digests = {s: arrays[f"{s}_digests"].astype(np.float64) for s in SPLITS}
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(
                f"{where}: task_bank file {path} is not a task bank (missing or "
                f"bad entry {exc}; expected meta and <split>_seeds, _tasks, "
                f"_digests for the splits {', '.join(SPLITS)})"
            ) from None
        for s in SPLITS:
            n = seeds[s].shape
            if (
                len(n) != 1
                or tasks[s].shape != (n[0], 6)
                or digests[s].shape != (n[0], 2)
                or not np.isfinite(tasks[s]).all()
            ):
                raise ConfigError(
                    f"{where}: task_bank file {path}: split {s} has seeds "
                    f"{seeds[s].shape}, tasks {tasks[s].shape} and digests "
                    f"{digests[s].shape}; expected (n,), (n, 6) finite, (n, 2)"
                )
        bank = _BANKS[key] = cls(str(path), seeds, tasks, digests, config, meta)
        return bank

    def size(self, split: str) -> int:
        """Maps in ``split``."""
        return int(self.seeds[split].size)

    def check_config(self, values: dict, where: str) -> None:
        """ConfigError naming the keys if the validated env keywords ``values`` differ from
        the bank's in a ``BANK_KEYS`` entry (its tasks would not be the env's)."""
        ours, theirs = json.loads(canonical(values)), json.loads(self.config)
        bad = [k for k in BANK_KEYS if ours.get(k) != theirs.get(k)]
        if bad:
            diffs = "; ".join(f"{k}: bank {theirs.get(k)!r}, env {ours.get(k)!r}" for k in bad)
            raise ConfigError(
                f"{where}: task_bank {self.path} was built for other values of "
                f"{', '.join(bad)} ({diffs}). Set task_bank=None to draw and "
                f"verify episodes on the fly (about 1 s per reset), or rebuild "
                f"the bank (benchmarks/build_task_bank.py)"
            )

    def check_map(self, split: str, k: int, terrain, task: tuple) -> None:
        """RuntimeError naming the file if map k of ``split``, regenerated as ``terrain``
        with ``task`` (start x, y, heading, speed, goal x, y), is not the bank's."""
        digest = map_digest(terrain)
        want = self.digests[split][k]
        if not np.allclose(task, self.tasks[split][k], rtol=DIGEST_RTOL, atol=1e-9) or not np.allclose(
            digest, want, rtol=DIGEST_RTOL, atol=1e-12
        ):
            raise RuntimeError(
                f"task_bank file {self.path}: map {k} of split {split} (seed "
                f"{int(self.seeds[split][k])}) regenerates as task {task} with "
                f"digest {digest}, but the bank holds {tuple(self.tasks[split][k])} "
                f"and {tuple(want)}: the generator has changed since the bank was "
                f"built; rebuild it (benchmarks/build_task_bank.py)"
            )


_BANKS: dict = {}
"""Loaded banks by resolved path (one copy per process)."""

MAP_CACHE: dict = {}
"""Generated maps by (bank path, split, index, vehicle name, perception, map view cell [m] or
None): what ``TrackedTerrainEnv`` keeps of a bank map after its first use (its ``Terrain``,
prior map, palette parameters, roll-in), shared by every env of the process with the same
vehicle, perception and map view. About 0.5 MB a map."""


def write_bank(path, level: str, values: dict, rows: dict, build: dict) -> None:
    """Write a bank file (module doc) at ``path``: ``values`` the validated env keywords its
    tasks were drawn with, ``rows[split]`` a list of (seed, task (6), digest (2)) per map,
    ``build`` how it was made."""
    arrays = {}
    for split in SPLITS:
        got = rows[split]
        arrays[f"{split}_seeds"] = np.array([r[0] for r in got], np.int64)
        arrays[f"{split}_tasks"] = np.array([r[1] for r in got], np.float64).reshape(-1, 6)
        arrays[f"{split}_digests"] = np.array([r[2] for r in got], np.float64).reshape(-1, 2)
    meta = {"level": level, "config": json.loads(canonical(values)), "build": build}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), **arrays)


def map_digest(terrain) -> tuple:
    """(mean height [m], mean palette index [-]) of a ``Terrain``: a bank's check that a map
    regenerates as it was built."""
    return float(terrain.heights_m.mean()), float(terrain.soil_index.mean())
