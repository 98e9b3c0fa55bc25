"""TrackedTerrain-v0's rendering: the map frame, the planned path, human mode, the hillshade,
and ``tracked-env rollout --env TrackedTerrain-v0``."""

import warnings

import numpy as np
import pytest
from terrainkit import SAND, SOFT, flat_terrain, make_terrain_env


def test_rgb_array_frame_shows_map_path_and_plan():
    env = make_terrain_env(render_mode="rgb_array")
    env.reset(seed=1)
    first = env.render()
    env.step(env.manoeuvre_to_action(1.0, 0.0))
    moved = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert moved.shape == first.shape and not np.array_equal(moved, first)
    assert len(np.unique(moved.reshape(-1, 3), axis=0)) > 200  # a shaded map, not flat colours
    assert len(env.trajectory) == len(env.last_segment.substeps)
    env.planned_path = np.array([env.pose[:2], env.goal])
    planned = env.render()
    assert not np.array_equal(planned, moved)
    env.close()


def test_trajectory_holds_every_substep():
    env = make_terrain_env(render_mode="rgb_array", terrain=flat_terrain())
    env.reset(seed=0, options={"start": (0.0, 0.0, 0.0), "goal": (45.0, 0.0)})
    counts = []
    for _ in range(2):
        env.step(env.manoeuvre_to_action(2.0, 0.1))
        counts.append(len(env.last_segment.substeps))
    assert len(env.trajectory) == sum(counts) and counts[1] > 1
    sub = env.last_segment.substeps[-1]
    assert env.trajectory[-1] == (*sub.pose, *sub.centre, sub.angle_rad)


def test_hillshade_colours_by_soil():
    from matplotlib.colors import to_rgb

    from tracked_env.envs.render import SOIL_COLOURS, hillshade

    grid = np.zeros((21, 21), dtype=int)
    grid[:, 10:] = 1
    image = hillshade(flat_terrain(grid, palette=(SAND, SOFT), size=21))
    assert image.shape == (21, 21, 3)
    # level ground: one shade per soil, the soils told apart by their colours
    assert np.all(image[:, :10] == image[0, 0]) and np.all(image[:, 11:] == image[0, 20])
    left, right = to_rgb(SOIL_COLOURS[0]), to_rgb(SOIL_COLOURS[1])
    assert np.sign(image[0, 0] - image[0, 20]).tolist() == np.sign(np.subtract(left, right)).tolist()
    # light from the north-west: the ridge's west-facing flank is brighter than its east one
    xs = np.arange(21.0)
    ridge = np.tile(-np.abs(xs - 10.0), (21, 1))  # crest along x = 10
    shaded = hillshade(flat_terrain(np.zeros((21, 21), int), heights=ridge, size=21))
    assert shaded[10, 5].sum() > shaded[10, 15].sum()


def test_human_mode_renders_on_step():
    env = make_terrain_env(render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Agg: "cannot show the figure"
        env.reset(seed=0)
        assert env.step(env.manoeuvre_to_action(1.0, 0.0))[0] is not None
        assert env.render() is None
    env.close()


def test_rollout_command_on_the_terrain_env(tmp_path):
    from PIL import Image

    from tracked_env.cli import main

    out = tmp_path / "t.gif"
    assert (
        main(
            ["rollout", "--env", "TrackedTerrain-v0", "--policy", "random", "--seed", "2", "--out", str(out)]
        )
        == 0
    )
    assert Image.open(out).n_frames >= 2
    assert (
        main(
            [
                "rollout",
                "--env",
                "TrackedTerrain-v0",
                "--policy",
                "no-such-policy",
                "--out",
                str(tmp_path / "x.png"),
            ]
        )
        == 2
    )
    assert (
        main(
            [
                "rollout",
                "--env",
                "TrackedTerrain-v0",
                "--soil",
                "kar-dry-sand",
                "--out",
                str(tmp_path / "x.png"),
            ]
        )
        == 2
    )


@pytest.mark.slow  # 22 s: a planner episode rendered frame by frame
def test_rollout_gif_of_the_planner(tmp_path, capsys):
    """tracked-env rollout --env TrackedTerrain-v0 --policy planner --out x.gif (Agg): a
    frame after the reset and after every step, the planner's run reported."""
    from PIL import Image

    from tracked_env.cli import main

    out = tmp_path / "x.gif"
    assert (
        main(
            ["rollout", "--env", "TrackedTerrain-v0", "--policy", "planner", "--seed", "4", "--out", str(out)]
        )
        == 0
    )
    report = capsys.readouterr().out
    steps = int(report.split(" after ")[1].split(" steps")[0])
    gif = Image.open(out)
    assert gif.size == (720, 720) and gif.n_frames == steps + 1
    assert "planner on TrackedTerrain-v0" in report
