"""Matplotlib rendering of both envs (imported only when an env renders).

``EnvRenderer`` draws ``TrackedSoftSoilEnv``; ``TerrainRenderer`` draws
``TrackedTerrainEnv`` on its map: a hillshade of the heights tinted by the soil colours,
the start, the goal and the waypoints, the trajectory, the policy's ``planned_path`` and
the same footprint and thrust bars.

One ``EnvRenderer`` frame shows the trajectory (arcs about each segment's turn centre), the vehicle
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


def env_name(env) -> str:
    """The env's registered id (``gymnasium.make`` sets its spec), else its class name."""
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(env).__name__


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
        grid = self.fig.add_gridspec(
            1, 2, width_ratios=(5, 1), wspace=0.25, left=0.09, right=0.9, bottom=0.08, top=0.9
        )
        self.ax = self.fig.add_subplot(grid[0])
        self.bars = self.fig.add_subplot(grid[1])

    def draw(self, env) -> np.ndarray:
        """Draw ``env``'s state; returns the frame as an (h, w, 3) uint8 array."""
        self.ax.cla()
        self.bars.cla()
        verdict = env.last_verdict
        margin = (
            -1.0
            if verdict is not None and not verdict["traversable"]
            else (verdict["margin"] if verdict is not None else 1.0)
        )
        path = trajectory_points(env.trajectory, env.pose)
        self._scene(env, path)
        self._footprint(env)
        self._turn_centre(env)
        self._axes(env, path)
        self._thrust_bars(env, margin)
        self.fig.suptitle(self._title(env), fontsize=10)
        self.fig.canvas.draw()
        if self.human:
            import matplotlib.pyplot as plt

            plt.pause(1.0 / env.metadata["render_fps"])
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _title(self, env) -> str:
        return f"{env_name(env)}: {env.vehicle.name} on {env.soil_name}"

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
            corners = [
                (-half_l - cy, lat - half_b),
                (half_l - cy, lat - half_b),
                (half_l - cy, lat + half_b),
                (-half_l - cy, lat + half_b),
            ]
            xy = [(x + c * u - s * v, y + s * u + c * v) for u, v in corners]
            self.ax.add_patch(Polygon(xy, closed=True, fc="dimgrey", ec="black", lw=0.8))
        self.ax.annotate(
            "",
            xy=(x + c * half_l * 1.6, y + s * half_l * 1.6),
            xytext=(x, y),
            arrowprops=dict(arrowstyle="->", color="black"),
        )

    def _turn_centre(self, env) -> None:
        """The last segment's turn centre O (fixed in the vehicle frame in a steady turn)."""
        x, y, psi = env.pose
        verdict = env.last_verdict
        kappa = env.last_manoeuvre[1]
        if verdict is not None and verdict["traversable"] and abs(kappa) > env.straight_curvature_1_m:
            ox, oy = turn_centre(
                x, y, psi, 1.0 / abs(kappa), verdict["turn_centre_shift_m"], 1.0 if kappa > 0 else -1.0
            )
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
        ax.set_title(
            f"soil: {env.soil_name}   step {env.steps}   V {speed:.2f} m/s   kappa {kappa:+.3f} 1/m{status}",
            fontsize=8,
        )

    def _thrust_bars(self, env, margin: float) -> None:
        """Thrust demand / F_max per track, coloured by the verdict margin."""
        bars = self.bars
        track = env.track_measurements
        colour = _margin_colour(margin)
        bars.bar(
            [0, 1],
            [track.thrust_fraction_left, track.thrust_fraction_right],
            color=[colour, colour],
            edgecolor="black",
        )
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


SOIL_COLOURS = (
    "#d9c27a",
    "#a0785a",
    "#8fa8c8",
    "#6b8e5a",
    "#c98f8f",
    "#9d8fc9",
    "#c9c98f",
    "#7ac9c2",
    "#c97ab5",
    "#b0b0b0",
)
"""Map colour of palette soil k (cycled when the palette is longer)."""


