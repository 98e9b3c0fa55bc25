"""tracked-env study: per-run means and t intervals across seeds from seeds.csv, the Pareto
front, the table and the figure."""

from __future__ import annotations

import csv
import math

import pytest
from scipy import stats

from tracked_env.agents.evaluation.study import pareto_front, study_figure, study_points, study_table

FIELDS = (
    "seed",
    "policy",
    "success_rate",
    "mean_return",
    "episode_cost",
    "physical_failure_rate",
    "cost_limit",
)


def _run(tmp_path, name, rows, limit=""):
    folder = tmp_path / name / "eval-report"
    folder.mkdir(parents=True)
    with open(folder / "seeds.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS)
        w.writeheader()
        for seed, (success, ret, cost, fail) in enumerate(rows):
            w.writerow(
                dict(
                    seed=seed,
                    policy="ppo",
                    success_rate=success,
                    mean_return=ret,
                    episode_cost=cost,
                    physical_failure_rate=fail,
                    cost_limit=limit,
                )
            )
            w.writerow(
                dict(
                    seed=seed,
                    policy="oracle",
                    success_rate=1.0,
                    mean_return=13.0,
                    episode_cost=1.1,
                    physical_failure_rate=0.0,
                    cost_limit="",
                )
            )
    return tmp_path / name


def test_points_are_seed_means_with_t_intervals(tmp_path):
    a = _run(tmp_path, "a", [(0.90, 10.0, 2.0, 0.05), (0.96, 12.0, 3.0, 0.01), (0.93, 11.0, 2.5, 0.03)])
    b = _run(tmp_path, "b", [(0.95, 11.5, 0.8, 0.02)], limit="1")
    pa, pb = study_points({"A": a, "B": b})
    assert (pa["label"], pa["seeds"], pa["cost_limit"]) == ("A", 3, None)
    assert pa["success_rate"] == pytest.approx(0.93) and pa["episode_cost"] == pytest.approx(2.5)
    half = stats.t.ppf(0.975, 2) * 0.5 / math.sqrt(3)  # sd of 2, 3, 2.5 is 0.5
    assert (pa["episode_cost_low"], pa["episode_cost_high"]) == pytest.approx((2.5 - half, 2.5 + half))
    assert pb["cost_limit"] == 1.0 and math.isnan(pb["success_rate_low"])  # one seed: no interval
    table = study_table([pa, pb])
    assert (
        "| A | 3 |  | 93.0 [" in table
        and "| B | 1 | 1 | 95.0 | - | 11.50 | 0.80 | 2.0 | yes | met | - | - |" in table
    )
    assert math.isnan(pa["timesteps"]) and math.isnan(
        pa["success_vs_planner_matched"]
    )  # no meta.json, no matched


def test_points_carry_the_seeds_training_budget_the_ratio_to_the_matched_planner_and_references(tmp_path):
    import json

    from tracked_env.agents.evaluation.study import study_references, write_points

    run = _run(tmp_path, "v1", [(0.8, 10.0, 2.0, 0.02), (0.9, 11.0, 3.0, 0.0)])
    path = run / "eval-report" / "seeds.csv"
    rows = list(csv.DictReader(open(path, newline="")))
    fields = list(rows[0]) + ["success_vs_planner_matched"]
    with open(path, "w", newline="") as fh:  # planner_matched at 0.8 in both seeds
        w = csv.DictWriter(fh, fields)
        w.writeheader()
        for r in rows:
            w.writerow(
                {
                    **r,
                    "success_vs_planner_matched": float(r["success_rate"]) / 0.8
                    if r["policy"] == "ppo"
                    else "",
                }
            )
            if r["policy"] == "oracle":
                w.writerow(
                    dict(
                        seed=r["seed"],
                        policy="planner_matched",
                        success_rate=0.8,
                        mean_return=12.0,
                        episode_cost=2.5,
                        physical_failure_rate=0.01,
                        cost_limit="",
                        success_vs_planner_matched=1.0,
                    )
                )
    for k, (steps, wall, pre) in enumerate(
        ((1000, 60.0, None), (3000, 120.0, {"collect_s": 30.0, "fit_s": 30.0}))
    ):
        (run / f"seed_{k}").mkdir()
        (run / f"seed_{k}" / "meta.json").write_text(
            json.dumps({"timesteps": steps, "wall_time_s": wall, **({"pretrain": pre} if pre else {})})
        )
    alone = _run(tmp_path, "alone", [(0.4, 5.0, 4.0, 0.3), (0.6, 6.0, 5.0, 0.2)])  # --baselines alone
    point, other = study_points({"V1": run, "alone": alone})
    assert point["success_vs_planner_matched"] == pytest.approx((1.0 + 1.125) / 2)
    assert other["success_vs_planner_matched"] == pytest.approx(0.5 / 0.8)  # over V1's matched planner
    assert math.isnan(study_points({"alone": alone})[0]["success_vs_planner_matched"])
    assert point["timesteps"] == 2000 and point["wall_time_s"] == pytest.approx((60.0 + 180.0) / 2)
    refs = study_references({"V1": run})
    assert refs == [
        {
            "policy": "planner_matched",
            "success_rate": 0.8,
            "mean_return": 12.0,
            "episode_cost": 2.5,
            "physical_failure_rate": 0.01,
        }
    ]
    table = study_table([point], refs)
    assert "| V1 | 2 |  | 85.0 [" in table and "| 1.06 |" in table and "| 2,000 | 2 |" in table
    assert (
        table.splitlines()[-1]
        == "| reference: planner_matched | - | | 80.0 | - | 12.00 | 2.50 | 1.0 | | | | |"
    )
    out = write_points([point], tmp_path / "csv" / "v1.csv")
    (row,) = csv.DictReader(open(out, newline=""))
    assert row["label"] == "V1" and float(row["timesteps"]) == 2000 and row["cost_limit"] == ""


def test_pareto_front():
    def p(cost, success):
        return {"episode_cost": cost, "success_rate": success}

    points = [p(1.0, 0.9), p(2.0, 0.95), p(2.0, 0.9), p(0.5, 0.5), p(1.0, 0.9)]
    # (2.0, 0.9) is beaten by (1.0, 0.9); the two equal points do not beat each other
    assert pareto_front(points) == [True, True, False, True, True]


def test_the_figure_draws_the_references_where_their_numbers_put_them(tmp_path, monkeypatch):
    import matplotlib
    from matplotlib.figure import Figure

    matplotlib.use("Agg")
    saved = []
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: saved.append(fig))
    a = _run(tmp_path, "a", [(0.9, 10.0, 2.0, 0.05), (0.96, 12.0, 3.0, 0.01)])
    refs = [
        {
            "policy": "planner_matched",
            "success_rate": 0.99,
            "mean_return": 12.2,
            "episode_cost": 2.44,
            "physical_failure_rate": 0.01,
        },
        {
            "policy": "planner",
            "success_rate": 1.0,
            "mean_return": 12.5,
            "episode_cost": 2.39,
            "physical_failure_rate": 0.0,
        },
    ]
    study_figure(study_points({"A": a}), tmp_path / "s.png", refs)
    success_ax, return_ax = saved[0].axes
    for ax, metric, scale in ((success_ax, "success_rate", 100.0), (return_ax, "mean_return", 1.0)):
        drawn = {
            line.get_label(): (line.get_xdata()[0], line.get_ydata()[0])
            for line in ax.get_lines()
            if line.get_label().startswith("reference: ")
        }
        assert drawn == {f"reference: {r['policy']}": (r["episode_cost"], scale * r[metric]) for r in refs}
    assert {t.get_text() for t in saved[0].legends[0].get_texts()} >= {
        "reference: planner_matched",
        "reference: planner",
    }


