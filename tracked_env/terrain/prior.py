"""Prior maps: what a vehicle knows of a terrain before it drives it (docs/terrain.md, "Prior
maps").

A real vehicle drives with a coarse map made beforehand (aerial or orbital elevation, a
terrain-class map) besides its own sensors. ``prior_map`` makes that map from a
``Terrain``: a coarser ``Terrain`` over the same extent whose node heights are the means of
the fine heights over a ``cell_m`` x ``cell_m`` square about each node and whose soil is the
square's most common palette soil (a class map). ``perceived_terrain`` is what a vehicle at
(x, y) knows: the prior map everywhere, the true terrain within its perception radius
(blended into the prior over the last ``blend_m``, so that the seam adds no false slope).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from tracked_env.physics.params import check_range
from tracked_env.terrain.surface import MAX_CELL_SIZE_M, Terrain

__all__ = ["prior_map", "prior_on_grid", "perceived_terrain"]


def prior_map(terrain: Terrain, cell_m: float) -> Terrain:
    """The coarse prior map of ``terrain`` at ``cell_m`` [m] per cell (in [the terrain's cell,
    1e4)): nodes every ``cell_m`` from the terrain's origin, as many as cover its extent,
    heights the mean of the terrain's node heights within the ``cell_m`` square about each
    node (the nodes within cell_m / 2 of it in x and in y, those on the square's edge
    included; the terrain's edge values repeated beyond it; a coarse node between fine
    nodes takes the bilinear blend of the means about them), soil the square's most common
    palette index (the lower index on a tie), palette the terrain's."""
    cell = terrain.cell_size_m
    cell_m = check_range("cell_m", cell_m, "m", 0.0, MAX_CELL_SIZE_M)
    if cell_m < cell:
        raise ValueError(
            f"cell_m [m] must be at least the terrain's cell_size_m ({cell:g} m), got {cell_m:g}"
        )
    x_min, x_max, y_min, y_max = terrain.extent_m
    nx = max(int(math.ceil((x_max - x_min) / cell_m - 1e-9)) + 1, 2)
    ny = max(int(math.ceil((y_max - y_min) / cell_m - 1e-9)) + 1, 2)
    # the nodes within the square: an odd window, centred on its node (an even one, as
    # uniform_filter takes it, reaches one node further on the low side: half a cell off)
    size = 2 * int(math.floor(cell_m / (2.0 * cell) + 1e-9)) + 1
    # coarse node (j, i) at fine fractional index (j, i) * cell_m / cell
    jj, ii = np.meshgrid(np.arange(ny) * (cell_m / cell), np.arange(nx) * (cell_m / cell), indexing="ij")
    jj = np.minimum(jj, terrain.shape[0] - 1)
    ii = np.minimum(ii, terrain.shape[1] - 1)
    mean = ndimage.uniform_filter(terrain.heights_m, size=size, mode="nearest")
    heights = ndimage.map_coordinates(mean, [jj, ii], order=1, mode="nearest")
    nearest = (np.rint(jj).astype(int), np.rint(ii).astype(int))
    counts = np.stack(
        [
            ndimage.uniform_filter((terrain.soil_index == p).astype(float), size=size, mode="nearest")[
                nearest
            ]
            for p in range(len(terrain.palette))
        ]
    )
    soil = np.argmax(
        counts + 1e-9 * (len(terrain.palette) - np.arange(len(terrain.palette)))[:, None, None], axis=0
    )
    return Terrain(heights, soil, terrain.palette, cell_m, terrain.origin_m)


def prior_on_grid(terrain: Terrain, prior: Terrain) -> Terrain:
    """``prior`` resampled on ``terrain``'s grid (heights bilinear, soil of the nearest prior
    node; nodes beyond the prior's extent take its edge): the base of ``perceived_terrain``,
    made once per episode. ``prior`` must have the terrain's palette (its soil indices are
    the terrain's: ``prior_map``)."""
    if prior.palette != terrain.palette:
        raise ValueError(
            "prior must have the terrain's palette (make it with prior_map), got "
            f"{len(prior.palette)} soil(s) {[s.name for s in prior.palette]}"
        )
    x0, y0 = terrain.origin_m
    ny, nx = terrain.shape
    gx, gy = np.meshgrid(x0 + np.arange(nx) * terrain.cell_size_m, y0 + np.arange(ny) * terrain.cell_size_m)
    px_min, px_max, py_min, py_max = prior.extent_m
    gx, gy = np.clip(gx, px_min, px_max), np.clip(gy, py_min, py_max)
    return Terrain(
        prior.height(gx, gy), prior.soil_at(gx, gy), terrain.palette, terrain.cell_size_m, terrain.origin_m
    )


def perceived_terrain(
    terrain: Terrain, base: Terrain, x: float, y: float, radius_m: float, blend_m: float = 2.0
) -> Terrain:
    """What a vehicle at (x, y) [m] knows, on ``terrain``'s grid: at the nodes within
    ``radius_m`` [m] of (x, y) the true heights and soils, beyond it ``base``'s (the prior
    map on the terrain's grid: ``prior_on_grid``); the heights blend linearly from the true
    ones to the prior's over the last ``blend_m`` [m] inside the radius (radius_m > 0,
    blend_m in [0, radius_m])."""
    radius_m = check_range("radius_m", radius_m, "m", 0.0, MAX_CELL_SIZE_M)
    if not 0.0 <= blend_m <= radius_m:
        raise ValueError(f"blend_m [m] must be in [0, radius_m = {radius_m:g}], got {blend_m!r}")
    grid = (terrain.shape, terrain.cell_size_m, terrain.origin_m)
    if (base.shape, base.cell_size_m, base.origin_m) != grid or base.palette != terrain.palette:
        raise ValueError(
            f"base must lie on the terrain's grid (shape, cell_size_m [m], origin_m "
            f"[m]) = {grid} with its palette, got {base.shape}, {base.cell_size_m:g}, "
            f"{base.origin_m} (make it with prior_on_grid)"
        )
    x0, y0 = terrain.origin_m
    cell = terrain.cell_size_m
    ny, nx = terrain.shape
    # only the nodes of the disk's bounding box change
    i0 = max(int(math.floor((x - radius_m - x0) / cell)), 0)
    i1 = min(int(math.ceil((x + radius_m - x0) / cell)) + 1, nx)
    j0 = max(int(math.floor((y - radius_m - y0) / cell)), 0)
    j1 = min(int(math.ceil((y + radius_m - y0) / cell)) + 1, ny)
    heights, soil = base.heights_m.copy(), base.soil_index.copy()
    if i0 < i1 and j0 < j1:
        gx, gy = np.meshgrid(x0 + np.arange(i0, i1) * cell, y0 + np.arange(j0, j1) * cell)
        r = np.hypot(gx - x, gy - y)
        seen = r <= radius_m
        w = np.clip((radius_m - r) / blend_m, 0.0, 1.0) if blend_m > 0.0 else seen * 1.0
        box = (slice(j0, j1), slice(i0, i1))
        heights[box] = np.where(seen, w * terrain.heights_m[box] + (1.0 - w) * heights[box], heights[box])
        soil[box] = np.where(seen, terrain.soil_index[box], soil[box])
    return Terrain(heights, soil, terrain.palette, cell, terrain.origin_m)
