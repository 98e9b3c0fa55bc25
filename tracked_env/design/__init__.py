"""Design studies on the steady-state turn solver: go/no-go grids, parameter sweeps, plots.

Pure functions over :func:`tracked_env.solve_turns` (SI units throughout), by concern:

- :mod:`~tracked_env.design.gonogo`: :func:`grid_axes` and :func:`solve_grid`, the
  go/no-go grid over speed V [m/s] x turning radius R [m] (a
  :class:`~tracked_env.TurnBatch` of shape (n_speed, n_radius), masked where a failed
  verdict has no value); :func:`write_grid_csv` (one CSV row per grid point) and
  :func:`plot_gonogo_map` (the ``tracked-env map`` plot, ``CATEGORY_COLOURS``); the slope
  map over grade x side slope [rad] at one speed and radius, :func:`slope_axes`,
  :func:`solve_slope_grid` and :func:`plot_slope_map` (``tracked-env map --kind slope``);
- :mod:`~tracked_env.design.limits`: :func:`slope_limits`, the straight-running grade,
  side-slope, acceleration and braking limits (docs/model.md §9, ``tracked-env limits``);
- :mod:`~tracked_env.design.uncertainty`: :func:`go_probability`, P(go) over speed x
  radius under soil uncertainty, its CSV and contour plot (``tracked-env map --uncertainty``);
- :mod:`~tracked_env.design.soil_fit`: the figures and report.md of a soil fitted to measured
  tests (:func:`tracked_env.fit_soil`, ``tracked-env fit-soil``, docs/soil_fitting.md);
- :mod:`~tracked_env.design.sweeps`: :func:`parameter_sweep`, one vehicle parameter
  varied at a time (paper Fig 12);
- :mod:`~tracked_env.design.figures`: the paper's figures (docs/model.md §8) as PNGs,
  :data:`FIGURES` (``figure_2`` ... ``figure_12``, and ``figure_slope_limits`` across the
  catalogue soils);
- :mod:`~tracked_env.design.plotting`: the drawing helpers they share.

Plots are drawn on a bare ``matplotlib.figure.Figure`` (Agg canvas, no pyplot),
so nothing here touches the caller's matplotlib backend or global state.
matplotlib is imported inside the plotting functions only.
"""

from tracked_env.design.figures import (
    FIG8_SPEEDS,
    FIG12_SPEED,
    FIG12_SWEEPS,
    FIGURE_RADII,
    FIGURES,
    KAR_MU_T,
    PAPER_SPEEDS,
    figure_2,
    figure_6,
    figure_7,
    figure_8,
    figure_12,
    figure_slope_limits,
)
from tracked_env.design.gonogo import (
    CATEGORIES,
    CATEGORY_COLOURS,
    CSV_COLUMNS,
    FROUDE_MAX,
    SLOPE_CSV_COLUMNS,
    SLOPE_CSV_INPUTS,
    category_codes,
    grid_axes,
    max_utilisation,
    plot_gonogo_map,
    plot_slope_map,
    slope_axes,
    solve_grid,
    solve_slope_grid,
    write_grid_csv,
)
from tracked_env.design.limits import SlopeLimits, slope_limits
from tracked_env.design.sweeps import parameter_sweep
from tracked_env.design.uncertainty import (
    GoProbability,
    go_probability,
    plot_go_probability,
    write_probability_csv,
)

__all__ = [
    "CATEGORIES",
    "CATEGORY_COLOURS",
    "CSV_COLUMNS",
    "FROUDE_MAX",
    "category_codes",
    "grid_axes",
    "max_utilisation",
    "plot_gonogo_map",
    "solve_grid",
    "write_grid_csv",
    "parameter_sweep",
    "SLOPE_CSV_COLUMNS",
    "SLOPE_CSV_INPUTS",
    "slope_axes",
    "solve_slope_grid",
    "plot_slope_map",
    "SlopeLimits",
    "slope_limits",
    "GoProbability",
    "go_probability",
    "plot_go_probability",
    "write_probability_csv",
    "figure_slope_limits",
    "FIG8_SPEEDS",
    "FIG12_SPEED",
    "FIG12_SWEEPS",
    "FIGURE_RADII",
    "FIGURES",
    "KAR_MU_T",
    "PAPER_SPEEDS",
    "figure_2",
    "figure_6",
    "figure_7",
    "figure_8",
    "figure_12",
]
