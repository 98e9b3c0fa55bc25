"""``tracked-env fit-soil``: a soil YAML and its uncertainty from measured shear and plate
sinkage tests (docs/soil_fitting.md)."""

from __future__ import annotations

HELP = "fit c, phi, K (and n, k_c, k_phi) to measured soil tests: soil.yaml, uncertainty.yaml"


def add_arguments(parser) -> None:
    parser.add_argument(
        "--shear",
        nargs="+",
        required=True,
        metavar="FILE",
        help="shear-test CSV files: normal_stress_pa, shear_displacement_m, "
        "shear_stress_pa [, shear_stress_bound_pa, record]",
    )
    parser.add_argument(
        "--sinkage",
        nargs="+",
        default=None,
        metavar="FILE",
        help="plate-sinkage CSV files: b_m, sinkage_m, pressure_pa "
        "[, pressure_bound_pa, record]; at least two plate sizes",
    )
    parser.add_argument(
        "--cone-index",
        type=float,
        default=None,
        metavar="PA",
        help="cone index CI [Pa] from a cone penetrometer",
    )
    parser.add_argument(
        "--base",
        default=None,
        metavar="SOIL",
        help="catalogue name or soil YAML supplying the parameters the tests do not determine",
    )
    parser.add_argument(
        "--name", default=None, help="name of the fitted soil (default: the --out folder's name)"
    )
    parser.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder: soil.yaml, uncertainty.yaml, shear.png "
        "[, sinkage.png], residuals.csv, report.md",
    )


def _command(args) -> str:
    """The command line that reproduces ``args`` (recorded in the outputs)."""
    import shlex

    words = ["tracked-env", "fit-soil", "--shear", *args.shear]
    if args.sinkage:
        words += ["--sinkage", *args.sinkage]
    for flag, value in (
        ("--cone-index", args.cone_index),
        ("--base", args.base),
        ("--name", args.name),
        ("--out", args.out),
    ):
        if value is not None:
            words += [flag, str(value)]
    return shlex.join(words)


def run(args) -> int:
    import csv
    import shutil
    import tempfile
    from pathlib import Path

    import yaml

    from tracked_env.design.soil_fit import fit_report, plot_shear_fit, plot_sinkage_fit
    from tracked_env.physics.catalogue import soil_yaml
    from tracked_env.physics.soil_fit import fit_soil

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    fit = fit_soil(
        args.shear,
        args.sinkage,
        cone_index_pa=args.cone_index,
        base=args.base,
        name=args.name or out.resolve().name,
    )
    command = _command(args)
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".fit-soil-", dir=out.parent))
    try:  # everything is made in a scratch folder first: an error leaves no partial output
        (work / "soil.yaml").write_text(soil_yaml(fit.soil, f"Written by {command}"), encoding="utf-8")
        (work / "uncertainty.yaml").write_text(
            f"# Written by {command}\n# The fitted parameters as a multivariate normal: mean and "
            "covariance in the\n# parameters' units, ln of the value for log_parameters.\n"
            + yaml.safe_dump(fit.uncertainty(), sort_keys=False),
            encoding="utf-8",
        )
        with (work / "residuals.csv").open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(
                ["test", "curve", "level", "x", "measured", "fitted", "residual", "fitted_reading"]
            )
            for f in fit.fits:
                level = "normal_stress_pa" if f.curves.kind == "shear" else "b_m"
                x = "shear_displacement_m" if f.curves.kind == "shear" else "sinkage_m"
                for i in range(f.curves.x.size):
                    writer.writerow(
                        [
                            f.curves.kind,
                            f.curves.labels[f.curves.curve[i]],
                            f"{level}={f.curves.level[i]!r}",
                            f"{x}={f.curves.x[i]!r}",
                            repr(float(f.curves.y[i])),
                            repr(float(f.model[i])),
                            repr(float(f.residuals[i])),
                            int(f.used[i]),
                        ]
                    )
        plot_shear_fit(fit, work / "shear.png")
        if fit.sinkage is not None:
            plot_sinkage_fit(fit, work / "sinkage.png")
        (work / "report.md").write_text(fit_report(fit, command), encoding="utf-8")
        out.mkdir(exist_ok=True)
        written = []
        for path in sorted(work.iterdir()):
            written.append(Path(shutil.move(str(path), out / path.name)))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    s = fit.shear
    print(
        f"{fit.soil.name}: c = {s.value('cohesion_pa'):.4g} Pa, phi = "
        f"{s.value('friction_angle_deg'):.4g} deg, K = {s.value('shear_deformation_modulus_m'):.4g} m "
        f"(RMS residual {s.rms_residual:.4g} Pa)"
    )
    if fit.sinkage is not None:
        k = fit.sinkage
        print(
            f"  n = {k.value('bekker_n'):.4g}, k_c = {k.value('bekker_kc'):.4g} N/m^(n+1), "
            f"k_phi = {k.value('bekker_kphi'):.4g} N/m^(n+2) (RMS residual {k.rms_residual:.4g} Pa)"
        )
    for path in written:
        print(f"wrote {path}")
    return 0
