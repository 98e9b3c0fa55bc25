"""Frozen parameter records for vehicles and soils (SI units throughout).

Every field is validated on construction: a bad value raises ``ValueError``
naming the field, its unit and the valid range. Nothing here imports Gymnasium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

G = 9.81
"""Gravitational acceleration [m/s^2] (docs/model.md §1)."""

MOTION_RESISTANCE_MODELS = ("auto", "bekker", "cone_index")


def check_range(
    name: str, value, unit: str, low: float, high: float, low_open: bool = True, high_open: bool = True
) -> float:
    """Return ``float(value)`` if it is a finite number inside the interval.

    ``name`` and ``unit`` go into the error message, e.g.
    ``speed [m/s] must be in (0, inf), got -1.0``. ``high=math.inf`` with
    ``high_open=False`` admits infinity itself (used for a straight-running radius).
    """
    if (
        value.__class__ is float
        and ((value > low) if low_open else (value >= low))
        and ((value < high) if high_open else (value <= high))
    ):
        return value  # the common case, first (NaN fails both tests)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} [{unit}] must be a number, got {value!r}")
    v = float(value)
    inside = (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if math.isnan(v) or (math.isinf(v) and not (v == high and not high_open)) or not inside:
        lo_br, hi_br = ("(" if low_open else "["), (")" if high_open else "]")
        raise ValueError(f"{name} [{unit}] must be in {lo_br}{low:g}, {high:g}{hi_br}, got {value!r}")
    return v


@lru_cache(maxsize=None)
def _field_names(cls) -> tuple:
    """The field names of the dataclass ``cls``, in order (``fields`` reckons them anew at
    every call)."""
    return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class Vehicle:
    """A skid-steered tracked vehicle (docs/model.md §1, paper Tables 1-3).

    Attributes:
        name: label used in outputs.
        mass_kg: vehicle mass m [kg], in (0, 1e6).
        cg_height_m: height h of the centre of gravity above ground [m], in [0, 100).
        tread_m: tread B, distance between the track centre lines [m], in (0, 100).
        track_length_m: track contact length l [m], in (0, 100).
        track_width_m: track width b [m], in (0, tread_m).
        sprocket_radius_m: sprocket radius r [m], in (0, 10).
        cg_offset_lateral_m: lateral CG offset c_x from the hull centre line [m],
            positive to the vehicle's left, |c_x| < tread_m / 2.
        cg_offset_longitudinal_m: longitudinal CG offset c_y [m], positive forward,
            |c_y| < track_length_m / 2.
        description: optional human-readable label (source, notes).
    """

    name: str
    mass_kg: float
    cg_height_m: float
    tread_m: float
    track_length_m: float
    track_width_m: float
    sprocket_radius_m: float
    cg_offset_lateral_m: float = 0.0
    cg_offset_longitudinal_m: float = 0.0
    description: str = ""

    def __post_init__(self) -> None:
        ranges = {
            "mass_kg": ("kg", 0.0, 1e6, True),
            "cg_height_m": ("m", 0.0, 100.0, False),
            "tread_m": ("m", 0.0, 100.0, True),
            "track_length_m": ("m", 0.0, 100.0, True),
            "track_width_m": ("m", 0.0, float(self.tread_m) if _is_num(self.tread_m) else 100.0, True),
            "sprocket_radius_m": ("m", 0.0, 10.0, True),
        }
        for key, (unit, lo, hi, lo_open) in ranges.items():
            object.__setattr__(self, key, check_range(key, getattr(self, key), unit, lo, hi, lo_open))
        half_b = self.tread_m / 2
        object.__setattr__(
            self,
            "cg_offset_lateral_m",
            check_range("cg_offset_lateral_m", self.cg_offset_lateral_m, "m", -half_b, half_b),
        )
        half_l = self.track_length_m / 2
        object.__setattr__(
            self,
            "cg_offset_longitudinal_m",
            check_range("cg_offset_longitudinal_m", self.cg_offset_longitudinal_m, "m", -half_l, half_l),
        )
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        _check_description(self.description)

    @property
    def weight_n(self) -> float:
        """Weight W = m g [N]."""
        return self.mass_kg * G

    def replace(self, **changes) -> "Vehicle":
        """A copy with some fields changed (validated again)."""
        return Vehicle(**{**self.as_dict(), **changes})

    def as_dict(self) -> dict:
        """Field name -> value, the keys of the YAML form (plus ``name``)."""
        return {name: getattr(self, name) for name in _field_names(type(self))}


@dataclass(frozen=True)
class Soil:
    """A soft soil (docs/model.md §1, paper Tables 4-6, Wong Table 2.3).

    Attributes:
        name: label used in outputs.
        cohesion_pa: cohesion c [Pa], in [0, 1e6).
        friction_angle_deg: internal friction angle phi [deg], in (0, 90).
        shear_deformation_modulus_m: Janosi-Hanamoto shear deformation modulus K [m],
            in (0, 1).
        bekker_n: Bekker sinkage exponent n [-], in (0, 5), or None.
        bekker_kc: Bekker cohesive modulus k_c [N/m^(n+1)], in [0, 1e9), or None.
        bekker_kphi: Bekker frictional modulus k_phi [N/m^(n+2)], in [0, 1e12), or None.
        cone_index_pa: cone index CI [Pa], in (0, 1e8), or None.
        motion_resistance: "auto" (Bekker when its three parameters are given,
            else cone index), "bekker" or "cone_index".
        description: optional human-readable label (source, notes).

    The Bekker set is all-or-nothing; at least one of the Bekker set and the cone
    index must be given, and k_c/b + k_phi must be positive.
    """

    name: str
    cohesion_pa: float
    friction_angle_deg: float
    shear_deformation_modulus_m: float
    bekker_n: float | None = None
    bekker_kc: float | None = None
    bekker_kphi: float | None = None
    cone_index_pa: float | None = None
    motion_resistance: str = "auto"
    description: str = ""

    def __post_init__(self) -> None:
        checks = {
            "cohesion_pa": ("Pa", 0.0, 1e6, False),
            "friction_angle_deg": ("deg", 0.0, 90.0, True),
            "shear_deformation_modulus_m": ("m", 0.0, 1.0, True),
        }
        for key, (unit, lo, hi, lo_open) in checks.items():
            object.__setattr__(self, key, check_range(key, getattr(self, key), unit, lo, hi, lo_open))
        optional = {
            "bekker_n": ("-", 0.0, 5.0, True),
            "bekker_kc": ("N/m^(n+1)", 0.0, 1e9, False),
            "bekker_kphi": ("N/m^(n+2)", 0.0, 1e12, False),
            "cone_index_pa": ("Pa", 0.0, 1e8, True),
        }
        for key, (unit, lo, hi, lo_open) in optional.items():
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, check_range(key, value, unit, lo, hi, lo_open))
        given = [getattr(self, k) is not None for k in ("bekker_n", "bekker_kc", "bekker_kphi")]
        if any(given) and not all(given):
            raise ValueError(
                "bekker_n, bekker_kc [N/m^(n+1)] and bekker_kphi [N/m^(n+2)] must be given together"
            )
        if not self.has_bekker and self.cone_index_pa is None:
            raise ValueError(
                "a soil needs the Bekker set (bekker_n, bekker_kc, bekker_kphi) "
                "or cone_index_pa [Pa], or both"
            )
        if self.has_bekker and self.bekker_kc == 0.0 and self.bekker_kphi == 0.0:
            raise ValueError("bekker_kc [N/m^(n+1)] and bekker_kphi [N/m^(n+2)] cannot both be 0")
        if self.motion_resistance not in MOTION_RESISTANCE_MODELS:
            raise ValueError(
                f"motion_resistance must be one of {MOTION_RESISTANCE_MODELS}, got {self.motion_resistance!r}"
            )
        if self.motion_resistance == "bekker" and not self.has_bekker:
            raise ValueError("motion_resistance 'bekker' needs bekker_n, bekker_kc and bekker_kphi")
        if self.motion_resistance == "cone_index" and self.cone_index_pa is None:
            raise ValueError("motion_resistance 'cone_index' needs cone_index_pa [Pa]")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        _check_description(self.description)

    @property
    def has_bekker(self) -> bool:
        """True when the Bekker pressure-sinkage set (n, k_c, k_phi) is given."""
        return self.bekker_n is not None

    @property
    def tan_phi(self) -> float:
        """tan(phi) [-]."""
        return math.tan(math.radians(self.friction_angle_deg))

    def replace(self, **changes) -> "Soil":
        """A copy with some fields changed (validated again)."""
        return Soil(**{**self.as_dict(), **changes})

    def as_dict(self) -> dict:
        """Field name -> value, the keys of the YAML form (plus ``name``)."""
        return {name: getattr(self, name) for name in _field_names(type(self))}


def _check_description(value) -> None:
    if not isinstance(value, str):
        raise ValueError(f"description must be a string, got {value!r}")


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
