"""Terrain map files: the .npz round trip, the YAML form with .npy/.csv grids, palette
entries of every kind, north-up rows, and errors naming the file, key, unit and range."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from tracked_env import load_soil
from tracked_env.config import ConfigError
from tracked_env.terrain import Terrain, load_terrain, save_terrain

SAND, CLAY = load_soil("kar-dry-sand"), load_soil("lean-clay-32")
WET = SAND.replace(name="wet-sand", cone_index_pa=120e3)


def sample_terrain():
    rng = np.random.default_rng(0)
    heights = rng.normal(0, 2, (7, 9))
    soil = rng.integers(0, 3, (7, 9))
    return Terrain(heights, soil, (SAND, CLAY, WET), 2.5, (100.0, -40.0))


def test_npz_round_trip(tmp_path):
    terrain = sample_terrain()
    path = save_terrain(terrain, tmp_path / "map.npz")
    back = load_terrain(path)
    np.testing.assert_array_equal(back.heights_m, terrain.heights_m)
    np.testing.assert_array_equal(back.soil_index, terrain.soil_index)
    assert back.palette == terrain.palette  # inline mappings: no catalogue needed
    assert (back.cell_size_m, back.origin_m) == (2.5, (100.0, -40.0))
    assert back.height(107.3, -33.1) == terrain.height(107.3, -33.1)
    with np.load(path) as data:  # plain arrays, no pickles
        assert set(data.files) == {"heights_m", "soil_index", "cell_size_m", "origin_m", "palette"}
        assert json.loads(str(data["palette"][2]))["cone_index_pa"] == 120e3


def test_yaml_map_with_npy_and_csv_grids(tmp_path):
    heights = np.arange(12.0).reshape(3, 4)  # rows: y = 10, 11, 12 (first_row min_y)
    soil = np.array([[0, 0, 1, 1], [0, 2, 2, 1], [1, 1, 1, 1]])
    (tmp_path / "grids").mkdir()
    np.save(tmp_path / "grids" / "dem.npy", heights)
    np.savetxt(tmp_path / "grids" / "soil.csv", soil, delimiter=",", fmt="%d")
    (tmp_path / "wet.yaml").write_text(
        yaml.safe_dump({k: v for k, v in WET.as_dict().items() if v is not None and k != "name"})
    )
    (tmp_path / "map.yaml").write_text(
        yaml.safe_dump(
            {
                "heights_m": "grids/dem.npy",
                "soil_index": "grids/soil.csv",
                "cell_size_m": 1.0,
                "origin_m": [5.0, 10.0],
                "palette": [
                    "kar-dry-sand",
                    "wet.yaml",
                    {
                        "name": "clay",
                        **{k: v for k, v in CLAY.as_dict().items() if v is not None and k != "name"},
                    },
                ],
            }
        )
    )
    terrain = load_terrain(tmp_path / "map.yaml")
    np.testing.assert_array_equal(terrain.heights_m, heights)
    assert [s.name for s in terrain.palette] == ["kar-dry-sand", "wet", "clay"]
    assert terrain.palette[1].cone_index_pa == 120e3
    assert terrain.palette[2].replace(name="lean-clay-32") == CLAY
    assert terrain.height(6.5, 11.0) == pytest.approx(5.5)
    assert terrain.soil_at(6.0, 11.0) == 2


def test_north_up_rows_and_csv_heights_without_soil(tmp_path):
    heights = np.array([[3.0, 3.0, 3.0], [2.0, 2.0, 2.0], [1.0, 1.0, 1.0]])  # row 0 = north
    np.savetxt(tmp_path / "dem.csv", heights, delimiter=",")
    (tmp_path / "map.yaml").write_text(
        yaml.safe_dump(
            {"heights_m": "dem.csv", "cell_size_m": 10.0, "first_row": "max_y", "palette": ["kar-dry-sand"]}
        )
    )
    terrain = load_terrain(tmp_path / "map.yaml")
    assert terrain.height(0.0, 0.0) == 1.0 and terrain.height(0.0, 20.0) == 3.0
    assert terrain.inclination(10.0, 10.0, np.pi / 2)[0] == pytest.approx(np.arctan(0.1))
    assert (terrain.soil_index == 0).all()


def _npz(path, **arrays):
    base = {
        "heights_m": np.zeros((3, 4)),
        "soil_index": np.zeros((3, 4), int),
        "cell_size_m": 1.0,
        "origin_m": np.zeros(2),
        "palette": np.array(["kar-dry-sand"]),
    }
    np.savez(path, **{k: v for k, v in {**base, **arrays}.items() if v is not None})
    return path


@pytest.mark.parametrize(
    "arrays, message",
    [
        ({"heights_m": None}, r"map.npz: missing required array heights_m \[m\]"),
        ({"cell_size_m": -2.0}, r"map.npz: cell_size_m \[m\] must be in \(0, 10000\), got -2"),
        ({"cell_size_m": None}, r"map.npz: missing required key\(s\) cell_size_m \[m\]"),
        ({"soil_index": np.full((3, 4), 1)}, r"map.npz: soil_index \[-\] must be in \[0, 0\]"),
        ({"soil_index": np.zeros((4, 3), int)}, r"map.npz: soil_index \[-\] must have the shape"),
        ({"soil_index": np.full((3, 4), 0.5)}, r"map.npz: soil_index \[-\] must hold whole numbers"),
        ({"heights_m": np.full((3, 4), np.inf)}, r"map.npz: heights_m \[m\] must be finite"),
        ({"origin_m": np.array([1.0, 2.0, 3.0])}, r"map.npz: origin_m \[m\] must be a pair"),
        ({"palette": np.array(["no-such-soil"])}, r"map.npz: palette\[0\]: unknown soil 'no-such-soil'"),
        (
            {"palette": np.array(['{"name": "x", "cohesion_pa": 1.0}'])},
            r"map.npz: palette\[0\]: missing required key\(s\) friction_angle_deg \[deg\]",
        ),
        ({"first_row": "top"}, r"map.npz: first_row \[-\] must be one of 'min_y', 'max_y'"),
        ({"units": "ft"}, r"map.npz: unknown key\(s\) units"),
    ],
)
def test_bad_npz_is_refused(tmp_path, arrays, message):
    with pytest.raises(ConfigError, match=message):
        load_terrain(_npz(tmp_path / "map.npz", **arrays))


def test_bad_files_are_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"nope.npz: map file not found"):
        load_terrain(tmp_path / "nope.npz")
    with pytest.raises(ConfigError, match=r"must end in .npz, .yaml or .yml"):
        load_terrain(tmp_path / "map.tif")
    (tmp_path / "map.yaml").write_text(
        yaml.safe_dump({"heights_m": "dem.npy", "cell_size_m": 1.0, "palette": ["kar-dry-sand"]})
    )
    with pytest.raises(ConfigError, match=r"map.yaml: heights_m: grid file .*dem.npy not found"):
        load_terrain(tmp_path / "map.yaml")
    np.savetxt(tmp_path / "dem.txt", np.zeros((3, 3)))
    (tmp_path / "map.yaml").write_text(
        yaml.safe_dump({"heights_m": "dem.txt", "cell_size_m": 1.0, "palette": ["kar-dry-sand"]})
    )
    with pytest.raises(ConfigError, match=r"heights_m: a grid file must end in .npy or .csv"):
        load_terrain(tmp_path / "map.yaml")
    (tmp_path / "map.yaml").write_text(yaml.safe_dump({"heights_m": "dem.npy", "palette": []}))
    with pytest.raises(ConfigError, match=r"map.yaml: missing required key\(s\) cell_size_m \[m\]"):
        load_terrain(tmp_path / "map.yaml")
    with pytest.raises(ValueError, match=r"path must end in .npz"):
        save_terrain(sample_terrain(), tmp_path / "map.yaml")


def _corrupt(path, how):
    """Spoil the .npz map file at ``path`` in place."""
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "not a zip":
        path.write_text("x,y,height\n0,0,1.0\n")
    elif how == "a .npy":
        np.save(path.with_suffix(".npy"), np.zeros((3, 3)))
        path.write_bytes(path.with_suffix(".npy").read_bytes())
    elif how == "bad CRC":  # a compressed member's bytes overwritten: the archive's index intact
        start = data.index(b"heights_m.npy") + 200
        path.write_bytes(data[:start] + bytes(64) + data[start + 64 :])
    elif how == "no arrays":
        import zipfile

        path.unlink()
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("readme.txt", "a map")


@pytest.mark.parametrize(
    "how, message",
    [
        ("truncated", r"map.npz: cannot read the .npz map file: it is not a zip archive"),
        ("empty", r"map.npz: cannot read the .npz map file: it is not a zip archive"),
        ("not a zip", r"map.npz: cannot read the .npz map file: it is not a zip archive"),
        ("a .npy", r"map.npz: cannot read the .npz map file: it is not a zip archive"),
        ("bad CRC", r"map.npz: cannot read the .npz map file \(a corrupt archive\?\): "),
        (
            "no arrays",
            r"map.npz: cannot read the .npz map file: its member\(s\) \['readme.txt'\] "
            r"are not .npy arrays",
        ),
    ],
)
def test_a_corrupt_npz_is_refused_naming_the_file(tmp_path, how, message):
    """A damaged .npz (load_terrain, or the terrain env's terrain=) is a ConfigError naming
    the file, not zipfile's bare BadZipFile."""
    from tracked_env.envs.terrain_env import TrackedTerrainEnv

    path = save_terrain(sample_terrain(), tmp_path / "map.npz")
    _corrupt(path, how)
    with pytest.raises(ConfigError, match=message):
        load_terrain(path)
    with pytest.raises(ConfigError, match=message):
        TrackedTerrainEnv(terrain=str(path))
