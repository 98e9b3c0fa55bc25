"""``tracked-env map``: go/no-go map over speed x turning radius (PNG, with the grid as CSV)."""

from __future__ import annotations

HELP = "go/no-go map over speed x turning radius (PNG + CSV)"


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", required=True, help="catalogue name or YAML path (e.g. kar)")
    parser.add_argument("--soil", required=True, help="catalogue name or YAML path (e.g. kar-dry-sand)")
    parser.add_argument("--out", required=True,
                        help="PNG path; the grid goes beside it as CSV (same stem, .csv)")
    parser.add_argument("--speed-min", type=float, default=None,
                        help="lowest CG speed [m/s] (default: 1/50 of --speed-max)")
    parser.add_argument("--speed-max", type=float, default=None,
                        help="highest CG speed [m/s] (default: 1.6 sqrt(g B), about 8 m/s for B = 2.5 m)")
    parser.add_argument("--radius-min", type=float, default=None,
                        help="smallest CG turning radius [m] (default: 0.4 B)")
    parser.add_argument("--radius-max", type=float, default=None,
                        help="largest CG turning radius [m] (default: 100 B)")
    parser.add_argument("--n-speed", type=int, default=100, help="grid points in speed (linear)")
    parser.add_argument("--n-radius", type=int, default=120, help="grid points in radius (log)")
    parser.add_argument("--turn", choices=("left", "right"), default="left", help="turn direction")


def run(args) -> int:
    from pathlib import Path

    import tracked_env
    from tracked_env import design

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png path, got {args.out!r}")
    vehicle = tracked_env.load_vehicle(args.vehicle)
    soil = tracked_env.load_soil(args.soil)
    speeds, radii = design.grid_axes(vehicle, speed_min=args.speed_min, speed_max=args.speed_max,
                                     radius_min=args.radius_min, radius_max=args.radius_max,
                                     n_speed=args.n_speed, n_radius=args.n_radius)
    grid = design.solve_grid(vehicle, soil, speeds, radii, turn=args.turn, progress=True)
    png = design.plot_gonogo_map(grid, vehicle, soil, out)
    table = design.write_grid_csv(grid, out.with_suffix(".csv"))
    share = 100.0 * grid.traversable.mean()
    print(f"{vehicle.name} on {soil.name}: {grid.traversable.size} grid points "
          f"(V {speeds[0]:.3g}-{speeds[-1]:.3g} m/s, R {radii[0]:.3g}-{radii[-1]:.3g} m), "
          f"{share:.1f} % traversable")
    print(f"wrote {png}")
    print(f"wrote {table}")
    return 0
