"""TrackedTerrain-v1's pieces over v0's class: task banks (splits, num_maps, the task
option, the map cache, every bad file or mismatch named), the map view's codes, the
headroom entry, the flat and Dict formats, and the native vector env on v1's keywords."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from terrainkit import SAND, flat_terrain
from test_vector_env import reset_alike, step_alike

from tracked_env.config import ConfigError, validate
from tracked_env.envs.observation import headroom
from tracked_env.envs.task_bank import MAP_CACHE, SPLITS, TaskBank, map_digest, write_bank
from tracked_env.envs.terrain_config import TERRAIN_ENV_SCHEMA
from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.envs.terrain_step import MAP_CHANNELS
from tracked_env.physics.params import G
from tracked_env.registration import terrain_v1
from tracked_env.terrain import Terrain, prior_map

EASY = {**terrain_v1("easy"), "task_bank": None}
"""Easy v1's keywords, its episodes drawn on the fly."""
FAST = {**EASY, "detour_check": "none"}
"""... and unchecked (no planner: fast)."""
SEEDS = {"train": range(0, 6), "val": range(100, 103), "test": range(200, 204)}


def bank_rows(seeds=SEEDS):
    """Rows of a bank of the given map seeds (unverified: these tests are of the mechanism;
    benchmarks/build_task_bank.py keeps only verified ones)."""
    env = TrackedTerrainEnv(**FAST)
    rows = {}
    for split in SPLITS:
        rows[split] = []
        for seed in seeds[split]:
            env.draw_map(seed)
            rows[split].append((seed, (*env.start, env.speed_m_s, *env.goal), map_digest(env.terrain)))
    return rows


@pytest.fixture(scope="module")
def bank(tmp_path_factory):
    path = tmp_path_factory.mktemp("bank") / "easy.npz"
    write_bank(path, "easy", validate(EASY, TERRAIN_ENV_SCHEMA, "test"), bank_rows(), {})
    return str(path)


def banked(path, **kw):
    return TrackedTerrainEnv(**{**terrain_v1("easy"), "task_bank": path, **kw})


# ------------------------------------------------------------------ task banks


def test_a_bank_reset_gives_the_bank_s_task_and_regenerates_its_map_once(bank):
    env = banked(bank, split="test")
    obs, _ = env.reset(seed=0, options={"task": 2})
    assert env.task == ("test", 2) and env.draws == 1
    want = TaskBank.load(bank, "t").tasks["test"][2]
    assert (*env.start, env.speed_m_s, *env.goal) == tuple(want)
    fresh = TrackedTerrainEnv(**FAST)
    fresh.draw_map(202)
    assert np.array_equal(env.terrain.heights_m, fresh.terrain.heights_m)
    # the second time from memory (nothing drawn), the same first observation
    again, _ = banked(bank, split="test").reset(seed=0, options={"task": 2})
    assert np.array_equal(obs["vector"], again["vector"]) and np.array_equal(obs["map"], again["map"])
    assert (
        MAP_CACHE[
            (
                bank,
                "test",
                2,
                env.vehicle.name,
                env.perception,
                env.map_resolution_m,
                env.near_map_resolution_m,
            )
        ][0]
        is env.terrain
    )


def test_envs_with_another_map_view_or_perception_do_not_share_a_kept_map_s_arrays(bank):
    # the prior map and the "noisy" strengths kept with a bank map are the env's own: an env
    # with a finer map view, or another perception, after the first, gets its own
    first = banked(bank, split="test", near_map_radius_m=0.0)
    first.reset(seed=0, options={"task": 1})
    finer = banked(bank, split="test", map_resolution_m=first.map_resolution_m / 2)
    obs, _ = finer.reset(seed=0, options={"task": 1})
    assert finer.prior_map.cell_size_m == first.map_resolution_m / 2
    assert finer.observation_space.contains(obs)
    near = banked(bank, split="test", near_map_radius_m=20.0)
    obs, _ = near.reset(seed=0, options={"task": 1})
    assert near.near_prior_map.cell_size_m == 2.0 and first.near_prior_map is None
    assert near.observation_space.contains(obs) and obs["near_map"].shape == (2, 21, 21)
    noisy = banked(bank, split="test", perception="noisy")
    noisy.reset(seed=0, options={"task": 1})
    assert len(noisy._strengths) == len(noisy.terrain.palette) and not first._strengths


