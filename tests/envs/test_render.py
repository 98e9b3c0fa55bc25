"""Rendering: rgb_array frames, human mode, RecordVideo, the rollout command."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from envkit import ENV_ID, act, forced, make

# ------------------------------------------------------------------ rendering


def test_rgb_array_frames_show_the_scene():
    env = make(render_mode="rgb_array")
    forced(env, goal=(-30.0, 10.0))
    blank = env.render()
    for _ in range(3):
        env.step(act(env, 2.0, 0.15))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape == blank.shape and not np.array_equal(frame, blank)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20  # drawn, not a flat image
    env.close()


def test_human_mode_renders_on_step():
    env = make(render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Agg: "cannot show the figure"
        forced(env)
        assert env.step(act(env, 2.0, 0.0))[0] is not None
        assert env.render() is None
    env.close()


def test_record_video(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make(ENV_ID, render_mode="rgb_array"),
        str(tmp_path / "videos"),
        episode_trigger=lambda ep: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_rollout_command_writes_png_and_gif(tmp_path):
    from tracked_env.cli import main

    assert main(["rollout", "--policy", "oracle", "--seed", "3", "--out", str(tmp_path / "r.gif")]) == 0
    assert main(["rollout", "--policy", "naive", "--out", str(tmp_path / "r.png")]) == 0
    from PIL import Image

    gif = Image.open(tmp_path / "r.gif")
    assert gif.n_frames > 2
    assert Image.open(tmp_path / "r.png").size[0] > 100
    assert main(["rollout", "--out", str(tmp_path / "r.jpg")]) == 2


def test_trajectory_points_follow_each_segments_arc_about_its_turn_centre():
    from tracked_env.envs.render import trajectory_points

    env = make(render_mode="rgb_array")
    forced(env, goal=(-30.0, 10.0))
    env.step(act(env, 2.0, 0.0))
    env.step(act(env, 2.0, 0.15))
    (x0, y0, _, sx, sy, a0), (x1, y1, _, ox, oy, angle) = env.trajectory
    assert (sx, sy, a0) == (x0, y0, 0.0) and (x1, y1) == pytest.approx((2.0, 0.0))
    pts = trajectory_points(env.trajectory, env.pose)
    assert tuple(pts[0]) == (0.0, 0.0) and tuple(pts[-1]) == env.pose[:2]
    radius = 1 / env.last_manoeuvre[1]
    on_arc = np.hypot(pts[1:, 0] - ox, pts[1:, 1] - oy)
    assert len(on_arc) > 5 and np.allclose(on_arc, radius, rtol=1e-12)
    env.close()
