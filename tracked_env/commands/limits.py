"""``tracked-env limits``: straight-running slope and acceleration limits (docs/model.md §9)."""

from __future__ import annotations

import json

HELP = "steepest grades and side slope, hardest acceleration and braking, running straight"

# (value key, reason key, label, unit) of the readable table
_ROWS = (
    ("max_grade_up_deg", "up_reason", "grade, climbing (nose up)", "deg"),
    ("max_grade_down_deg", "down_reason", "grade, descending (nose down)", "deg"),
    ("max_side_slope_deg", "side_reason", "side slope", "deg"),
    ("max_acceleration_m_s2", "accel_reason", "acceleration", "m/s^2"),
    ("max_braking_m_s2", "braking_reason", "braking (deceleration)", "m/s^2"),
)


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", required=True, help="catalogue name or YAML path (e.g. kar)")
    parser.add_argument("--soil", required=True, help="catalogue name or YAML path (e.g. kar-dry-sand)")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="CG speed V [m/s] of the straight run, > 0 (default 1.0)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object (degrees in *_deg, m/s^2 in *_m_s2)"
    )


def run(args) -> int:
    import tracked_env

    vehicle = tracked_env.load_vehicle(args.vehicle)
    soil = tracked_env.load_soil(args.soil)
    limits = tracked_env.slope_limits(vehicle, soil, args.speed)
    data = limits.to_dict()
    if args.json:
        print(json.dumps(data, allow_nan=False))
        return 0
    print(f"{vehicle.name} on {soil.name}: straight at V = {args.speed:g} m/s, one quantity varied at a time")
    print(f"  {'limit':<32} {'value':>8}  {'unit':<6} fails beyond by")
    for key, reason_key, label, unit in _ROWS:
        value, reason = data[key], data[reason_key]
        shown = "-" if value is None else f"{value:.{1 if unit == 'deg' else 2}f}"
        why = "(search bound reached)" if reason is None else reason.replace("_", " ")
        print(f"  {label:<32} {shown:>8}  {unit:<6} {why}")
    return 0