def test_resets_draw_tasks_uniformly_from_the_split_s_first_num_maps(bank):
    env = banked(bank, num_maps=3)
    seen = [env.reset(seed=s)[1] and env.task for s in range(60)]
    assert {t for t in seen} == {("train", k) for k in range(3)}
    assert [env.reset(seed=s) and env.task for s in (7, 7)] == [seen[7]] * 2
    env = banked(bank, split="val")
    assert {env.reset(seed=s)[1] and env.task[1] for s in range(40)} == {0, 1, 2}


def test_the_splits_are_disjoint_maps():
    b = bank_rows({"train": range(3), "val": range(3, 5), "test": range(5, 8)})
    digests = [r[2] for split in SPLITS for r in b[split]]
    assert len(set(digests)) == len(digests)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"num_maps": 7}, ConfigError, r"num_maps \[maps\] must be in \[0, 6\]"),
        ({"split": "holdout"}, ConfigError, "split.*train"),
        (
            {"goal_distance_m": [20.0, 45.0]},
            ConfigError,
            r"was built for other values of goal_distance_m.*task_bank=None",
        ),
        ({"terrain": flat_terrain()}, ConfigError, "task_bank and terrain exclude each other"),
    ],
)
def test_bad_bank_keywords_are_named(bank, kwargs, error, match):
    with pytest.raises(error, match=match):
        banked(bank, **kwargs)


def test_num_maps_needs_a_bank_and_a_bank_name_must_exist():
    with pytest.raises(ConfigError, match=r"num_maps \[maps\] needs a task_bank"):
        TrackedTerrainEnv(**FAST, num_maps=3)
    with pytest.raises(ConfigError, match="task_bank must be a shipped bank"):
        TrackedTerrainEnv(**{**FAST, "task_bank": "impossible"})


def test_bad_reset_options_with_a_bank_are_named(bank):
    env = banked(bank)
    with pytest.raises(ValueError, match=r"task \[-\] must be an int in \[0, 5\]"):
        env.reset(options={"task": 6})
    with pytest.raises(ValueError, match="start, goal need task_bank=None"):
        env.reset(options={"start": (10.0, 10.0, 0.0), "goal": (40.0, 10.0)})
    with pytest.raises(ValueError, match="task needs a task bank"):
        TrackedTerrainEnv(**FAST).reset(options={"task": 0})


def test_a_corrupt_or_foreign_bank_file_is_named(tmp_path):
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ConfigError, match=f"task_bank file {bad} cannot be read"):
        TrackedTerrainEnv(**{**FAST, "task_bank": str(bad)})
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, heights=np.zeros(3))
    with pytest.raises(ConfigError, match=f"task_bank file {foreign} is not a task bank"):
        TrackedTerrainEnv(**{**FAST, "task_bank": str(foreign)})


def test_a_map_that_no_longer_regenerates_is_an_error_naming_the_file(tmp_path):
    rows = bank_rows({"train": [0, 1], "val": [2], "test": [3]})
    seed, task, (mean_h, mean_s) = rows["train"][1]
    rows["train"][1] = (seed, task, (mean_h + 1e-3, mean_s))
    path = tmp_path / "stale.npz"
    write_bank(path, "easy", validate(EASY, TERRAIN_ENV_SCHEMA, "test"), rows, {})
    env = banked(str(path))
    env.reset(options={"task": 0})
    with pytest.raises(RuntimeError, match=f"task_bank file {path}: map 1 of split train"):
        env.reset(options={"task": 1})


def test_the_bank_s_meta_records_the_env_keywords():
    meta_config = json.loads(json.dumps(validate(EASY, TERRAIN_ENV_SCHEMA, "t")["terrain_config"]))
    assert meta_config == {"max_slope_deg": 25.0}


# ------------------------------------------------------------------ the map view


