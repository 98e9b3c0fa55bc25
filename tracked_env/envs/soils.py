"""The env's soil distribution: the one owner of the ``soils`` format.

A soils entry is a catalogue name, a YAML path, a ``Soil``, or a mapping
``{"soil": <one of those>, "name": label, "ranges": {field: [low, high]}, "weight": n}``
(``name``, ``ranges`` and ``weight`` optional). The fields listed in ``ranges`` (any of
``RANGE_FIELDS``, in the field's unit) are drawn uniformly instead of perturbed; the
entry counts ``weight`` times in the draw (an integer >= 1, default 1).

    dist = SoilDistribution.from_entries(None)      # None: DEFAULT_SOILS
    soil = dist.draw(rng, perturbation=0.2)         # rng: a numpy Generator (the env's np_random)
    dist.names                                      # entry names, in order

A draw picks entry k with probability weight_k / sum(weights) (one ``rng.integers`` call),
then scales each of ``PERTURBED_FIELDS`` that the entry does not draw from a range by
U(1 - p, 1 + p) (one ``rng.uniform`` call of ``len(PERTURBED_FIELDS)`` numbers when
p > 0), then draws the range fields in their listed order. The drawn soil carries the
entry's name.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from itertools import accumulate

from tracked_env.config import ConfigError, Key
from tracked_env.physics.catalogue import SOIL_SCHEMA, load_soil
from tracked_env.physics.params import Soil

WHERE = "TrackedSoftSoilEnv"
"""Prefix of the env's configuration errors: the class, which every TrackedSoftSoil id makes."""

DEFAULT_SOILS = (
    "dry-sand",
    "sandy-loam-15",
    "sandy-loam-11-michigan",
    "sandy-loam-23-michigan",
    "clayey-soil-38",
    "clayey-soil-55",
    "lean-clay-32",
    "snow-us",
    "snow-sweden",
    "kar-dry-sand",
    "ehlert-sandy-loam",
    {"soil": "kar-dry-sand", "name": "kar-dry-sand-soft", "ranges": {"cone_index_pa": [90e3, 150e3]}},
    {
        "soil": "ehlert-sandy-loam",
        "name": "ehlert-sandy-loam-soft",
        "ranges": {"cone_index_pa": [110e3, 170e3]},
    },
)
"""The default soil distribution, each entry drawn with equal probability, then perturbed
by ``soil_perturbation``. The last two are soft (low cone index, wet) states of the two
cone-index soils: their high motion resistance makes tight turns immobilise the vehicle."""

PERTURBED_FIELDS = (
    "cohesion_pa",
    "friction_angle_deg",
    "shear_deformation_modulus_m",
    "bekker_kc",
    "bekker_kphi",
    "cone_index_pa",
)
"""Soil fields scaled by ``soil_perturbation`` (the sinkage exponent n is left alone)."""

RANGE_FIELDS = PERTURBED_FIELDS + ("bekker_n",)
"""Soil fields that a soils entry's ``ranges`` may draw uniformly."""

MAX_FRICTION_ANGLE_DEG = 89.0
"""A perturbed friction angle is capped here [deg] (the model needs phi < 90 deg)."""

_MAPPING_KEYS = ("soil", "name", "ranges", "weight")


