"""Shared drawing helpers of the design plots (go/no-go map, the paper's figures).

Plots are drawn on a bare ``matplotlib.figure.Figure`` (Agg canvas, no pyplot), so
nothing here touches the caller's matplotlib backend or global state. matplotlib is
imported inside the functions only.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.solver import REASONS


def new_figure(width: float, height: float):
    """A bare Figure of ``width`` x ``height`` inches with constrained layout."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def add_caption(fig, text: str) -> None:
    """A caption under the axes, wrapped to the figure width (constrained layout makes room)."""
    width = int(fig.get_figwidth() * 15.5)  # characters of 8 pt text per line
    pieces = text.split("$")  # odd pieces are mathtext: never break a line inside them
    glued = "$".join(p.replace(" ", "\0") if k % 2 else p for k, p in enumerate(pieces))
    lines = [line.replace("\0", " ") for line in textwrap.wrap(glued, width)]
    fig.supxlabel("\n".join(lines), fontsize=8, ha="left", x=0.01, color="0.25")


def finish(fig, path, title: str, caption: str) -> Path:
    """Title (11 pt) and caption on ``fig``, then the PNG at ``path``."""
    fig.suptitle(title, fontsize=11)
    add_caption(fig, caption)
    return save(fig, path)


def describe(vehicle: Vehicle, soil: Soil, mu_r: float) -> str:
    """One line of the vehicle's and soil's parameters (mathtext)."""
    weight = f"{vehicle.weight_n / 1e3:.4g} kN" if vehicle.weight_n >= 1e3 else f"{vehicle.weight_n:.4g} N"
    return (
        f"$W$ = {weight}, $h$ = {vehicle.cg_height_m:g} m, "
        f"$B$ = {vehicle.tread_m:g} m, $l$ = {vehicle.track_length_m:g} m, "
        f"$b$ = {vehicle.track_width_m:g} m;  $c$ = {soil.cohesion_pa / 1e3:g} kPa, "
        f"$\\varphi$ = {soil.friction_angle_deg:g}°, "
        f"$K$ = {soil.shear_deformation_modulus_m * 1e3:.3g} mm, $\\mu_r$ = {mu_r:.3g}"
    )


def reason_words(reasons) -> str:
    """The distinct failure reasons among ``reasons`` (None = traversable) in words, in
    the order of ``REASONS``: e.g. "lateral skid or inner track skid"; "" when none failed."""
    present = set(np.ravel(reasons).tolist())
    words = [r.replace("_", " ") for r in REASONS if r in present]
    return " or ".join([", ".join(words[:-1]), words[-1]] if len(words) > 2 else words)


def cell_edges(centres: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around grid centres (geometric midpoints on a log axis)."""
    c = np.log(centres) if log else centres
    mid = 0.5 * (c[1:] + c[:-1])
    e = np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])
    return np.exp(e) if log else e


def save(fig, path) -> Path:
    """Write ``fig`` as a PNG at ``path`` (parent folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