def _ramp(slope=0.1, soils=2):
    """A plane rising along x (heights slope * x) with soil 1 where y > 0."""
    x = np.arange(-100.0, 101.0)
    heights = np.tile(slope * x, (x.size, 1))
    soil = (np.arange(x.size)[:, None] > 100).repeat(x.size, 1).astype(int) * (soils - 1)
    return Terrain(heights, soil, (SAND, SAND.replace(name="sand-2"))[:soils], 1.0, (-100.0, -100.0))


VEHICLE_FRAME = {"map_frame": "vehicle", "map_radius_m": 108.0, "map_resolution_m": 6.0}
"""A map view that turns and moves with the vehicle: 37 x 37 cells of 6 m."""


def test_the_map_view_codes_height_and_soil():
    env = TrackedTerrainEnv(**{**FAST, **VEHICLE_FRAME, "terrain": _ramp(), "near_map_radius_m": 0.0})
    obs, _ = env.reset(seed=0, options={"start": (0.0, -20.0, 0.0), "goal": (30.0, -20.0), "speed": 1.0})
    codes = obs["map"]
    assert codes.shape == env.map_shapes["map"] == (len(MAP_CHANNELS), 37, 37)
    assert codes.dtype == np.uint8 and env.map_shapes["near_map"] == (len(MAP_CHANNELS), 0, 0)
    offsets = np.arange(-18, 19) * 6.0
    centre = 18
    # heading +x: forward is +x, so forward offset f rises slope * f (the prior is exact on a plane
    # inside the map); relative height / 5 m in [-2, 2] onto [0, 255]
    for a in (centre - 3, centre, centre + 4):
        want = round((0.1 * offsets[a] / 5.0 + 2.0) * 63.75)
        assert codes[0, a, centre] == want
    # soil class (index + 1) / 2 x 255: soil 0 at y < 0 (right, b < centre), soil 1 beyond
    assert codes[1, centre, centre - 2] == round(255 / 2) and codes[1, centre, centre + 6] == 255
    # off the map (beyond 100 m forward): height code of level ground, soil 0
    assert codes[1, -1, centre] == 0 and codes[0, -1, centre] == 128
    # the target 30 m ahead is in the vector, not in the map
    assert obs["vector"][env.obs_names.index("goal_distance")] > 0.0


def test_the_near_map_view_codes_the_finer_prior_map():
    """The near map view (40 m at 2 m: 41 x 41 cells) codes the near prior map (the terrain at
    2 m per cell) as the map view codes its own: on the ramp it finds the soil boundary
    (y = 0, 20 m to the left) to within a cell, where the 6 m map view's cells lie 6 m
    apart."""
    env = TrackedTerrainEnv(**{**FAST, "terrain": _ramp(), "near_map_radius_m": 40.0})
    obs, _ = env.reset(seed=0, options={"start": (0.0, -20.0, 0.0), "goal": (30.0, -20.0), "speed": 1.0})
    codes = obs["near_map"]
    assert codes.shape == env.map_shapes["near_map"] == (len(MAP_CHANNELS), 41, 41)
    assert env.near_prior_map.cell_size_m == 2.0
    assert np.array_equal(env.near_prior_map.heights_m, prior_map(env.terrain, 2.0).heights_m)
    offsets, centre = np.arange(-20, 21) * 2.0, 20
    for a in (centre - 7, centre, centre + 9):
        assert codes[0, a, centre] == round((0.1 * offsets[a] / 5.0 + 2.0) * 63.75)
    # the boundary node y = 0 has soil 0 on two of its three rows (y = -1, 0): y <= 0 soil 0
    assert codes[1, centre, centre + 10] == round(255 / 2) and codes[1, centre, centre + 11] == 255
    assert env.observation_space.contains(obs) and set(obs) == {"vector", "map", "near_map"}


