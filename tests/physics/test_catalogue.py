"""The vehicle/soil catalogue against docs/model.md §6, and the YAML config layer."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import pytest

import tracked_env
from tracked_env.config import ConfigError, Key, load_config, load_yaml, validate
from tracked_env.physics.catalogue import (
    CATALOGUE_DIR,
    SOIL_SCHEMA,
    VEHICLE_SCHEMA,
    load_soil,
    load_vehicle,
    soil_from_dict,
    soil_names,
    vehicle_names,
)
from tracked_env.physics.params import Soil, Vehicle

REPO = Path(__file__).resolve().parents[2]

# docs/model.md §6, paper Tables 1-3: name -> (m, h, B, l, b, r, c_x, c_y)
VEHICLES = {
    "kar": (178000 / 9.81, 1.270, 2.3495, 3.4544, 0.4445, 0.254, 0.0, 0.0),
    "chiang": (25500, 1.3, 2.54, 3.8, 0.45, 0.32, 0.0, 0.0),
    "kings": (2.5, 0.0762, 0.2286, 0.19, 0.0508, 0.0349, 0.0, 0.02),
}
VEHICLE_KEYS = (
    "mass_kg",
    "cg_height_m",
    "tread_m",
    "track_length_m",
    "track_width_m",
    "sprocket_radius_m",
    "cg_offset_lateral_m",
    "cg_offset_longitudinal_m",
)

# docs/model.md §6, paper Tables 4-6: name -> (CI Pa, c Pa, phi deg, K m, n, k_c, k_phi)
PAPER_SOILS = {
    "kar-dry-sand": (828e3, 1040, 28, 0.025, None, None, None),
    "ehlert-sandy-loam": (814e3, 0, 25, 0.025, None, None, None),
    "kings-sand": (None, 0, 25, 0.0175, 0.6397, 6033.43, 441627.05),
}

# Wong's Table 2.3 as printed in docs/model.md §6, in Wong's units:
# name -> (n, k_c kN/m^(n+1), k_phi kN/m^(n+2), c kPa, phi deg)
WONG = {
    "dry-sand": (1.1, 0.99, 1528.43, 1.04, 28),
    "sandy-loam-15": (0.7, 5.27, 1515.04, 1.72, 29),
    "sandy-loam-22": (0.2, 2.56, 43.12, 1.38, 38),
    "sandy-loam-11-michigan": (0.9, 52.53, 1127.97, 4.83, 20),
    "sandy-loam-23-michigan": (0.4, 11.42, 808.96, 9.65, 35),
    "clayey-soil-38": (0.5, 13.19, 692.15, 4.14, 13),
    "clayey-soil-55": (0.7, 16.03, 1262.53, 2.07, 10),
    "heavy-clay-25": (0.13, 12.70, 1555.95, 68.95, 34),
    "heavy-clay-40": (0.11, 1.84, 103.27, 20.69, 6),
    "lean-clay-22": (0.2, 16.43, 1724.69, 68.95, 20),
    "lean-clay-32": (0.15, 1.52, 119.61, 13.79, 11),
    "lete-sand": (0.79, 102, 5301, 1.3, 31.1),
    "upland-sandy-loam-51": (1.10, 74.6, 2080, 3.3, 33.7),
    "rubicon-sandy-loam-43": (0.66, 6.9, 752, 3.7, 29.8),
    "north-gower-clayey-loam-46": (0.73, 41.6, 2471, 6.1, 26.6),
    "grenville-loam-24": (1.01, 0.06, 5880, 3.1, 29.8),
    "snow-us": (1.6, 4.37, 196.72, 1.03, 19.7),
    "snow-sweden": (1.44, 10.55, 66.08, 6.0, 20.7),
}
# K chosen from the typical values of docs/model.md §6 (see each file's comment)
WONG_K = {
    "heavy-clay-25": 0.006,
    "lean-clay-22": 0.006,
    "lete-sand": 0.01,
    "clayey-soil-55": 0.03,
    "heavy-clay-40": 0.03,
}

KAR_YAML = """\
mass_kg: 18144.75
cg_height_m: 1.27
tread_m: 2.3495
track_length_m: 3.4544
track_width_m: 0.4445
sprocket_radius_m: 0.254
"""
SAND_YAML = """\
cohesion_pa: 1040
friction_angle_deg: 28
shear_deformation_modulus_m: 0.025
cone_index_pa: 828000
"""


def write(tmp_path, text, name="thing.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def edit(text: str, key: str, value: str | None) -> str:
    """Replace (or with None drop) one ``key: value`` line; add it when absent."""
    lines = [ln for ln in text.splitlines() if not ln.startswith(key + ":")]
    return "\n".join(lines + ([f"{key}: {value}"] if value is not None else [])) + "\n"


# --- the catalogue ---------------------------------------------------------------------


def test_names_are_the_catalogue_files():
    assert vehicle_names() == sorted(VEHICLES)
    assert soil_names() == sorted({*PAPER_SOILS, *WONG})
    assert sorted(p.stem for p in (CATALOGUE_DIR / "vehicles").glob("*.yaml")) == sorted(VEHICLES)
    assert CATALOGUE_DIR == REPO / "tracked_env" / "physics" / "data"


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_vehicles_match_model_tables(name):
    v = load_vehicle(name)
    assert isinstance(v, Vehicle) and v.name == name and v.description
    for key, expected in zip(VEHICLE_KEYS, VEHICLES[name]):
        assert getattr(v, key) == pytest.approx(expected, rel=1e-12, abs=0), key


def test_kar_mass_is_178_kn_over_g():
    assert abs(load_vehicle("kar").mass_kg * 9.81 - 178e3) <= 1e-9
    assert load_vehicle("kar").weight_n == pytest.approx(178e3, rel=1e-15)
    assert load_vehicle("kings").cg_offset_longitudinal_m == 0.02


@pytest.mark.parametrize("name", sorted(PAPER_SOILS))
def test_paper_soils_match_tables_4_to_6(name):
    s = load_soil(name)
    ci, c, phi, k, n, kc, kphi = PAPER_SOILS[name]
    assert (s.name, s.cone_index_pa, s.cohesion_pa, s.friction_angle_deg) == (name, ci, c, phi)
    assert (s.shear_deformation_modulus_m, s.bekker_n, s.bekker_kc, s.bekker_kphi) == (k, n, kc, kphi)
    assert s.motion_resistance == "auto" and s.description


@pytest.mark.parametrize("name", sorted(WONG))
def test_wong_soils_converted_to_si(name):
    s = load_soil(name)
    n, kc, kphi, c, phi = WONG[name]
    assert s.bekker_n == n and s.friction_angle_deg == phi
    assert s.bekker_kc == pytest.approx(kc * 1e3, rel=1e-12)
    assert s.bekker_kphi == pytest.approx(kphi * 1e3, rel=1e-12)
    assert s.cohesion_pa == pytest.approx(c * 1e3, rel=1e-12)
    assert s.shear_deformation_modulus_m == WONG_K.get(name, 0.025)
    assert s.cone_index_pa is None and s.has_bekker and s.description


def test_snow_us_kphi():
    assert load_soil("snow-us").bekker_kphi == 196720.0


def test_schemas_cover_the_dataclass_fields():
    assert set(VEHICLE_SCHEMA) == {f.name for f in fields(Vehicle)}
    assert set(SOIL_SCHEMA) == {f.name for f in fields(Soil)}


def test_package_exports():
    assert tracked_env.load_vehicle is load_vehicle and tracked_env.Soil is Soil
    assert set(tracked_env.__all__) >= {
        "Vehicle",
        "Soil",
        "load_vehicle",
        "load_soil",
        "vehicle_names",
        "soil_names",
    }


def test_unknown_catalogue_name_lists_the_names():
    with pytest.raises(ConfigError, match="unknown vehicle 'tiger'.*chiang, kar, kings"):
        load_vehicle("tiger")
    with pytest.raises(ConfigError, match="unknown soil 'mud'.*kar-dry-sand.*snow-us"):
        load_soil("mud")


# --- loading from a path ---------------------------------------------------------------


def test_path_loading_names_by_stem_or_name_key(tmp_path, monkeypatch):
    path = write(tmp_path, KAR_YAML, "my-tank.yaml")
    v = load_vehicle(path)
    assert v.name == "my-tank" and v.mass_kg == 18144.75 and v.cg_offset_lateral_m == 0.0
    assert load_vehicle(str(path)) == v
    monkeypatch.chdir(tmp_path)
    assert load_vehicle("my-tank.yaml") == v  # ends in .yaml: a path, not a catalogue name
    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", SAND_YAML + "name: beach\n", "x.yml")
    s = load_soil("sub/x.yml")
    assert s.name == "beach" and s.cone_index_pa == 828e3 and s.bekker_n is None


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml: config file not found"):
        load_soil(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    "text, message",
    [
        ("- 1\n- 2\n", "expected a mapping.*got list"),
        ("mass_kg: [1, 2\n", "cannot read YAML"),
    ],
)
def test_not_a_mapping_or_not_yaml(tmp_path, text, message):
    with pytest.raises(ConfigError, match=f"thing.yaml: {message}"):
        load_vehicle(write(tmp_path, text))


# --- YAML errors name the file and the key --------------------------------------------


def test_unknown_key_listed_with_allowed_keys(tmp_path):
    path = write(tmp_path, edit(KAR_YAML, "mas_kg", "3") + "colour: green\n")
    with pytest.raises(ConfigError) as err:
        load_vehicle(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: unknown key(s) mas_kg, colour")
    assert "allowed keys:" in msg and "mass_kg" in msg and "sprocket_radius_m" in msg


def test_missing_required_key(tmp_path):
    with pytest.raises(ConfigError, match=r"thing.yaml: missing required key\(s\) tread_m \[m\]"):
        load_vehicle(write(tmp_path, edit(KAR_YAML, "tread_m", None)))


@pytest.mark.parametrize("value", ["heavy", "true", "[1, 2]", "null"])
def test_wrong_type(tmp_path, value):
    with pytest.raises(ConfigError, match=r"thing.yaml: mass_kg \[kg\] must be a number"):
        load_vehicle(write(tmp_path, edit(KAR_YAML, "mass_kg", value)))


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", "0", "-5", "2e6"])
def test_bad_mass(tmp_path, value):
    with pytest.raises(ConfigError, match=r"thing.yaml: mass_kg \[kg\] must be in \(0, 1e\+06\)"):
        load_vehicle(write(tmp_path, edit(KAR_YAML, "mass_kg", value)))


@pytest.mark.parametrize("phi", ["0", "90", "120", "-10", ".nan"])
def test_bad_friction_angle(tmp_path, phi):
    with pytest.raises(ConfigError, match=r"thing.yaml: friction_angle_deg \[deg\] must be in \(0, 90\)"):
        load_soil(write(tmp_path, edit(SAND_YAML, "friction_angle_deg", phi)))


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("track_width_m", "3.0", r"track_width_m \[m\] must be in \(0, 2.3495\)"),
        ("cg_offset_longitudinal_m", "2.0", r"cg_offset_longitudinal_m \[m\] must be in \(-1.7272, 1.7272\)"),
        ("description", "7", r"description \[-\] must be a string, got 7"),
    ],
)
def test_dependent_ranges_and_description(tmp_path, key, value, message):
    with pytest.raises(ConfigError, match="thing.yaml: " + message):
        load_vehicle(write(tmp_path, edit(KAR_YAML, key, value)))


@pytest.mark.parametrize(
    "extra, message",
    [
        ("motion_resistance: rolling\n", r"motion_resistance \[-\] must be one of 'auto', 'bekker'"),
        ("motion_resistance: bekker\n", "motion_resistance 'bekker' needs bekker_n"),
        (
            "bekker_n: 0.7\n",
            r"bekker_n, bekker_kc \[N/m\^\(n\+1\)\] and bekker_kphi .* must be given together",
        ),
        ("bekker_kc: .nan\n", r"bekker_kc \[N/m\^\(n\+1\)\] must be in \[0, 1e\+09\), got nan"),
    ],
)
def test_soil_model_keys(tmp_path, extra, message):
    with pytest.raises(ConfigError, match="thing.yaml: " + message):
        load_soil(write(tmp_path, SAND_YAML + extra))


def test_null_optional_key_and_inline_mapping():
    s = soil_from_dict(
        {
            "cohesion_pa": 0,
            "friction_angle_deg": 30,
            "shear_deformation_modulus_m": 0.02,
            "cone_index_pa": 5e5,
            "bekker_n": None,
        },
        name="inline",
    )
    assert s.bekker_n is None and s.name == "inline" and s.cohesion_pa == 0.0
    with pytest.raises(ConfigError, match=r"env.yaml: soil: cone_index_pa \[Pa\] must be in \(0, 1e\+08\)"):
        soil_from_dict({**s.as_dict(), "cone_index_pa": -1.0}, where="env.yaml: soil")


# --- the general validator -------------------------------------------------------------

SCHEMA = {
    "speed_mps": Key(float, "m/s", "(0, 20]", default=2.0),
    "steps": Key(int, "steps", "[1, inf)"),
    "radius_m": Key(float, "m", "(0, inf]", default=math.inf),
    "render": Key(bool, default=False),
    "soil": Key(str, default="kar-dry-sand"),
    "arch": Key(list, default=None),
}


def test_validate_fills_defaults_and_converts():
    out = validate({"steps": 1e6, "speed_mps": 20}, SCHEMA, "ppo")
    assert out == {
        "speed_mps": 20.0,
        "steps": 1_000_000,
        "radius_m": math.inf,
        "render": False,
        "soil": "kar-dry-sand",
        "arch": None,
    }
    assert type(out["steps"]) is int and type(out["speed_mps"]) is float
    assert validate({"steps": 3, "radius_m": math.inf, "arch": [64, 64]}, SCHEMA, "x")["arch"] == [64, 64]


@pytest.mark.parametrize(
    "data, message",
    [
        ({"steps": 1, "speed_mps": 0}, r"ppo: speed_mps \[m/s\] must be in \(0, 20\], got 0"),
        ({"steps": 1, "speed_mps": 20.5}, r"speed_mps \[m/s\] must be in \(0, 20\]"),
        ({"steps": 1, "speed_mps": math.nan}, r"speed_mps \[m/s\] must be in \(0, 20\], got nan"),
        ({"steps": 1, "speed_mps": True}, r"speed_mps \[m/s\] must be a number in \(0, 20\], got True"),
        ({"steps": 2.5}, r"steps \[steps\] must be an integer in \[1, inf\), got 2.5"),
        ({"steps": 0}, r"steps \[steps\] must be in \[1, inf\), got 0"),
        ({"steps": math.inf}, r"steps \[steps\] must be an integer"),
        ({"steps": 1, "render": 1}, r"render \[-\] must be true or false, got 1"),
        ({"steps": 1, "soil": 3}, r"soil \[-\] must be a string, got 3"),
        ({"steps": 1, "arch": "64"}, r"arch \[-\] must be a list"),
        ({}, r"ppo: missing required key\(s\) steps \[steps\] \(an integer in \[1, inf\)\)"),
        (
            {"steps": 1, "lr": 1, "gamma": 0.9},
            r"ppo: unknown key\(s\) lr, gamma; allowed keys: speed_mps, steps",
        ),
        ([1, 2], "ppo: expected a mapping of keys to values, got list"),
    ],
)
def test_validate_errors(data, message):
    with pytest.raises(ConfigError, match=message):
        validate(data, SCHEMA, "ppo")


def test_default_range_rejects_non_finite():
    with pytest.raises(ConfigError, match=r"x \[m\] must be in \(-inf, inf\), got inf"):
        validate({"x": math.inf}, {"x": Key(float, "m")}, "cfg")


def test_bad_schema_is_caught_early():
    with pytest.raises(ValueError, match="Key range must look like"):
        Key(float, "m", "0..1")
    with pytest.raises(TypeError, match="Key type must be one of"):
        Key(tuple)


def test_load_config_reads_exponent_floats(tmp_path):
    path = write(tmp_path, "steps: 1e6  # YAML 1.1 would read this as a string\nspeed_mps: 3E-1\n")
    assert load_config(path, SCHEMA)["steps"] == 1_000_000
    assert load_config(path, SCHEMA)["speed_mps"] == 0.3
    assert load_yaml(write(tmp_path, "", "empty.yaml")) == {}
    with pytest.raises(ConfigError, match=f"{path}: unknown key"):
        load_config(write(tmp_path, "foo: 1\n"), SCHEMA)