def test_figure_and_command(tmp_path, capsys):
    from tracked_env.cli import main

    a = _run(tmp_path, "a", [(0.9, 10.0, 2.0, 0.05), (0.96, 12.0, 3.0, 0.01)])
    b = _run(tmp_path, "b", [(0.95, 11.5, 0.8, 0.02), (0.97, 11.0, 0.9, 0.0)], limit="1")
    out = study_figure(study_points({"A": a, "B": b}), tmp_path / "fig" / "s.png")
    assert out.is_file() and out.stat().st_size > 10_000
    assert (
        main(
            [
                "study",
                f"penalty 0.3={a}",
                f"budget 1={b}",
                "--out",
                str(tmp_path / "c.png"),
                "--csv",
                str(tmp_path / "c.csv"),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "| penalty 0.3 | 2 |" in printed and (tmp_path / "c.png").is_file()
    assert [r["label"] for r in csv.DictReader(open(tmp_path / "c.csv", newline=""))] == [
        "penalty 0.3",
        "budget 1",
    ]
    assert main(["study", str(a)]) == 2
    assert "expected LABEL=RUN" in capsys.readouterr().err
    assert main(["study", f"x={tmp_path / 'missing'}"]) == 2
    err = capsys.readouterr().err
    assert "missing: no " in err and "seeds.csv (train with --seeds" in err


def test_a_study_grows_over_its_csv_without_the_earlier_run_folders(tmp_path, capsys):
    import shutil

    from tracked_env.agents.evaluation.study import read_points, write_points
    from tracked_env.cli import main

    a = _run(tmp_path, "a", [(0.9, 10.0, 2.0, 0.05), (0.96, 12.0, 3.0, 0.01)])
    b = _run(tmp_path, "b", [(0.95, 11.5, 0.8, 0.02)], limit="1")
    both = study_points({"A": a, "B": b})
    back = read_points(write_points(both, tmp_path / "ab.csv"))
    assert back[1]["cost_limit"] == 1.0 and back[0]["cost_limit"] is None and back[0]["seeds"] == 2
    assert math.isnan(back[1]["success_rate_low"]) and math.isnan(back[0]["timesteps"])
    assert back[0]["episode_cost_low"] == pytest.approx(both[0]["episode_cost_low"])
    assert study_table(back) == study_table(both)
    shutil.rmtree(a)  # the earlier run folders are gone; their rows stay
    c = _run(tmp_path, "c", [(0.5, 4.0, 6.0, 0.4)])
    csv_path = tmp_path / "abc.csv"
    argv = ["study", f"C={c}", "--rows", str(tmp_path / "ab.csv"), "--out", str(tmp_path / "abc.png")]
    assert main(argv + ["--csv", str(csv_path)]) == 0
    assert [p["label"] for p in read_points(csv_path)] == ["A", "B", "C"]
    assert "| A | 2 |  | 93.0 [" in capsys.readouterr().out and (tmp_path / "abc.png").is_file()
    assert main(["study", f"B={c}", "--rows", str(tmp_path / "ab.csv")]) == 2
    assert "'B' is already a row of" in capsys.readouterr().err
    (tmp_path / "bad.csv").write_text("label,seeds\nx,1\n")
    assert main(["study", f"C={c}", "--rows", str(tmp_path / "bad.csv")]) == 2
    assert "bad.csv is not a study CSV" in capsys.readouterr().err
    (tmp_path / "empty.csv").write_text("")
    assert main(["study", f"C={c}", "--rows", str(tmp_path / "empty.csv")]) == 2
    assert "empty.csv is not a study CSV (tracked-env study --csv): no column label" in (
        capsys.readouterr().err
    )
    text = (tmp_path / "ab.csv").read_text().splitlines()
    (tmp_path / "bad.csv").write_text("\n".join([text[0], text[1].replace(",2,", ",two,", 1)]) + "\n")
    assert main(["study", f"C={c}", "--rows", str(tmp_path / "bad.csv")]) == 2
    assert "bad.csv, line 2: invalid literal for int()" in capsys.readouterr().err
    assert main(["study", f"C={c}", "--rows", str(tmp_path / "none.csv")]) == 2
    assert "rows: no file" in capsys.readouterr().err
