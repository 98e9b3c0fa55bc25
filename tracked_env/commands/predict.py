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


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", required=True, help="catalogue name or YAML path (e.g. kar)")
    parser.add_argument("--soil", required=True, help="catalogue name or YAML path (e.g. kar-dry-sand)")
    parser.add_argument("--speed", required=True, type=float, help="CG speed V [m/s], > 0")
    parser.add_argument("--radius", required=True, type=_radius,
                        help="CG turning radius R [m], > 0; 'inf' for straight running")
    parser.add_argument("--turn", choices=("left", "right"), default="left", help="turn direction")
    parser.add_argument("--fine", action="store_true",
                        help="fine quadrature and tight tolerance instead of the default accuracy")
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units)")


def run(args) -> int:
    import tracked_env

    vehicle = tracked_env.load_vehicle(args.vehicle)
    soil = tracked_env.load_soil(args.soil)
    quadrature = tracked_env.FINE_QUADRATURE if args.fine else tracked_env.DEFAULT_QUADRATURE
    result = tracked_env.solve_turn(vehicle, soil, args.speed, args.radius, turn=args.turn,
                                    quadrature=quadrature)
    data = result.to_dict()
    if args.json:
        print(json.dumps(data, allow_nan=False))
        return 0
    manoeuvre = "straight" if math.isinf(args.radius) else f"{args.turn} turn, R = {args.radius:g} m"
    print(f"{vehicle.name} on {soil.name}: V = {args.speed:g} m/s, {manoeuvre}")
    verdict = "traversable" if data["traversable"] else f"NOT traversable: {data['reason']}"
    print(f"verdict: {verdict}")
    for key, label, unit in _ROWS:
        value = data[key]
        shown = "-" if value is None else f"{value:.6g}"
        print(f"  {label:<38} {shown:>14}  {unit}")
    return 0
