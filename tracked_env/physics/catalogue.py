"""The vehicle and soil catalogue: named YAML files shipped with the package.

``load_vehicle("kar")`` reads ``tracked_env/catalogue/vehicles/kar.yaml``;
``load_soil("path/to/my-soil.yaml")`` reads any file of the same form. The YAML
keys are the dataclass fields of :class:`~tracked_env.physics.params.Vehicle` and
:class:`~tracked_env.physics.params.Soil` (SI units, unit in the key name); ``name``
defaults to the file stem. Key set and types are checked by
:func:`tracked_env.config.validate`, value ranges by the dataclasses; every error
is a :class:`~tracked_env.config.ConfigError` naming the file and the key.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from tracked_env.config import ConfigError, Key, load_yaml, validate
from tracked_env.physics.params import MOTION_RESISTANCE_MODELS, Soil, Vehicle

__all__ = [
    "load_vehicle",
    "load_soil",
    "vehicle_names",
    "soil_names",
    "vehicle_from_dict",
    "soil_from_dict",
    "CATALOGUE_DIR",
    "VEHICLE_SCHEMA",
    "SOIL_SCHEMA",
    "soil_yaml",
]

CATALOGUE_DIR = Path(__file__).parent / "data"
"""Folder holding ``vehicles/*.yaml`` and ``soils/*.yaml`` (package data)."""

# Ranges are left to the dataclasses (range=None): they own them, including the
# dependent ones (track width < tread, CG offsets inside the footprint).
_NAME = {"name": Key(str, default=None), "description": Key(str, default="")}
VEHICLE_SCHEMA = {
    **_NAME,
    "mass_kg": Key(float, "kg", None),
    "cg_height_m": Key(float, "m", None),
    "tread_m": Key(float, "m", None),
    "track_length_m": Key(float, "m", None),
    "track_width_m": Key(float, "m", None),
    "sprocket_radius_m": Key(float, "m", None),
    "cg_offset_lateral_m": Key(float, "m", None, default=0.0),
    "cg_offset_longitudinal_m": Key(float, "m", None, default=0.0),
}
SOIL_SCHEMA = {
    **_NAME,
    "cohesion_pa": Key(float, "Pa", None),
    "friction_angle_deg": Key(float, "deg", None),
    "shear_deformation_modulus_m": Key(float, "m", None),
    "bekker_n": Key(float, "-", None, default=None),
    "bekker_kc": Key(float, "N/m^(n+1)", None, default=None),
    "bekker_kphi": Key(float, "N/m^(n+2)", None, default=None),
    "cone_index_pa": Key(float, "Pa", None, default=None),
    "motion_resistance": Key(str, default="auto", choices=MOTION_RESISTANCE_MODELS),
}


def _from_dict(cls, schema, data: dict, where: str, name: str | None):
    values = validate(data, schema, where)
    if values["name"] is None:
        values["name"] = name
    try:
        return cls(**values)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def vehicle_from_dict(data: dict, where: str = "vehicle", name: str | None = None) -> Vehicle:
    """A Vehicle from a mapping of YAML keys; ``name`` is used when the mapping has none."""
    return _from_dict(Vehicle, VEHICLE_SCHEMA, data, where, name)


def soil_from_dict(data: dict, where: str = "soil", name: str | None = None) -> Soil:
    """A Soil from a mapping of YAML keys; ``name`` is used when the mapping has none."""
    return _from_dict(Soil, SOIL_SCHEMA, data, where, name)


def _names(kind: str) -> list[str]:
    return sorted(p.stem for p in (CATALOGUE_DIR / kind).glob("*.yaml"))


def vehicle_names() -> list[str]:
    """Names of the catalogue vehicles, sorted."""
    return _names("vehicles")


def soil_names() -> list[str]:
    """Names of the catalogue soils, sorted."""
    return _names("soils")


def _resolve(kind: str, name_or_path) -> Path:
    """A path: os.PathLike, or a str ending in .yaml/.yml or containing a separator."""
    if isinstance(name_or_path, os.PathLike):
        return Path(name_or_path)
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ConfigError(
            f"{kind[:-1]} must be a catalogue name or a path to a YAML file, got {name_or_path!r}"
        )
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    if name_or_path.endswith((".yaml", ".yml")) or any(s in name_or_path for s in seps):
        return Path(name_or_path)
    names = _names(kind)
    if name_or_path not in names:
        raise ConfigError(
            f"unknown {kind[:-1]} {name_or_path!r}; available: {', '.join(names)} "
            f"(or give a path to a .yaml file)"
        )
    return CATALOGUE_DIR / kind / f"{name_or_path}.yaml"


def load_vehicle(name_or_path) -> Vehicle:
    """A Vehicle from a catalogue name (see :func:`vehicle_names`) or a YAML file path."""
    path = _resolve("vehicles", name_or_path)
    return vehicle_from_dict(load_yaml(path), str(path), path.stem)


def load_soil(name_or_path) -> Soil:
    """A Soil from a catalogue name (see :func:`soil_names`) or a YAML file path."""
    path = _resolve("soils", name_or_path)
    return soil_from_dict(load_yaml(path), str(path), path.stem)


def soil_yaml(soil: Soil, comment: str = "") -> str:
    """The catalogue YAML text of ``soil`` (the keys of ``SOIL_SCHEMA``, floats at full
    precision, unset optional keys left out), with ``comment`` as leading ``#`` lines;
    :func:`load_soil` reads it back to an equal Soil."""
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    for key, value in soil.as_dict().items():
        if value is not None and key in SOIL_SCHEMA:
            lines.append(f"{key}: {json.dumps(value)}")
    return "\n".join(lines) + "\n"
