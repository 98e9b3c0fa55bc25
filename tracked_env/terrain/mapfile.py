"""Terrain map files: a fixed terrain from real elevation and soil-survey data, no code needed.

Two forms hold the same keys (docs/terrain.md, "Map files"):

- ``.npz`` (what :func:`save_terrain` writes): arrays ``heights_m`` (ny, nx) [m] and
  ``soil_index`` (ny, nx) [-], scalars ``cell_size_m`` [m], ``origin_m`` (2,) [m],
  optionally ``first_row`` ("min_y" or "max_y"), and ``palette``, a 1-D array of strings.
- ``.yaml`` / ``.yml``: the same keys, but ``heights_m`` and ``soil_index`` name grid files
  (``.npy``, or ``.csv`` of comma-separated numbers, one grid row a line), relative to the
  YAML file's folder, and ``palette`` is a YAML list.

A palette entry is a catalogue soil name, a path to a soil YAML file (relative to the map
file's folder), or a mapping of soil parameters (the keys of a soil YAML file; in a
``.npz`` written as JSON text ``{...}``). ``soil_index`` may be left out: every node is then
palette soil 0. ``origin_m`` defaults to (0, 0). Row 0 of a grid holds the smallest y
unless ``first_row`` is "max_y" (north-up rasters such as GeoTIFF exports); ``origin_m`` is
always the centre of the node with the smallest x and y. Every error is a ``ConfigError``
naming the file and the key.
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from pathlib import Path

import numpy as np
import yaml

from tracked_env.config import ConfigError, Key, load_yaml, validate
from tracked_env.physics.catalogue import load_soil, soil_from_dict
from tracked_env.physics.params import Soil
from tracked_env.terrain.surface import MAX_CELL_SIZE_M, Terrain

__all__ = ["load_terrain", "save_terrain", "soil_from_spec", "MAP_SCHEMA", "FIRST_ROW"]

FIRST_ROW = ("min_y", "max_y")

MAP_SCHEMA = {
    "heights_m": Key(str, "m"),
    "soil_index": Key(str, "-", default=None),
    "cell_size_m": Key(float, "m", f"(0, {MAX_CELL_SIZE_M:g})"),
    "origin_m": Key(list, "m", default=[0.0, 0.0]),
    "first_row": Key(str, default="min_y", choices=FIRST_ROW),
    "palette": Key(list),
}
"""Keys of a map file; in a ``.npz`` the two grids are arrays instead of file names."""

_GRIDS = ("heights_m", "soil_index")


def soil_from_spec(spec, base_dir=".", where: str = "palette") -> Soil:
    """A Soil from a palette entry: a ``Soil``, a catalogue name, a path to a soil YAML file
    (relative to ``base_dir``), a mapping of soil parameters, or that mapping as JSON/YAML
    text starting with ``{``. ConfigError naming ``where`` otherwise."""
    if isinstance(spec, Soil):
        return spec
    if isinstance(spec, str) and spec.lstrip().startswith("{"):
        try:
            spec = yaml.safe_load(spec)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{where}: cannot read the soil mapping {spec!r}: {exc}") from None
    if isinstance(spec, dict):
        return soil_from_dict(spec, where)
    if not isinstance(spec, str) or not spec:
        raise ConfigError(
            f"{where}: a palette entry must be a catalogue soil name, a soil YAML "
            f"path or a mapping of soil parameters, got {spec!r}"
        )
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    if spec.endswith((".yaml", ".yml")) or any(s in spec for s in seps):
        spec = Path(base_dir) / spec
    try:
        return load_soil(spec)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _read_grid(path: Path, key: str, where: str) -> np.ndarray:
    if not path.is_file():
        raise ConfigError(f"{where}: {key}: grid file {path} not found")
    try:
        if path.suffix == ".npy":
            return np.load(path, allow_pickle=False)
        if path.suffix == ".csv":
            return np.loadtxt(path, delimiter=",", ndmin=2)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{where}: {key}: cannot read {path}: {exc}") from None
    raise ConfigError(f"{where}: {key}: a grid file must end in .npy or .csv, got {path.name}")


def _read_npz(path: Path) -> tuple[dict, dict]:
    """(the scalar and palette keys, the grids) of an ``.npz`` map file; ConfigError naming
    the file if it is no zip archive (truncated, or another format under the .npz name), a
    corrupt one, or one holding other files than .npy arrays."""
    if not zipfile.is_zipfile(path):
        raise ConfigError(
            f"{path}: cannot read the .npz map file: it is not a zip archive "
            f"(an .npz is one, as save_terrain writes it); the file is truncated, "
            f"corrupt or of another format"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise ConfigError(
            f"{path}: cannot read the .npz map file (a corrupt archive?): {type(exc).__name__}: {exc}"
        ) from None
    other = sorted(k for k, v in arrays.items() if not isinstance(v, np.ndarray))
    if other:
        raise ConfigError(f"{path}: cannot read the .npz map file: its member(s) {other} are not .npy arrays")
    grids = {k: arrays.pop(k) for k in _GRIDS if k in arrays}
    meta = {}
    for key, value in arrays.items():
        if value.dtype.kind in "USO" and value.ndim <= 1:
            value = value.tolist()
        elif value.ndim == 0:
            value = value.item()
        else:
            value = value.tolist()
        meta[key] = value
    if "heights_m" not in grids:
        raise ConfigError(f"{path}: missing required array heights_m [m] (ny, nx)")
    return meta, grids


def load_terrain(path) -> Terrain:
    """A ``Terrain`` from a ``.npz`` or ``.yaml`` map file (see the module doc)."""
    path = Path(path)
    where = str(path)
    if path.suffix == ".npz":
        if not path.is_file():
            raise ConfigError(f"{where}: map file not found")
        meta, grids = _read_npz(path)
        schema = {k: v for k, v in MAP_SCHEMA.items() if k not in _GRIDS}
        values = validate(meta, schema, where)
    elif path.suffix in (".yaml", ".yml"):
        values = validate(load_yaml(path), MAP_SCHEMA, where)
        grids = {k: _read_grid(path.parent / values[k], k, where) for k in _GRIDS if values[k] is not None}
    else:
        raise ConfigError(f"{where}: a map file must end in .npz, .yaml or .yml")
    if isinstance(values["palette"], str):
        values["palette"] = [values["palette"]]
    palette = tuple(
        soil_from_spec(spec, path.parent, f"{where}: palette[{k}]")
        for k, spec in enumerate(values["palette"])
    )
    heights = grids["heights_m"]
    soil = grids.get("soil_index")
    if soil is None:
        soil = np.zeros(np.shape(heights), dtype=np.int64)
    elif soil.dtype.kind == "f":
        if not np.all(np.isfinite(soil) & (soil == np.round(soil))):
            raise ConfigError(f"{where}: soil_index [-] must hold whole numbers (palette indices)")
        soil = soil.astype(np.int64)
    if values["first_row"] == "max_y":
        heights, soil = np.flipud(heights), np.flipud(soil)
    try:
        return Terrain(heights, soil, palette, values["cell_size_m"], tuple(values["origin_m"]))
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def save_terrain(terrain: Terrain, path) -> Path:
    """Write ``terrain`` to a ``.npz`` map file (palette as inline soil mappings, so the file
    stands alone); returns the path. ``load_terrain`` reads it back exactly."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"path must end in .npz, got {path.name}")
    palette = np.array([json.dumps(soil.as_dict()) for soil in terrain.palette])
    np.savez_compressed(
        path,
        heights_m=terrain.heights_m,
        soil_index=terrain.soil_index,
        cell_size_m=np.float64(terrain.cell_size_m),
        origin_m=np.array(terrain.origin_m, dtype=np.float64),
        palette=palette,
    )
    return path
