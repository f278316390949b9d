"""``lsd experiment``: every experiment's quick form runs the same code path as the full one."""

from __future__ import annotations

import csv

import pytest

from lsd.cli import main
from lsd.experiments import EXPERIMENTS


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_quick_form_writes_results_figures_and_claims(tmp_path, name):
    out = tmp_path / name
    assert main(["experiment", name, "--out", str(out), "--quick", "--quiet"]) == 0
    experiment = EXPERIMENTS[name]
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    expected = sum(run.quick_problems * len(run.samplers) * len(run.quick_budgets) for run in experiment.runs)
    assert len(rows) == expected and {r["run"] for r in rows} == {run.name for run in experiment.runs}
    claims = (out / "claims.md").read_text()
    table = claims.split("| claim (paper) |")[1].split("\n\n")[0]
    assert table.count("\n| ") == len(experiment.claims)  # one row per claim below the header
    assert "quick form" in claims and "lsd evaluate --env" in claims and "sha256" in claims
    for run in experiment.runs if experiment.convergence else ():
        assert (out / f"convergence-{run.name}.png").stat().st_size > 1000
    pngs = list(out.glob("*.png"))
    assert len(pngs) > (len(experiment.runs) if experiment.convergence else 0)  # the experiment's own figures too
    assert not list((out / "runs").glob("*/convergence.png"))  # drawn once, by the experiment


def test_list_names_every_experiment(capsys):
    assert main(["experiment", "list"]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in EXPERIMENTS) and "Fig. 3" in text


def test_unknown_names_and_a_missing_out_are_clear(capsys, tmp_path):
    assert main(["experiment", "nope", "--out", str(tmp_path)]) == 2
    assert "NAME: expected one of" in capsys.readouterr().err
    assert main(["experiment", "index", "--out", str(tmp_path)]) == 0
    assert "Not run yet" in (tmp_path / "README.md").read_text()
    assert main(["experiment", "geometric"]) == 2
    assert "--out: expected an output folder" in capsys.readouterr().err


def test_cost_groups_share_one_reference_per_problem(tmp_path):
    """Two runs on the same problems: grouped, each problem's best over both runs is 1; alone, each run's own."""
    from lsd.experiments import Experiment, Run, run_experiment

    runs = (Run("a", "lsd/Geometric2D-v0", ("uniform",), (100,), quick_budgets=(100,)),
            Run("b", "lsd/Geometric2D-v0", ("uniform",), (300,), quick_budgets=(300,)))
    for groups in ((), (("a", "b"),)):
        report = run_experiment(Experiment("t", "Fig. 0", "test", runs, cost_groups=groups), tmp_path / str(len(groups)),
                                quick=True, progress=False)
        rows = [r for name in ("a", "b") for r in report["rows"][name] if r["success"]]
        best = {}
        for r in rows:
            best[r["problem"]] = min(best.get(r["problem"], 9.0), r["normalized_cost"])
        if groups:
            assert all(abs(v - 1) < 1e-12 for v in best.values())
            assert any(r["normalized_cost"] > 1 + 1e-9 for r in report["rows"]["a"] if r["success"])
        else:
            assert all(abs(r["normalized_cost"] - 1) < 1e-12 for r in rows)  # one budget per run: its own best

