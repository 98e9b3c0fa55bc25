"""The soil distribution: defaults, user soils, ranges, weights, forced soils, errors."""

import gymnasium as gym
import numpy as np
import pytest
from envkit import ENV_ID, make

from tracked_env import load_soil, load_vehicle
from tracked_env.config import ConfigError
from tracked_env.envs.soils import DEFAULT_SOILS, SoilDistribution, soil_entry_names

# ------------------------------------------------------------------ soils


def test_default_soil_distribution_mixes_catalogue_and_perturbed_soils():
    env = make()
    names, cohesions = set(), {}
    for seed in range(300):
        env.reset(seed=seed)
        names.add(env.soil_name)
        cohesions.setdefault(env.soil_name, set()).add(env.soil.cohesion_pa)
    assert {"dry-sand", "kar-dry-sand-soft", "ehlert-sandy-loam-soft", "snow-us"} <= names
    base = load_soil("dry-sand").cohesion_pa
    drawn = cohesions["dry-sand"]
    assert len(drawn) > 5 and all(0.8 * base <= c <= 1.2 * base for c in drawn)


def test_user_soils_ranges_and_forced_soil(tmp_path):
    path = tmp_path / "my-soil.yaml"
    path.write_text(
        "cohesion_pa: 2000\nfriction_angle_deg: 30\n"
        "shear_deformation_modulus_m: 0.02\ncone_index_pa: 500000\n"
    )
    env = make(soils=["dry-sand", str(path)], soil_perturbation=0.0)
    names = {env.reset(seed=s)[1]["soil"] for s in range(40)}
    assert names == {"dry-sand", "my-soil"}
    env = make(
        soils=[{"soil": "kar-dry-sand", "name": "wet", "ranges": {"cone_index_pa": [1e5, 2e5]}}],
        soil_perturbation=0.0,
    )
    ci = [env.reset(seed=s)[0] is not None and env.soil.cone_index_pa for s in range(40)]
    assert all(1e5 <= c <= 2e5 for c in ci) and max(ci) - min(ci) > 5e4
    assert env.soil_name == "wet" and env.soil.cohesion_pa == load_soil("kar-dry-sand").cohesion_pa
    env.reset(seed=0, options={"soil": "snow-us"})
    assert env.soil == load_soil("snow-us")


def test_make_with_user_soils_and_vehicle():
    env = gym.make(ENV_ID, soils=["dry-sand", "sandy-loam-15"], vehicle="kar")
    obs, info = env.reset(seed=0)
    assert info["soil"] in ("dry-sand", "sandy-loam-15")
    assert env.unwrapped.vehicle == load_vehicle("kar")
    env.close()


def _with_weight_one(entry):
    return {**entry, "weight": 1} if isinstance(entry, dict) else {"soil": entry, "weight": 1}


def test_all_weights_one_draw_exactly_as_no_weights():
    plain = SoilDistribution.from_entries(None)
    weighted = SoilDistribution.from_entries([_with_weight_one(e) for e in DEFAULT_SOILS])
    assert weighted.weights == (1,) * len(DEFAULT_SOILS) and weighted.names == plain.names
    r1, r2 = np.random.default_rng(8), np.random.default_rng(8)
    assert [plain.draw(r1, 0.2) for _ in range(300)] == [weighted.draw(r2, 0.2) for _ in range(300)]
    # and through the env: same soils, same goals, same first observation
    a, b = make(), make(soils=[_with_weight_one(e) for e in DEFAULT_SOILS])
    for seed in range(30):
        oa, ob = a.reset(seed=seed)[0], b.reset(seed=seed)[0]
        assert a.soil == b.soil and a.goal == b.goal and np.array_equal(oa, ob)


def test_a_weight_two_entry_is_drawn_twice_as_often():
    dist = SoilDistribution.from_entries(["dry-sand", {"soil": "snow-us", "weight": 2}])
    assert dist.weights == (1, 2) and dist.names == ("dry-sand", "snow-us")
    rng = np.random.default_rng(0)
    n = 6000
    share = sum(dist.draw(rng, 0.0).name == "snow-us" for _ in range(n)) / n
    assert share == pytest.approx(2 / 3, abs=0.025)  # 4 standard errors (0.0061)
    env = make(soils=["dry-sand", {"soil": "snow-us", "weight": 3}], soil_perturbation=0.0)
    names = [env.reset(seed=s)[1]["soil"] for s in range(2000)]
    assert names.count("snow-us") / 2000 == pytest.approx(0.75, abs=0.04)


def test_soil_distribution_names_and_soil_entry_names():
    dist = SoilDistribution.from_entries(None)
    assert len(dist.names) == len(DEFAULT_SOILS) == 13
    assert dist.names[0] == "dry-sand" and dist.names[-2:] == ("kar-dry-sand-soft", "ehlert-sandy-loam-soft")
    assert SoilDistribution.from_entries(["dry-sand", "dry-sand"]).names == ("dry-sand",)
    assert soil_entry_names(None) == set(dist.names)  # the bases are entries themselves
    entries = [{"soil": "kar-dry-sand", "name": "wet"}, load_soil("snow-us")]
    assert soil_entry_names(entries) == {"wet", "kar-dry-sand", "snow-us"}


@pytest.mark.parametrize("weight", [0, -1, 1.5, True, "2", None])
def test_bad_weights_name_the_entry_and_the_range(weight):
    with pytest.raises(
        ConfigError,
        match=r"soils: weight of 'kar-dry-sand' \[-\] must be an "
        r"integer >= 1, got ",
    ):
        SoilDistribution.from_entries([{"soil": "kar-dry-sand", "weight": weight}])
    with pytest.raises(ConfigError, match="weight of 'kar-dry-sand'"):
        make(soils=[{"soil": "kar-dry-sand", "weight": weight}])


@pytest.mark.parametrize(
    "entries, match",
    [
        ([], "non-empty list"),
        ("dry-sand", "non-empty list"),
        ([{"soil": "dry-sand", "wieght": 2}], "wieght.*|'weight'"),
        ([{"name": "x"}], "needs 'soil'"),
    ],
)
def test_soil_distribution_errors(entries, match):
    with pytest.raises(ConfigError, match=match):
        SoilDistribution.from_entries(entries)
