"""``tracked-env map``: go/no-go map over speed x turning radius, or over grade x side slope
(``--kind slope``), or P(go) under soil uncertainty (``--uncertainty``); a PNG with the
grid as CSV beside it."""

from __future__ import annotations

from tracked_env.commands.predict import _radius, add_slope_arguments, slope_inputs

HELP = "go/no-go map over speed x turning radius or grade x side slope, or P(go) (PNG + CSV)"
KINDS = ("speed-radius", "slope")


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", required=True, help="catalogue name or YAML path (e.g. kar)")
    parser.add_argument("--soil", required=True, help="catalogue name or YAML path (e.g. kar-dry-sand)")
    parser.add_argument(
        "--out", required=True, help="PNG path; the grid goes beside it as CSV (same stem, .csv)"
    )
    parser.add_argument(
        "--kind",
        choices=KINDS,
        default="speed-radius",
        help="speed-radius: speed x turning radius (default); slope: grade x side "
        "slope at --speed and --radius",
    )
    parser.add_argument(
        "--speed-min", type=float, default=None, help="lowest CG speed [m/s] (default: 1/50 of --speed-max)"
    )
    parser.add_argument(
        "--speed-max",
        type=float,
        default=None,
        help="highest CG speed [m/s] (default: 1.6 sqrt(g B), about 8 m/s for B = 2.5 m)",
    )
    parser.add_argument(
        "--radius-min", type=float, default=None, help="smallest CG turning radius [m] (default: 0.4 B)"
    )
    parser.add_argument(
        "--radius-max", type=float, default=None, help="largest CG turning radius [m] (default: 100 B)"
    )
    parser.add_argument("--n-speed", type=int, default=100, help="grid points in speed (linear)")
    parser.add_argument("--n-radius", type=int, default=120, help="grid points in radius (log)")
    parser.add_argument("--turn", choices=("left", "right"), default="left", help="turn direction")
    add_slope_arguments(parser)
    slope = parser.add_argument_group("--kind slope")
    slope.add_argument("--speed", type=float, default=None, help="CG speed V [m/s], > 0")
    slope.add_argument(
        "--radius",
        type=_radius,
        default=None,
        help="CG turning radius R [m], > 0; 'inf' for straight running",
    )
    slope.add_argument(
        "--grade-max-deg", type=float, default=45.0, help="grades from -max to +max [deg] (default 45)"
    )
    slope.add_argument(
        "--side-slope-max-deg",
        type=float,
        default=45.0,
        help="side slopes from -max to +max [deg] (default 45)",
    )
    slope.add_argument("--n-grade", type=int, default=61, help="grid points in grade (linear)")
    slope.add_argument("--n-side", type=int, default=61, help="grid points in side slope (linear)")
    unsure = parser.add_argument_group("P(go) under soil uncertainty (--kind speed-radius)")
    unsure.add_argument(
        "--uncertainty",
        default=None,
        metavar="SPEC",
        help="a relative standard deviation [-] for every soil parameter, or a "
        "YAML file naming a distribution per parameter",
    )
    unsure.add_argument("--samples", type=int, default=256, help="sampled soils (default 256)")
    unsure.add_argument("--seed", type=int, default=0, help="seed of the soil draws (default 0)")


def _spec(text: str):
    """A relative standard deviation when ``text`` is a number, else a YAML path."""
    try:
        return float(text)
    except ValueError:
        return text


def run(args) -> int:
    from pathlib import Path

    import tracked_env
    from tracked_env import design

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png path, got {args.out!r}")
    vehicle = tracked_env.load_vehicle(args.vehicle)
    soil = tracked_env.load_soil(args.soil)
    slopes = slope_inputs(args)
    if args.kind == "slope":
        return _slope_map(args, vehicle, soil, slopes, out)
    if args.speed is not None or args.radius is not None:
        raise ValueError(
            "--speed and --radius go with --kind slope; the speed-radius map takes "
            "--speed-min/--speed-max and --radius-min/--radius-max"
        )
    speeds, radii = design.grid_axes(
        vehicle,
        speed_min=args.speed_min,
        speed_max=args.speed_max,
        radius_min=args.radius_min,
        radius_max=args.radius_max,
        n_speed=args.n_speed,
        n_radius=args.n_radius,
    )
    span = f"V {speeds[0]:.3g}-{speeds[-1]:.3g} m/s, R {radii[0]:.3g}-{radii[-1]:.3g} m"
    if args.uncertainty is not None:
        result = design.go_probability(
            vehicle,
            soil,
            speeds,
            radii,
            uncertainty=_spec(args.uncertainty),
            samples=args.samples,
            seed=args.seed,
            turn=args.turn,
            **slopes,
            progress=True,
        )
        png = design.plot_go_probability(result, vehicle, soil, out)
        table = design.write_probability_csv(result, out.with_suffix(".csv"))
        print(
            f"{vehicle.name} on {soil.name}: {result.p_go.size} grid points ({span}), "
            f"{result.samples} sampled soils: P(go) = 1 on {100.0 * (result.p_go == 1).mean():.1f} %, "
            f">= 0.5 on {100.0 * (result.p_go >= 0.5).mean():.1f} %"
        )
    else:
        grid = design.solve_grid(vehicle, soil, speeds, radii, turn=args.turn, **slopes, progress=True)
        png = design.plot_gonogo_map(grid, vehicle, soil, out)
        table = design.write_grid_csv(grid, out.with_suffix(".csv"))
        print(
            f"{vehicle.name} on {soil.name}: {grid.traversable.size} grid points ({span}), "
            f"{100.0 * grid.traversable.mean():.1f} % traversable"
        )
    print(f"wrote {png}")
    print(f"wrote {table}")
    return 0


def _slope_map(args, vehicle, soil, slopes, out) -> int:
    from tracked_env import design

    if args.speed is None or args.radius is None:
        raise ValueError("--kind slope needs --speed [m/s] and --radius [m] ('inf' for straight)")
    if slopes["grade"] != 0.0 or slopes["side_slope"] != 0.0:
        raise ValueError(
            "--kind slope spans the grade and side slope itself: use --grade-max-deg "
            "and --side-slope-max-deg, not --grade-deg/--side-slope-deg"
        )
    if args.uncertainty is not None:
        raise ValueError("--uncertainty goes with --kind speed-radius")
    grades, sides = design.slope_axes(
        grade_max_deg=args.grade_max_deg,
        side_slope_max_deg=args.side_slope_max_deg,
        n_grade=args.n_grade,
        n_side=args.n_side,
    )
    batch = design.solve_slope_grid(
        vehicle,
        soil,
        args.speed,
        args.radius,
        grades,
        sides,
        turn=args.turn,
        acceleration=slopes["acceleration"],
    )
    png = design.plot_slope_map(batch, vehicle, soil, out)
    table = design.write_grid_csv(batch, out.with_suffix(".csv"), inputs=design.SLOPE_CSV_INPUTS)
    print(
        f"{vehicle.name} on {soil.name}: {batch.traversable.size} grid points (grade "
        f"+-{args.grade_max_deg:g} deg x side slope +-{args.side_slope_max_deg:g} deg at "
        f"V {args.speed:g} m/s, R {args.radius:g} m), {100.0 * batch.traversable.mean():.1f} % "
        "traversable"
    )
    print(f"wrote {png}")
    print(f"wrote {table}")
    return 0