def test_the_map_view_turns_with_the_vehicle():
    env = TrackedTerrainEnv(**{**FAST, **VEHICLE_FRAME, "terrain": _ramp(soils=1)})
    opts = {"start": (0.0, 0.0, math.pi / 2), "goal": (0.0, 30.0), "speed": 1.0}
    codes = env.reset(seed=0, options=opts)[0]["map"]
    # heading +y: the terrain rises to the vehicle's right (-left): b below the centre is higher
    assert codes[0, 18, 18 - 3] == round((0.1 * 18.0 / 5.0 + 2.0) * 63.75)
    assert codes[0, 18 + 3, 18] == 128  # ahead is level


def test_the_map_view_in_the_arena_s_frame_is_the_prior_map_and_the_pose_is_in_the_vector():
    """v1's map view (``map_frame`` "arena", 60 m about the arena's middle at 120 / 36 m) is
    the prior map's 37 x 37 nodes coded (rows along +x, columns along +y; heights relative to
    the middle node's), the same every step; the vector holds the pose after the headroom."""
    env = TrackedTerrainEnv(**{**FAST, "near_map_radius_m": 0.0})
    obs, _ = env.reset(seed=5)
    prior, palette = env.prior_map, len(env.terrain.palette)
    assert prior.shape == (37, 37) and env.map_shapes["map"] == (2, 37, 37)
    h = prior.heights_m.T - prior.heights_m[18, 18]
    assert np.array_equal(obs["map"][0], np.round((np.clip(h / 5.0, -2, 2) + 2) * 63.75))
    assert np.array_equal(obs["map"][1], np.round((prior.soil_index.T + 1) * 255.0 / palette))
    names = env.obs_names[13:17]
    assert names == ("pose_x", "pose_y", "heading_cos", "heading_sin")
    first = obs["map"]
    for _ in range(4):
        obs, _, terminated, truncated, _ = env.step(env.manoeuvre_to_action(1.5, 0.1))
        x, y, psi = env.pose
        want = np.float32([(x - 60.0) / 60.0, (y - 60.0) / 60.0, math.cos(psi), math.sin(psi)])
        np.testing.assert_allclose(obs["vector"][13:17], want, rtol=1e-6)
        assert np.array_equal(obs["map"], first)
        if terminated or truncated:
            break


def near_window(env):
    """The near map view's codes in the arena's frame, from the near prior map: its 41 x 41
    nodes about the node nearest the vehicle (rows +x, columns +y), heights relative to the
    near prior's under the vehicle, off the map level (128) and soil 0."""
    prior, (x, y, _) = env.near_prior_map, env.pose
    (x0, y0), cell, palette = prior.origin_m, prior.cell_size_m, len(env.terrain.palette)
    i, j = (int(np.floor((v - v0) / cell + 0.5)) for v, v0 in ((x, x0), (y, y0)))
    pad = 20
    h = np.pad(prior.heights_m.T - float(prior.height(x, y)), pad)
    soil = np.pad(prior.soil_index.T + 1, pad)
    rows, cols = slice(i, i + 2 * pad + 1), slice(j, j + 2 * pad + 1)
    return np.stack(
        (
            np.round((np.clip(h[rows, cols] / 5.0, -2, 2) + 2) * 63.75),
            np.round(soil[rows, cols] * 255.0 / palette),
        )
    )


def test_the_near_map_view_in_the_arena_s_frame_is_the_near_prior_s_nodes_about_the_vehicle():
    """v1's near map view (``map_frame`` "arena") is the near prior map's 41 x 41 nodes about
    the node nearest the vehicle, whatever its heading: it moves with the vehicle, node by
    node, and does not turn."""
    env = TrackedTerrainEnv(**FAST)
    obs, _ = env.reset(seed=7)
    seen = set()
    for _ in range(8):
        assert np.array_equal(obs["near_map"], near_window(env))
        seen.add(obs["near_map"].tobytes())
        obs, _, terminated, truncated, _ = env.step(env.manoeuvre_to_action(1.5, 0.15))
        if terminated or truncated:
            break
    assert len(seen) > 1  # it moved
    # at the map's edge the nodes beyond it are off the map
    obs, _ = env.reset(seed=7, options={"start": (3.0, 60.0, 2.0), "goal": (30.0, 60.0), "speed": 1.0})
    assert np.array_equal(obs["near_map"], near_window(env))
    assert (obs["near_map"][1, :18] == 0).all() and (obs["near_map"][1, 19:] > 0).all()


