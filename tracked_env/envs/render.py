"""Matplotlib rendering of ``TrackedSoftSoilEnv`` (imported only when an env renders).

One frame shows the trajectory (arcs about each segment's turn centre), the vehicle
footprint with both tracks, the goal and its radius, the last segment's turn centre O,
and one bar per track: thrust demand as a signed fraction of that track's F_max, coloured
by the verdict margin (green safe, red failing). The title names the soil.
"""

from __future__ import annotations

import math

import numpy as np

from tracked_env.physics.kinematics import ARRAY, rotate_about, turn_centre

_ARC_STEP_RAD = 0.05  # angular resolution of drawn arcs [rad]


def _margin_colour(margin: float):
    from matplotlib import colormaps
    return colormaps["RdYlGn"](0.5 + 0.5 * max(-1.0, min(1.0, margin)))


def trajectory_points(trajectory, pose) -> np.ndarray:
    """CG path [m] as an (n, 2) array: each segment's arc about its turn centre, then the pose."""
    pts = []
    for x0, y0, _psi0, ox, oy, angle in trajectory:
        n = max(2, int(abs(angle) / _ARC_STEP_RAD) + 2)
        if angle == 0.0:
            pts.append((x0, y0))
            continue
        pts.extend(zip(*rotate_about(x0, y0, ox, oy, np.linspace(0.0, angle, n)[:-1], ARRAY)))
    pts.append(pose[:2])
    return np.asarray(pts, dtype=float)


class EnvRenderer:
    """Draws an env's state on a matplotlib figure; ``draw(env)`` returns an RGB frame."""

    def __init__(self, human: bool = False, size_in=(6.4, 6.4), dpi: int = 100):
        self.human = human
        if human:
            import matplotlib.pyplot as plt
            plt.ion()
            self.fig = plt.figure(figsize=size_in, dpi=dpi)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
            self.fig = Figure(figsize=size_in, dpi=dpi)
            FigureCanvasAgg(self.fig)
        grid = self.fig.add_gridspec(1, 2, width_ratios=(5, 1), wspace=0.25,
                                     left=0.09, right=0.9, bottom=0.08, top=0.9)
        self.ax = self.fig.add_subplot(grid[0])
        self.bars = self.fig.add_subplot(grid[1])

    def draw(self, env) -> np.ndarray:
        """Draw ``env``'s state; returns the frame as an (h, w, 3) uint8 array."""
        self.ax.cla()
        self.bars.cla()
        verdict = env.last_verdict
        margin = -1.0 if verdict is not None and not verdict["traversable"] else (
            verdict["margin"] if verdict is not None else 1.0)
        path = trajectory_points(env.trajectory, env.pose)
        self._scene(env, path)
        self._footprint(env)
        self._turn_centre(env)
        self._axes(env, path)
        self._thrust_bars(env, margin)
        self.fig.suptitle(f"TrackedSoftSoil-v0: {env.vehicle.name} on {env.soil_name}", fontsize=10)
        self.fig.canvas.draw()
        if self.human:
            import matplotlib.pyplot as plt
            plt.pause(1.0 / env.metadata["render_fps"])
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _scene(self, env, path) -> None:
        """The CG path, the start and the goal with its radius."""
        from matplotlib.patches import Circle
        ax = self.ax
        gx, gy = env.goal
        ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=1.2, label="CG path")
        ax.plot(0.0, 0.0, "o", color="grey", ms=4)
        ax.add_patch(Circle((gx, gy), env.goal_radius_m, fc="gold", ec="darkgoldenrod", alpha=0.5))
        ax.plot(gx, gy, "*", color="darkgoldenrod", ms=12, label="goal")

    def _footprint(self, env) -> None:
        """Two tracks (length l, width b) at +-B/2 about the hull centre line, and the heading."""
        from matplotlib.patches import Polygon
        x, y, psi = env.pose
        veh = env.vehicle
        c, s = math.cos(psi), math.sin(psi)
        half_l, half_b = veh.track_length_m / 2, veh.track_width_m / 2
        cy, cx = veh.cg_offset_longitudinal_m, veh.cg_offset_lateral_m
        for side in (1.0, -1.0):
            lat = side * veh.tread_m / 2 - cx
            corners = [(-half_l - cy, lat - half_b), (half_l - cy, lat - half_b),
                       (half_l - cy, lat + half_b), (-half_l - cy, lat + half_b)]
            xy = [(x + c * u - s * v, y + s * u + c * v) for u, v in corners]
            self.ax.add_patch(Polygon(xy, closed=True, fc="dimgrey", ec="black", lw=0.8))
        self.ax.annotate("", xy=(x + c * half_l * 1.6, y + s * half_l * 1.6), xytext=(x, y),
                         arrowprops=dict(arrowstyle="->", color="black"))

    def _turn_centre(self, env) -> None:
        """The last segment's turn centre O (fixed in the vehicle frame in a steady turn)."""
        x, y, psi = env.pose
        verdict = env.last_verdict
        kappa = env.last_manoeuvre[1]
        if verdict is not None and verdict["traversable"] and abs(kappa) > env.straight_curvature_1_m:
            ox, oy = turn_centre(x, y, psi, 1.0 / abs(kappa), verdict["turn_centre_shift_m"],
                                 1.0 if kappa > 0 else -1.0)
            self.ax.plot([x, ox], [y, oy], ":", color="tab:red", lw=0.8)
            self.ax.plot(ox, oy, "x", color="tab:red", ms=8, label="turn centre O")

    def _axes(self, env, path) -> None:
        """Limits around the path and the goal, axes, legend and the step's title."""
        ax = self.ax
        pts = np.vstack([path, [env.goal]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = max(float((hi - lo).max()), 4 * env.vehicle.track_length_m) * 0.6 + 5
        centre = (lo + hi) / 2
        ax.set_xlim(centre[0] - span, centre[0] + span)
        ax.set_ylim(centre[1] - span, centre[1] + span)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="upper left", fontsize=7)
        verdict = env.last_verdict
        status = ""
        if verdict is not None:
            status = "  traversable" if verdict["traversable"] else f"  {verdict['reason']}"
        speed, kappa = env.last_manoeuvre
        ax.set_title(f"soil: {env.soil_name}   step {env.steps}   V {speed:.2f} m/s   "
                     f"kappa {kappa:+.3f} 1/m{status}", fontsize=8)

    def _thrust_bars(self, env, margin: float) -> None:
        """Thrust demand / F_max per track, coloured by the verdict margin."""
        bars = self.bars
        track = env.track_measurements
        colour = _margin_colour(margin)
        bars.bar([0, 1], [track.thrust_fraction_left, track.thrust_fraction_right],
                 color=[colour, colour], edgecolor="black")
        for level in (1.0, -1.0):
            bars.axhline(level, color="black", ls="--", lw=0.8)
        bars.axhline(0.0, color="grey", lw=0.5)
        bars.set_xticks([0, 1], ["left", "right"])
        bars.set_ylim(-1.3, 1.3)
        bars.yaxis.tick_right()
        bars.yaxis.set_label_position("right")
        bars.set_ylabel("thrust demand / F_max [-]")
        bars.set_title(f"margin {margin:+.2f}", fontsize=8)

    def close(self) -> None:
        if self.human:
            import matplotlib.pyplot as plt
            plt.close(self.fig)
        self.fig = None
