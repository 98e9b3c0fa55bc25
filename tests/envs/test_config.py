"""The env's configuration: ENV_SCHEMA checks, cross-field checks, EnvConfig, reset options."""

import pytest
from envkit import make

from tracked_env import REASONS, load_vehicle
from tracked_env.config import ConfigError
from tracked_env.envs.config import ENV_SCHEMA, EnvConfig


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"speed_max": 3.0}, "unknown key.*speed_max"),
        ({"dt_s": 0.0}, r"dt_s \[s\] must be in \(0, 3600\]"),
        ({"speed_min_m_s": 3.0, "speed_max_m_s": 2.0}, "speed_max_m_s"),
        ({"radius_min_m": -1.0}, r"radius_min_m \[m\]"),
        ({"goal_distance_m": [30.0, 10.0]}, "goal_distance_m"),
        ({"goal_radius_m": 25.0}, "goal_radius_m"),
        ({"arena_half_size_m": 40.0}, "arena_half_size_m"),
        ({"max_steps": 0}, "max_steps"),
        ({"noise_std": float("nan")}, "noise_std"),
        ({"cost_threshold": 1.5}, "cost_threshold"),
        ({"terminal_failures": ["immobilized"]}, "immobilized"),
        ({"soils": []}, "soils"),
        ({"soils": ["no-such-soil"]}, "no-such-soil"),
        ({"soils": [{"soil": "dry-sand", "ranges": {"cohesion": [0, 1]}}]}, "cohesion"),
        ({"soils": [{"soil": "dry-sand", "ranges": {"cone_index_pa": [1e5, 2e5]}}]}, "cone_index_pa"),
        ({"soils": [{"soil": "dry-sand", "ranges": {"cohesion_pa": [-5.0, 1.0]}}]}, "cohesion_pa"),
        ({"soil_perturbation": 1.0}, "soil_perturbation"),
        ({"observe_soil": "yes"}, "observe_soil"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_configuration_errors_name_the_key(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        make(**kwargs)


def test_reset_option_errors():
    env = make()
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"soils": "dry-sand"})
    with pytest.raises(ValueError, match="arena"):
        env.reset(options={"goal": (1e4, 0.0)})


def test_env_config_is_frozen_and_holds_every_schema_key():
    import dataclasses

    env = make()
    cfg = env.config
    assert isinstance(cfg, EnvConfig)
    assert [f.name for f in dataclasses.fields(cfg)] == list(ENV_SCHEMA)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.dt_s = 2.0
    assert cfg.vehicle is env.vehicle and cfg.vehicle == load_vehicle("kar")
    assert cfg.goal_distance_m == (20.0, 50.0) and cfg.terminal_failures == REASONS
    for key in (
        "dt_s",
        "speed_min_m_s",
        "speed_max_m_s",
        "radius_min_m",
        "goal_radius_m",
        "arena_half_size_m",
        "max_steps",
        "noise_std",
        "cost_threshold",
    ):
        assert getattr(env, key) == getattr(cfg, key) == ENV_SCHEMA[key].default


def test_env_config_accepts_tuples_and_a_vehicle_object():
    vehicle = load_vehicle("kar")
    cfg = EnvConfig.from_kwargs(
        vehicle=vehicle, goal_distance_m=(10.0, 30.0), soils=("dry-sand",), terminal_failures=("rollover",)
    )
    assert cfg.vehicle is vehicle and cfg.goal_distance_m == (10.0, 30.0)
    assert cfg.soils.names == ("dry-sand",) and cfg.terminal_failures == ("rollover",)


def test_straight_and_maximum_curvature_follow_the_minimum_radius():
    env = make(radius_min_m=4.0)
    assert env.curvature_max_1_m == 0.25 == env.config.curvature_max_1_m
    assert env.straight_curvature_1_m == pytest.approx(1e-4 / 4.0, rel=1e-15)
    assert env.action_to_manoeuvre([0.0, 1.0])[1] == env.curvature_max_1_m