def test_the_prior_map_is_the_episode_s_and_none_without_a_map_view():
    env = TrackedTerrainEnv(**FAST)
    env.reset(seed=3)
    want = prior_map(env.terrain, env.map_resolution_m)
    assert np.array_equal(env.prior_map.heights_m, want.heights_m)
    assert TrackedTerrainEnv().reset(seed=3) and TrackedTerrainEnv().prior_map is None


@pytest.mark.parametrize("near", [0.0, 10.0])
def test_the_flat_format_is_the_dict_s_vector_then_its_maps_over_255(near):
    d = TrackedTerrainEnv(**{**FAST, "near_map_radius_m": near})
    f = TrackedTerrainEnv(**{**FAST, "observation_format": "flat", "near_map_radius_m": near})
    a, b = d.reset(seed=4)[0], f.reset(seed=4)[0]
    views = ("map", "near_map") if near else ("map",)
    assert np.array_equal(b, np.concatenate((a["vector"], *(a[v].ravel() / np.float32(255) for v in views))))
    assert f.observation_space.shape == (len(f.obs_names),) and b in f.observation_space
    assert a in d.observation_space and set(d.observation_space) == {"vector", *views}
    assert f.obs_names[-1] == f"{views[-1]}_soil_{(10 if near else 36)}_{(10 if near else 36)}"
    action = f.manoeuvre_to_action(1.0, 0.0)
    a, b = d.step(action)[0], f.step(action)[0]
    assert np.array_equal(b, np.concatenate((a["vector"], *(a[v].ravel() / np.float32(255) for v in views))))


def test_a_near_map_view_coarser_than_its_reach_is_refused():
    with pytest.raises(
        ConfigError,
        match=r"near_map_resolution_m \[m\] must be <= "
        r"near_map_radius_m \(4\), got 5",
    ):
        TrackedTerrainEnv(**{**FAST, "near_map_radius_m": 4.0, "near_map_resolution_m": 5.0})


def test_the_headroom_entry_is_the_roll_in_s_then_the_tightest_sub_step_s():
    env = TrackedTerrainEnv(**{**FAST, "observation_format": "flat"})
    obs, _ = env.reset(seed=2)
    k = env.obs_names.index("accel_headroom")
    assert k == 12
    assert obs[k] == np.float32(np.clip(headroom(env._roll_in, env.vehicle.mass_kg) / G, -1, 1))
    env.step(env.manoeuvre_to_action(env.speed_m_s + 1.0, 0.0))
    seg = env.last_segment
    assert seg is not None and len(seg.substeps) >= 1


# ------------------------------------------------------------------ the native vector env


@pytest.mark.parametrize("near", [0.0, 20.0])
def test_the_native_vector_env_matches_single_envs_on_v1_s_keywords(bank, near):
    kwargs = {**FAST, "observation_format": "flat", "max_steps": 15, "near_map_radius_m": near}
    native = gym.make_vec("TrackedTerrain-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    sync = SyncVectorEnv(
        [lambda: gym.make("TrackedTerrain-v0", **kwargs) for _ in range(2)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    reset_alike(native, sync, 3)
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.uniform(-1, 0.3, (2, 2)).astype(np.float32)
        step_alike(native, sync, actions)
    native.close()
    sync.close()


def test_the_native_vector_env_gives_dict_observations_from_the_bank(bank):
    from tracked_env.envs.vector import TrackedTerrainVectorEnv

    envs = TrackedTerrainVectorEnv(3, **{**terrain_v1("easy"), "task_bank": bank, "near_map_radius_m": 20.0})
    obs, _ = envs.reset(seed=1)
    single = banked(bank, near_map_radius_m=20.0)
    for k in range(3):
        want = single.reset(seed=1 + k)[0]
        for key in ("vector", "map", "near_map"):
            assert np.array_equal(obs[key][k], want[key])
    assert obs in envs.observation_space
    for _ in range(10):
        obs, *_ = envs.step(envs.action_space.sample())
        assert obs in envs.observation_space