def check_pair(name: str, value, unit: str, interval: str, where: str = WHERE) -> tuple:
    """A validated (low, high) pair of floats in ``interval`` with low <= high; ConfigError
    naming ``name`` and its unit otherwise."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{where}: {name} [{unit}] must be a (low, high) pair, got {value!r}")
    key = Key(float, unit, interval)
    try:
        lo, hi = (key.check(name, v) for v in value)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if lo > hi:
        raise ConfigError(f"{where}: {name} [{unit}] must have low <= high, got {value!r}")
    return (lo, hi)


@dataclass(frozen=True)
class SoilEntry:
    """One entry of the distribution: its base soil (named as the entry), the fields it
    draws uniformly ((field, (low, high)) pairs, in the unit of the field) and its weight."""

    soil: Soil
    ranges: tuple = ()
    weight: int = 1

    @property
    def name(self) -> str:
        return self.soil.name

    @classmethod
    def parse(cls, entry, where: str = WHERE) -> "SoilEntry":
        """A soils entry (see the module doc) as a ``SoilEntry``; ConfigError naming the key."""
        if isinstance(entry, Soil):
            return cls(entry)
        if not isinstance(entry, dict):
            return cls(load_soil(entry))
        unknown = set(entry) - set(_MAPPING_KEYS)
        if unknown or "soil" not in entry:
            raise ConfigError(
                f"{where}: a soils mapping needs 'soil' and may have 'name', "
                f"'ranges' and 'weight', got keys {sorted(entry)}"
            )
        if isinstance(entry["soil"], dict):
            raise ConfigError(
                f"{where}: soils: 'soil' of a mapping must be a catalogue name, "
                f"a YAML path or a Soil, got a mapping"
            )
        base = cls.parse(entry["soil"], where).soil
        if entry.get("name") is not None:
            try:
                base = base.replace(name=entry["name"])
            except ValueError as exc:
                raise ConfigError(f"{where}: soils: {exc}") from None
        weight = entry.get("weight", 1)
        if isinstance(weight, bool) or not isinstance(weight, int) or weight < 1:
            raise ConfigError(
                f"{where}: soils: weight of {base.name!r} [-] must be an integer >= 1, got {weight!r}"
            )
        ranges = entry.get("ranges") or {}
        if not isinstance(ranges, dict):
            raise ConfigError(
                f"{where}: soils: ranges of {base.name!r} must be a mapping "
                f"field -> [low, high], got {ranges!r}"
            )
        checked = []
        for key, pair in ranges.items():
            if key not in RANGE_FIELDS:
                raise ConfigError(
                    f"{where}: soils: ranges of {base.name!r}: unknown soil "
                    f"field {key!r}; valid: {', '.join(RANGE_FIELDS)}"
                )
            if getattr(base, key) is None:
                raise ConfigError(f"{where}: soils: soil {base.name!r} has no {key}")
            lo, hi = check_pair(
                f"soils: ranges of {base.name!r}: {key}", pair, SOIL_SCHEMA[key].unit, "(-inf, inf)", where
            )
            try:
                base.replace(**{key: lo}), base.replace(**{key: hi})  # both ends valid
            except ValueError as exc:
                raise ConfigError(f"{where}: soils: ranges of {base.name!r}: {exc}") from None
            checked.append((key, (lo, hi)))
        return cls(base, tuple(checked), weight)

    def draw(self, rng, perturbation: float) -> Soil:
        """This entry's soil with its perturbation and range draws from ``rng``."""
        base, ranges = self.soil, self.ranges
        changes = {}
        if perturbation > 0:
            drawn = {key for key, _ in ranges}
            factors = rng.uniform(1.0 - perturbation, 1.0 + perturbation, len(PERTURBED_FIELDS)).tolist()
            for key, factor in zip(PERTURBED_FIELDS, factors):
                value = getattr(base, key)
                if value is not None and key not in drawn:
                    changes[key] = value * factor
            if "friction_angle_deg" in changes:
                changes["friction_angle_deg"] = min(changes["friction_angle_deg"], MAX_FRICTION_ANGLE_DEG)
        for key, (lo, hi) in ranges:
            changes[key] = float(rng.uniform(lo, hi))
        return base.replace(**changes) if changes else base


@dataclass(frozen=True)
class SoilDistribution:
    """The weighted soil entries an env draws its episodes' soils from."""

    entries: tuple

    @classmethod
    def from_entries(cls, entries=None, where: str = WHERE) -> "SoilDistribution":
        """Parse a list of soils entries (None: ``DEFAULT_SOILS``); ConfigError naming the key."""
        entries = DEFAULT_SOILS if entries is None else entries
        if isinstance(entries, (str, dict, Soil)) or not entries:
            raise ConfigError(f"{where}: soils must be a non-empty list of soil entries, got {entries!r}")
        return cls(tuple(SoilEntry.parse(entry, where) for entry in entries))

    @property
    def names(self) -> tuple:
        """The distinct entry names, in the order of the entries."""
        return tuple(dict.fromkeys(entry.name for entry in self.entries))

    @property
    def weights(self) -> tuple:
        """Each entry's weight [-], in order."""
        return tuple(entry.weight for entry in self.entries)

    def draw(self, rng, perturbation: float) -> Soil:
        """One soil: entry k with probability weight_k / total (``rng.integers(total)``, then
        the entry by cumulative weight), perturbed by ``perturbation`` [-] (see the module doc)."""
        cumulative = list(accumulate(self.weights))
        k = int(rng.integers(cumulative[-1]))
        return self.entries[bisect_right(cumulative, k)].draw(rng, perturbation)


def soil_entry_names(entries=None) -> set:
    """Every soil name a distribution involves: the entry names and the names of the soils
    the entries are based on (for a renamed mapping both), e.g. to tell whether an
    evaluation soil was seen in training. ``entries`` None: ``DEFAULT_SOILS``."""
    dist = SoilDistribution.from_entries(entries)
    names = set(dist.names)
    for entry in DEFAULT_SOILS if entries is None else entries:
        if isinstance(entry, dict):
            names.add(SoilEntry.parse(entry["soil"]).name)
    return names
