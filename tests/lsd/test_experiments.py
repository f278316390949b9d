"""``lsd experiment``: every experiment's quick form runs the same code path as the full one."""

from __future__ import annotations

import csv

import pytest

from lsd.cli import main
from lsd.experiments import EXPERIMENTS
from lsd.experiments.base import experiment_rl_runs


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_quick_form_writes_results_figures_and_claims(tmp_path, name):
    out = tmp_path / name
    assert main(["experiment", name, "--out", str(out), "--quick", "--quiet"]) == 0
    experiment = EXPERIMENTS[name]
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    expected = sum(run.quick_problems * len(run.samplers) * len(run.quick_budgets) for run in experiment.runs)
    expected += sum(2 * max(run.quick_problems for run in experiment.runs if run.env_id == env)  # rl:<algo>, straight
                    for env in experiment_rl_runs(experiment).values())
    assert len(rows) == expected
    assert {r["run"] for r in rows} == {run.name for run in experiment.runs} | set(experiment_rl_runs(experiment))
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



def test_an_experiment_on_v1_runs_on_the_v1_ids_and_prints_their_trivial_share(tmp_path):
    """for_version maps every run onto the -v1 id; the v1 problems are non-trivial, the v0 ones may not be; the
    claims can be re-measured from results.csv alone (claims_only), giving the same claims.md."""
    from lsd.experiments import Experiment, Run, run_experiment
    from lsd.experiments.base import for_version

    runs = (Run("a", "lsd/Geometric2D-v0", ("uniform",), (50,), quick_budgets=(50,), quick_problems=3),)
    v0 = Experiment("t", "Fig. 0", "test", runs)
    v1 = for_version(v0, "v1")
    assert [r.env_id for r in v1.runs] == ["lsd/Geometric2D-v1"] and v1.env_version == "v1"
    report = run_experiment(v1, tmp_path / "v1", quick=True, progress=False)
    assert all(r["seed"] >= 100_000 for r in report["rows"]["a"])
    claims = (tmp_path / "v1" / "claims.md").read_text()
    assert "lsd/Geometric2D-v1 0/3 (0%)" in claims and "--env lsd/Geometric2D-v1" in claims
    (tmp_path / "v1" / "claims.md").unlink()
    run_experiment(v1, tmp_path / "v1", quick=True, progress=False, claims_only=True)
    again = (tmp_path / "v1" / "claims.md").read_text()
    assert again.startswith(claims) and "--claims-only --env-version v1" in again[len(claims):]


def test_a_v0_model_whose_conditioning_differs_is_refused_on_v1_before_any_work(tmp_path):
    from lsd.experiments import EXPERIMENTS, Experiment, Run, run_experiment
    from lsd.experiments.base import for_version, versioned_model
    from planners.errors import InvalidInput

    # the v0 MultiRobot3 models take 157 conditioning values; MultiRobot3-v1 gives 141 (its boxes are fewer);
    # rounds 2-3 have no v1 version
    runs = (Run("round2", "lsd/MultiRobot3-v0", ("learned:0.5",), (50,), model="multirobot3_round2"),)
    with pytest.raises(InvalidInput, match="157 values; lsd/MultiRobot3-v1 gives 141"):
        run_experiment(for_version(Experiment("t", "Fig. 0", "test", runs), "v1"), tmp_path / "out", quick=True,
                       progress=False)
    assert not (tmp_path / "out").exists()
    # a v1 model where one ships, else the v0 model where the conditioning agrees (checked when run)
    assert versioned_model("geometric2d", "v1") == "geometric2d_v1"
    assert versioned_model("narrow_passage", "v1") == "narrow_passage"
    with pytest.raises(InvalidInput, match="env_version"):
        for_version(EXPERIMENTS["geometric"], "v9")


def test_unregistered_v1_ids_are_refused_and_listed(tmp_path, capsys):
    from lsd.experiments import Experiment, Run, run_experiment
    from lsd.experiments.base import for_version, unregistered_envs
    from lsd_envs.registration import ENVS
    from planners.errors import InvalidInput

    runs = (Run("a", "lsd/Geometric2D-v0", ("uniform",), (50,)),)
    experiment = for_version(Experiment("t", "Fig. 0", "test", runs), "v1")
    experiment = experiment.__class__(**{**experiment.__dict__, "runs": (runs[0].__class__(
        **{**runs[0].__dict__, "env_id": "lsd/NoSuchWorld-v1"}),)})
    assert "lsd/NoSuchWorld-v1" not in ENVS and unregistered_envs(experiment) == ["lsd/NoSuchWorld-v1"]
    with pytest.raises(InvalidInput, match="not registered yet: lsd/NoSuchWorld-v1"):
        run_experiment(experiment, tmp_path / "out", progress=False)
    assert main(["experiment", "list"]) == 0
    assert "--env-version v1:" in capsys.readouterr().out


def test_claims_only_needs_the_rows_of_every_run(tmp_path, capsys):
    out = tmp_path / "geometric"
    out.mkdir()
    (out / "results.csv").write_text("problem,sampler,n_samples,success,cost,time_s,collision_checks,run\n"
                                     "0,uniform,50,True,1.0,0.01,3,fmt\n")
    assert main(["experiment", "geometric", "--claims-only", "--out", str(out)]) == 2
    assert "got none for bit" in capsys.readouterr().err


def test_the_index_gathers_v0_and_v1_claims(tmp_path):
    from lsd.experiments import EXPERIMENTS, write_index

    (tmp_path / "geometric" / "v1").mkdir(parents=True)
    (tmp_path / "geometric" / "claims.md").write_text("# geometric (paper Fig. 3)\n\nV0-MARKER\n")
    (tmp_path / "geometric" / "v1" / "claims.md").write_text("# geometric (paper Fig. 3)\n\nV1-MARKER\n")
    (tmp_path / "geometric" / "v1" / "trees.png").write_bytes(b"png")
    text = write_index(tmp_path, EXPERIMENTS.values()).read_text()
    assert "## geometric (paper Fig. 3)\n" in text and "## geometric (paper Fig. 3) — v1" in text
    assert text.index("V0-MARKER") < text.index("V1-MARKER") and "(geometric/v1/trees.png)" in text
    assert "**v0 and v1.**" in text and "Not run yet" in text
    # the v1 models: only for experiments with a v1 folder, the v1 model where one ships
    models = next(line for line in text.splitlines() if line.startswith("**Models on v1.**"))
    assert models.endswith("geometric: `geometric2d_v1`.") and "chain" not in models
