"""Validated YAML configuration: the one schema checker for every config file.

A schema maps each allowed key to a :class:`Key` (type, unit, valid range,
default). :func:`validate` checks a mapping against it and returns a new dict
with every schema key present (defaults filled in). Every error is a
:class:`ConfigError` that names where (file or section), the key, its unit and
the valid range, e.g.::

    configs/ppo.yaml: learning_rate [1/step] must be in (0, 1), got 2.0

Example::

    SCHEMA = {
        "speed_mps": Key(float, "m/s", "(0, 20]", default=2.0),
        "episode_steps": Key(int, "steps", "[1, inf)", default=200),
        "soil": Key(str, default="kar-dry-sand"),
    }
    cfg = load_config("configs/env.yaml", SCHEMA)

A frozen dataclass whose fields are the keys declares each key once, on its field
(:func:`declare`, :func:`redeclare` in a subclass that changes a default), and
:func:`schema_of` derives its schema from them::

    @dataclass(frozen=True)
    class Run:
        speed_mps: float = declare(float, "m/s", "(0, 20]", default=2.0)
        episode_steps: int = declare(int, "steps", "[1, inf)", default=200)

    cfg = Run(**validate(data, schema_of(Run), "run.yaml"))
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from tracked_env.physics.params import check_range

__all__ = [
    "ConfigError",
    "Key",
    "REQUIRED",
    "declare",
    "redeclare",
    "schema_of",
    "load_yaml",
    "validate",
    "load_config",
]


class ConfigError(ValueError):
    """An invalid configuration; the message names the file or section and the key."""


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Default marker: the key must be given."""

_TYPES = (float, int, str, bool, list, dict)
_RANGE = re.compile(r"^\s*([\[(])\s*([^,\s]+)\s*,\s*([^,\s]+)\s*([\])])\s*$")


@dataclass(frozen=True)
class Key:
    """One schema entry.

    Attributes:
        type: float, int, str, bool, list or dict. A float key takes ints too; an
            int key takes integral floats (``1e6``); bool is never a number. list
            and dict are only type-checked (validate their contents yourself).
        unit: unit shown in messages, "-" for dimensionless.
        range: valid interval for numbers in interval notation, e.g. "(0, 1e6)",
            "[0, inf)"; "[0, inf]" admits infinity itself. The default
            "(-inf, inf)" still rejects NaN and inf. None: no range check here (the
            caller checks, e.g. a parameter dataclass).
        default: value used when the key is absent; REQUIRED makes it mandatory.
            A default of None also lets the key be given as null.
        choices: allowed values of a str key, or None for any string.
    """

    type: type
    unit: str = "-"
    range: str | None = "(-inf, inf)"
    default: Any = REQUIRED
    choices: tuple | None = None

    def __post_init__(self) -> None:
        if self.type not in _TYPES:
            raise TypeError(f"Key type must be one of {[t.__name__ for t in _TYPES]}, got {self.type!r}")
        if self.range is not None and not _RANGE.match(self.range):
            raise ValueError(f"Key range must look like '(0, 1e6)' or '[0, inf)', got {self.range!r}")

    def describe(self) -> str:
        """Human-readable expectation, e.g. ``a number in (0, 1e+06)``."""
        if self.type in (float, int):
            what = "a number" if self.type is float else "an integer"
            return what + (f" in {self.range}" if self.range else "")
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return {str: "a string", bool: "true or false", list: "a list", dict: "a mapping"}[self.type]

    def check(self, name: str, value):
        """Return the checked (and for numbers converted) value; ValueError if bad."""
        label = f"{name} [{self.unit}]"
        if value is None and self.default is None:
            return None
        if self.type in (float, int):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{label} must be {self.describe()}, got {value!r}")
            if self.type is int:
                if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
                    raise ValueError(f"{label} must be {self.describe()}, got {value!r}")
                value = int(value)
            if self.range is not None:
                lo_br, lo, hi, hi_br = _RANGE.match(self.range).groups()
                check_range(
                    name,
                    value,
                    self.unit,
                    float(lo),
                    float(hi),
                    low_open=lo_br == "(",
                    high_open=hi_br == ")",
                )
            return value if self.type is int else float(value)
        if not isinstance(value, self.type) or (self.choices and value not in self.choices):
            raise ValueError(f"{label} must be {self.describe()}, got {value!r}")
        return value


def declare(
    type: type,
    unit: str = "-",
    range: str | None = "(-inf, inf)",
    default: Any = REQUIRED,
    choices: tuple | None = None,
):
    """A dataclass field declared by its schema entry: ``Key(type, unit, range, default,
    choices)`` (see :class:`Key`), kept in the field's metadata for :func:`schema_of`. The
    field itself has no default (the dataclass is built from validated values, every key
    present); its type annotation is the validated value's, which may differ from ``type``
    (a name parsed into an object)."""
    return field(metadata={"key": Key(type, unit, range, default, choices)})


def redeclare(cls, name: str, **changes):
    """Field ``name`` of the dataclass ``cls`` declared again, for a subclass, with its Key's
    ``changes`` (e.g. ``default=0.0``); the field keeps its place in the field order."""
    return field(metadata={"key": replace(schema_of(cls)[name], **changes)})


def schema_of(cls) -> dict[str, Key]:
    """The schema of a dataclass (class or instance) whose fields are declared with
    :func:`declare`: field name -> Key, in field order."""
    return {f.name: f.metadata["key"] for f in fields(cls)}


def validate(data: dict, schema: dict[str, Key], where: str) -> dict:
    """Check ``data`` against ``schema``; return a new dict of all schema keys.

    ``where`` (a file name or section such as ``"env.yaml: reward"``) starts every
    error message. Raises ConfigError for a non-mapping, unknown keys (listing the
    unknown and the allowed keys), missing required keys, wrong types, NaN/inf and
    out-of-range values.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping of keys to values, got {type(data).__name__}")
    unknown = [k for k in data if k not in schema]
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {', '.join(map(str, unknown))}; allowed keys: {', '.join(schema)}"
        )
    missing = [k for k, key in schema.items() if key.default is REQUIRED and k not in data]
    if missing:
        raise ConfigError(
            f"{where}: missing required key(s) "
            + "; ".join(f"{k} [{schema[k].unit}] ({schema[k].describe()})" for k in missing)
        )
    out = {}
    for name, key in schema.items():
        try:
            out[name] = key.check(name, data[name]) if name in data else key.default
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    return out


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e6`` / ``3E-4`` as floats (YAML 1.1 wants a dot)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(path) -> dict:
    """Read a YAML file whose top level is a mapping (an empty file gives ``{}``).

    Raises ConfigError naming the file when it is missing, unreadable, not valid
    YAML or not a mapping.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_Loader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{path}: expected a mapping of keys to values at the top level, got {type(data).__name__}"
        )
    return data


def load_config(path, schema: dict[str, Key]) -> dict:
    """:func:`load_yaml` then :func:`validate`, with the file name in every error."""
    return validate(load_yaml(path), schema, str(path))
