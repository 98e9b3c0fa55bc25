"""Design studies on the steady-state turn solver: go/no-go grids, parameter sweeps, plots.

Pure functions over :func:`tracked_env.solve_turns` (SI units throughout), by concern:

- :mod:`~tracked_env.design.gonogo`: :func:`grid_axes` and :func:`solve_grid`, the
  go/no-go grid over speed V [m/s] x turning radius R [m] (a
  :class:`~tracked_env.TurnBatch` of shape (n_speed, n_radius), masked where a failed
  verdict has no value); :func:`write_grid_csv` (one CSV row per grid point) and
  :func:`plot_gonogo_map` (the ``tracked-env map`` plot, ``CATEGORY_COLOURS``);
- :mod:`~tracked_env.design.sweeps`: :func:`parameter_sweep`, one vehicle parameter
  varied at a time (paper Fig 12);
- :mod:`~tracked_env.design.figures`: the paper's figures (docs/model.md §8) as PNGs,
  :data:`FIGURES` (``figure_2`` ... ``figure_12``);
- :mod:`~tracked_env.design.plotting`: the drawing helpers they share.

Plots are drawn on a bare ``matplotlib.figure.Figure`` (Agg canvas, no pyplot),
so nothing here touches the caller's matplotlib backend or global state.
matplotlib is imported inside the plotting functions only.
"""

from tracked_env.design.figures import (FIG8_SPEEDS, FIG12_SPEED, FIG12_SWEEPS, FIGURE_RADII,
                                        FIGURES, KAR_MU_T, PAPER_SPEEDS, figure_2, figure_6,
                                        figure_7, figure_8, figure_12)
from tracked_env.design.gonogo import (CATEGORIES, CATEGORY_COLOURS, CSV_COLUMNS, FROUDE_MAX,
                                       category_codes, grid_axes, max_utilisation,
                                       plot_gonogo_map, solve_grid, write_grid_csv)
from tracked_env.design.sweeps import parameter_sweep

__all__ = [
    "CATEGORIES", "CATEGORY_COLOURS", "CSV_COLUMNS", "FROUDE_MAX", "category_codes", "grid_axes",
    "max_utilisation", "plot_gonogo_map", "solve_grid", "write_grid_csv", "parameter_sweep",
    "FIG8_SPEEDS", "FIG12_SPEED", "FIG12_SWEEPS", "FIGURE_RADII", "FIGURES", "KAR_MU_T",
    "PAPER_SPEEDS", "figure_2", "figure_6", "figure_7", "figure_8", "figure_12",
]
