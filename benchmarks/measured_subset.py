"""Rebuild the shipped measured-test subset (tracked_env/physics/data/measured/) from the
Terramechanics Reference Data (uwsbel/terramechanics-reference-data, release 1.0.0,
DOI 10.5281/zenodo.24477009, CC BY 4.0): the Bendix 1968 "LM Soil Mechanics Study" (NASA
report AM-68-1) direct shear tests, converted to the ``tracked-env fit-soil --shear`` columns.

    python benchmarks/measured_subset.py [--dataset DIR] [--out DIR]

``--dataset`` is a checkout of the dataset (default: the extract of its files that this
project keeps, benchmarks/data/terramechanics-reference-data/, which holds only the rows used
here: the index rows of the records and the panel-1 marker rows of their observations.csv).
For each group of GROUPS it reads the index rows of the group's records (the normal stress
from the ``loading`` column, "normal stress <N> psf") and their observations.csv, keeps the
measured points (``point_kind`` marker; the drawn lines and features are the authors'
interpolation) of panel 1 (shear stress against shear displacement) whose ``status`` the
dataset marks as checked (``CHECKED``), and writes one CSV per group with the columns
record, normal_stress_pa, shear_displacement_m, shear_stress_pa, shear_stress_bound_pa, one
row per point in the dataset's drawing order.
"""

from __future__ import annotations

import argparse
import csv
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DATASET = REPO / "benchmarks" / "data" / "terramechanics-reference-data"
OUT = REPO / "tracked_env" / "physics" / "data" / "measured"
PSF_PA = 47.880258980336
"""1 psf [Pa], the dataset's conversion factor (docs/DATA-ORGANIZATION.md)."""
CHECKED = ("agreed", "resolved", "one-sided-verified", "confirmed", "audited")
"""Point statuses the dataset gives points that two readings, a re-read, a verification or
reviewers checked; ``one-sided`` and ``pending-review`` points are left out."""
GROUPS = {
    "b68-ds-fc-2b": ("b68-ds-fc-2b-n734", "b68-ds-fc-2b-n1468", "b68-ds-fc-2b-n2200"),
    "b68-ds-fc-3b": ("b68-ds-fc-3b-n734", "b68-ds-fc-3b-n2934", "b68-ds-fc-3b-n3815"),
    "b68-ds-fc-5b": ("b68-ds-fc-5b-n2934", "b68-ds-fc-5b-n3815", "b68-ds-fc-5b-n4695"),
    "b68-ds-fc-6b": ("b68-ds-fc-6b-n734", "b68-ds-fc-6b-n3815", "b68-ds-fc-6b-n4695"),
}
"""Output file stem -> the record ids it holds (AM-68-1 Vol. II Figs. C-2B, C-3B, C-5B, C-6B:
every record of those figures whose points the dataset's release 1.0.0 has read)."""
COLUMNS = ("record", "normal_stress_pa", "shear_displacement_m", "shear_stress_pa", "shear_stress_bound_pa")


def normal_stress_pa(loading: str, record: str) -> float:
    """The normal stress [Pa] of an index ``loading`` cell such as "normal stress 734 psf"."""
    match = re.fullmatch(r"normal stress (\d+(?:\.\d+)?) psf", loading.strip())
    if match is None:
        raise ValueError(f"{record}: cannot read a normal stress in psf from {loading!r}")
    return float(match.group(1)) * PSF_PA


def build(dataset: Path, out: Path) -> list[Path]:
    experiments = dataset / "data" / "experiments"
    with (experiments / "index.csv").open(newline="", encoding="utf-8") as fh:
        index = {row["experiment_id"]: row for row in csv.DictReader(fh)}
    written = []
    out.mkdir(parents=True, exist_ok=True)
    for stem, records in GROUPS.items():
        rows = []
        for record in records:
            sigma = normal_stress_pa(index[record]["loading"], record)
            with (experiments / record / "observations.csv").open(newline="", encoding="utf-8") as fh:
                for obs in csv.DictReader(fh):
                    if obs["panel"] == "1" and obs["point_kind"] == "marker" and obs["status"] in CHECKED:
                        rows.append((record, repr(sigma), obs["x_si"], obs["y_si"], obs["y_bound_si"]))
        path = out / f"{stem}.csv"
        with path.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(COLUMNS)
            writer.writerows(rows)
        written.append(path)
    return written


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--dataset",
        type=Path,
        default=DATASET,
        help="a checkout of uwsbel/terramechanics-reference-data (default: the extract)",
    )
    parser.add_argument("--out", type=Path, default=OUT, help="output folder")
    return parser


def main() -> None:
    parser = build_parser()
    args = parser.parse_args()
    for path in build(args.dataset, args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
