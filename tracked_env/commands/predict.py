"""``tracked-env predict``: verdict and track forces for one steady-state manoeuvre."""

from __future__ import annotations

import json
import math

HELP = "go/no-go verdict and track forces for one steady turn"

# (key, label, unit) for the readable table
_ROWS = (
    ("mu_t", "lateral resistance coefficient mu_t", "-"),
    ("mu_r", "motion resistance coefficient mu_r", "-"),
    ("turn_centre_shift_m", "turn-centre shift s0", "m"),
    ("thrust_outer_n", "thrust, outer track", "N"),
    ("thrust_inner_n", "thrust, inner track", "N"),
    ("fmax_outer_n", "shear strength F_max, outer", "N"),
    ("fmax_inner_n", "shear strength F_max, inner", "N"),
    ("utilisation_outer", "utilisation |F|/F_max, outer", "-"),
    ("utilisation_inner", "utilisation |F|/F_max, inner", "-"),
    ("margin", "margin 1 - max utilisation", "-"),
    ("slip_outer", "slip, outer track", "-"),
    ("slip_inner", "slip, inner track", "-"),
    ("sprocket_speed_outer_rad_s", "sprocket speed, outer", "rad/s"),
    ("sprocket_speed_inner_rad_s", "sprocket speed, inner", "rad/s"),
    ("torque_outer_nm", "sprocket torque, outer", "N m"),
    ("torque_inner_nm", "sprocket torque, inner", "N m"),
    ("normal_load_outer_n", "normal load W_o, outer track", "N"),
    ("normal_load_inner_n", "normal load W_i, inner track", "N"),
)


def _radius(text: str) -> float:
    value = float(text)  # accepts "inf"
    if math.isnan(value):
        raise ValueError("radius [m] must be in (0, inf], got nan")
    return value


def add_slope_arguments(parser) -> None:
    """The §9 flags (docs/model.md §9) shared with ``tracked-env map``: degrees on the
    command line, radians from :func:`slope_inputs` on."""
    parser.add_argument(
        "--grade-deg", type=float, default=0.0, help="grade [deg] in (-90, 90), > 0 nose uphill (default 0)"
    )
    parser.add_argument(
        "--side-slope-deg",
        type=float,
        default=0.0,
        help="side slope [deg] in (-90, 90), > 0 left side higher (default 0)",
    )
    parser.add_argument(
        "--acceleration",
        type=float,
        default=0.0,
        help="longitudinal acceleration of the CG [m/s^2], > 0 speeding up (default 0)",
    )


def slope_inputs(args) -> dict:
    """``grade`` and ``side_slope`` [rad] and ``acceleration`` [m/s^2] of the parsed flags,
    keywords of ``solve_turn``; ``ValueError`` naming the flag when out of range."""
    from tracked_env.physics.params import check_range

    angles = {
        key: math.radians(check_range(flag, getattr(args, attr), "deg", -90.0, 90.0))
        for key, flag, attr in (
            ("grade", "--grade-deg", "grade_deg"),
            ("side_slope", "--side-slope-deg", "side_slope_deg"),
        )
    }
    acceleration = check_range("--acceleration", args.acceleration, "m/s^2", -math.inf, math.inf)
    return {**angles, "acceleration": acceleration}


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", required=True, help="catalogue name or YAML path (e.g. kar)")
    parser.add_argument("--soil", required=True, help="catalogue name or YAML path (e.g. kar-dry-sand)")
    parser.add_argument("--speed", required=True, type=float, help="CG speed V [m/s], > 0")
    parser.add_argument(
        "--radius",
        required=True,
        type=_radius,
        help="CG turning radius R [m], > 0; 'inf' for straight running",
    )
    parser.add_argument("--turn", choices=("left", "right"), default="left", help="turn direction")
    add_slope_arguments(parser)
    parser.add_argument(
        "--fine",
        action="store_true",
        help="fine quadrature and tight tolerance instead of the default accuracy",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def run(args) -> int:
    import tracked_env

    vehicle = tracked_env.load_vehicle(args.vehicle)
    soil = tracked_env.load_soil(args.soil)
    quadrature = tracked_env.FINE_QUADRATURE if args.fine else tracked_env.DEFAULT_QUADRATURE
    slopes = slope_inputs(args)
    result = tracked_env.solve_turn(
        vehicle, soil, args.speed, args.radius, turn=args.turn, **slopes, quadrature=quadrature
    )
    data = result.to_dict()
    if args.json:
        print(json.dumps(data, allow_nan=False))
        return 0
    manoeuvre = "straight" if math.isinf(args.radius) else f"{args.turn} turn, R = {args.radius:g} m"
    on = [
        f"{label} {value:g} {unit}"
        for label, value, unit in (
            ("grade", args.grade_deg, "deg"),
            ("side slope", args.side_slope_deg, "deg"),
            ("acceleration", args.acceleration, "m/s^2"),
        )
        if value != 0.0
    ]
    manoeuvre += f", {', '.join(on)}" if on else ""
    print(f"{vehicle.name} on {soil.name}: V = {args.speed:g} m/s, {manoeuvre}")
    verdict = "traversable" if data["traversable"] else f"NOT traversable: {data['reason']}"
    print(f"verdict: {verdict}")
    for key, label, unit in _ROWS:
        value = data[key]
        shown = "-" if value is None else f"{value:.6g}"
        print(f"  {label:<38} {shown:>14}  {unit}")
    return 0
