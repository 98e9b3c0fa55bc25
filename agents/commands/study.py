"""``tracked-env study``: a return-cost study across evaluated multi-seed runs
(:mod:`tracked_env.agents.evaluation.study`): the Markdown table and the Pareto figure."""

from __future__ import annotations

HELP = (
    "return-cost study of evaluated multi-seed runs: table + Pareto figure of success and return against cost"
)


def add_arguments(parser) -> None:
    """The command's flags (light: no matplotlib import)."""
    parser.add_argument(
        "runs",
        nargs="+",
        metavar="LABEL=RUN",
        help="a label and a run folder trained with --seeds and evaluated "
        "(tracked-env evaluate --run RUN), e.g. 'penalty 0.3=runs/ppo_cp03'",
    )
    parser.add_argument(
        "--rows",
        metavar="CSV",
        help="earlier runs' points, from a CSV this command wrote with --csv (their run folders "
        "need not exist); the runs given are added after them, and the references are the first run's",
    )
    parser.add_argument("--out", default="return_cost.png", help="the figure (PNG; default return_cost.png)")
    parser.add_argument("--csv", help="also write the table's numbers here (one row per run)")


def run(args) -> int:
    """Print the table, write the figure (ValueError: a bad LABEL=RUN or an unevaluated run)."""
    import matplotlib

    matplotlib.use("Agg")
    from tracked_env.agents.evaluation.study import (
        read_points,
        study_figure,
        study_points,
        study_references,
        study_table,
        write_points,
    )

    earlier = read_points(args.rows) if args.rows else []
    runs = {}
    for item in args.runs:
        label, sep, run = item.rpartition("=")
        if not sep or not label or not run:
            raise ValueError(f"runs: expected LABEL=RUN, got {item!r}")
        if label in runs:
            raise ValueError(f"runs: the label {label!r} is given twice")
        if any(p["label"] == label for p in earlier):
            raise ValueError(f"runs: the label {label!r} is already a row of {args.rows}")
        runs[label] = run
    points = earlier + study_points(runs)
    references = study_references(runs)
    print(study_table(points, references))
    print(f"figure: {study_figure(points, args.out, references)}")
    if args.csv:
        print(f"csv: {write_points(points, args.csv)}")
    return 0