def hillshade(terrain) -> np.ndarray:
    """An (ny, nx, 3) float RGB image of ``terrain``: the soil colours shaded by the heights
    (matplotlib's ``LightSource``, light from the north-west at 45 deg, row 0 = smallest y)."""
    from matplotlib.colors import LightSource, to_rgb

    colours = np.array([to_rgb(SOIL_COLOURS[k % len(SOIL_COLOURS)]) for k in range(len(terrain.palette))])
    rgb = colours[terrain.soil_index]
    # LightSource takes row 0 as the top (north): flip to shade, flip back
    shaded = LightSource(azdeg=315, altdeg=45).shade_rgb(
        rgb[::-1],
        terrain.heights_m[::-1],
        blend_mode="soft",
        vert_exag=2.0,
        dx=terrain.cell_size_m,
        dy=terrain.cell_size_m,
    )
    return shaded[::-1]


class TerrainRenderer(EnvRenderer):
    """Draws a ``TrackedTerrainEnv`` on its map (``draw(env)`` returns an RGB frame)."""

    def __init__(self, human: bool = False, size_in=(7.2, 7.2), dpi: int = 100):
        super().__init__(human, size_in, dpi)
        self.fig.subplots_adjust(bottom=0.2)  # room for the legend under the map
        self._shaded = (None, None)  # (terrain, its hillshade): shaded once per terrain

    def _title(self, env) -> str:
        c = env.contact
        return (
            f"{env_name(env)}: {env.vehicle.name} on {env.soil_name}, grade "
            f"{math.degrees(c.grade_rad):+.1f} deg, side slope {math.degrees(c.side_slope_rad):+.1f} deg"
        )

    def _scene(self, env, path) -> None:
        """The shaded map with its soil legend, the start, the targets, the planned path and
        the CG path."""
        from matplotlib.patches import Circle, Patch

        ax, terrain = self.ax, env.terrain
        if self._shaded[0] is not terrain:
            self._shaded = (terrain, hillshade(terrain))
        x_min, x_max, y_min, y_max = terrain.extent_m
        half = terrain.cell_size_m / 2
        ax.imshow(
            self._shaded[1],
            origin="lower",
            interpolation="bilinear",
            extent=(x_min - half, x_max + half, y_min - half, y_max + half),
        )
        handles = [
            Patch(fc=SOIL_COLOURS[k % len(SOIL_COLOURS)], ec="black", lw=0.5, label=s.name)
            for k, s in enumerate(terrain.palette)
        ]
        targets = [env.goal, *env.waypoints]
        for k, (tx, ty) in enumerate(targets):
            last = k == len(targets) - 1
            ax.add_patch(
                Circle(
                    (tx, ty), env.goal_radius_m, fc="gold" if last else "white", ec="darkgoldenrod", alpha=0.6
                )
            )
        gx, gy = targets[-1]
        handles.append(ax.plot(gx, gy, "*", color="darkgoldenrod", ms=12, label="goal")[0])
        if len(targets) > 1:
            wx, wy = zip(*targets[:-1])
            handles.append(
                ax.plot(wx, wy, "o", color="white", mec="darkgoldenrod", ms=5, label="waypoints")[0]
            )
        ax.plot(env.start[0], env.start[1], "o", color="black", ms=4)
        if env.planned_path is not None and len(env.planned_path):
            plan = np.asarray(env.planned_path, dtype=float)
            handles.append(
                ax.plot(plan[:, 0], plan[:, 1], "--", color="magenta", lw=1.4, label="planned path")[0]
            )
        handles.append(ax.plot(path[:, 0], path[:, 1], "-", color="tab:blue", lw=1.4, label="CG path")[0])
        self._handles = handles

    def _axes(self, env, path) -> None:
        """The whole map, axes, legend and the step's title."""
        ax = self.ax
        x_min, x_max, y_min, y_max = env.terrain.extent_m
        ax.set_xlim(x_min, x_max)
        ax.set_ylim(y_min, y_max)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(
            handles=self._handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.09),
            ncol=3,
            fontsize=7,
            frameon=False,
        )
        verdict = env.last_verdict
        status = "  traversable" if verdict["traversable"] else f"  {verdict['reason']}"
        speed, kappa = env.last_manoeuvre
        ax.set_title(f"step {env.steps}   V {speed:.2f} m/s   kappa {kappa:+.3f} 1/m{status}", fontsize=8)
