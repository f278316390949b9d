"""lsd experiment --claims-only --references: the rows of a results.csv normalized by the best any run found are
normalized again by the reference files, results.csv rewritten in those two columns only, and a file for other
problems refused with results.csv left as it was."""

from __future__ import annotations

import csv
import json
import math

import pytest

from lsd.experiments.base import EVALUATION_SEED, Experiment, Run, reference_kind, run_experiment
from lsd.reference import ReferenceConfig, load_reference, reference_digest, reference_summary, run_reference
from planners.errors import InvalidInput

ENV = "lsd/Geometric2D-v1"
RUN = Run("uniform", ENV, ("uniform",), budgets=(50, 200), quick_budgets=(100, 300), quick_problems=2)
EXPERIMENT = Experiment("tiny", "—", "uniform on two Geometric2D-v1 problems", (RUN,))


def _table(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


@pytest.fixture(scope="module")
def best_found(tmp_path_factory):
    """A quick run normalized by the best any run found (no references), and a reference folder for its problems."""
    root = tmp_path_factory.mktemp("claims_only")
    run_experiment(EXPERIMENT, root / "out", quick=True, progress=False)
    refs = root / "refs"
    refs.mkdir()
    run_reference(ReferenceConfig(ENV, problems=2, out=str(refs / "Geometric2D-v1.json"), first_seed=EVALUATION_SEED),
                  progress=False)
    other = root / "other"
    other.mkdir()
    run_reference(ReferenceConfig(ENV, problems=2, out=str(other / "Geometric2D-v1.json"), first_seed=0),
                  progress=False)
    return root


def test_claims_only_renormalizes_by_the_reference_and_rewrites_two_columns(best_found, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    before = (best_found / "out" / "results.csv").read_bytes()
    (out / "results.csv").write_bytes(before)
    old = _table(out / "results.csv")
    assert {row[old[0].index("reference")] for row in old[1:]} == {"best"}
    refs = best_found / "refs"
    path = refs / "Geometric2D-v1.json"
    report = run_experiment(EXPERIMENT, out, quick=True, progress=False, claims_only=True, references=refs)
    rows = report["rows"]["uniform"]
    reference = load_reference(path, ENV, [EVALUATION_SEED, EVALUATION_SEED + 1])
    assert reference_kind(rows) == "column"
    solved = [r for r in rows if r["success"]]
    assert solved, "the quick budgets solve something"
    for r in rows:
        assert r["reference"] == "file:" + reference_digest(path)[:16]
        if r["success"]:  # the exact optimum: no run is cheaper
            assert math.isclose(r["normalized_cost"], r["cost"] / reference[r["seed"]])
            assert r["normalized_cost"] >= 1 - 1e-9
        else:
            assert math.isnan(r["normalized_cost"])
    new = _table(out / "results.csv")
    head = old[0]
    assert new[0] == head and len(new) == len(old)
    moved = {head.index("normalized_cost"), head.index("reference")}
    for a, b in zip(old[1:], new[1:]):
        assert [x for i, x in enumerate(a) if i not in moved] == [x for i, x in enumerate(b) if i not in moved]
        assert b[head.index("reference")] == rows[0]["reference"]  # the RL arm's rows too, where it ran
    every = [r for run_rows in report["rows"].values() for r in run_rows]
    assert reference_kind(every) == "column"
    written = {(b[head.index("run")], int(b[0]), b[1], int(b[2])): b[head.index("normalized_cost")] for b in new[1:]}
    assert len(written) == len(every)
    for name, run_rows in report["rows"].items():
        for r in run_rows:
            assert written[(name, r["problem"], r["sampler"], r["n_samples"])] == str(r["normalized_cost"])
            if r["success"]:
                assert math.isclose(r["normalized_cost"], r["cost"] / reference[r["seed"]])
    claims = (out / "claims.md").read_text()
    assert "Reference costs: every run is normalized by its env's independent reference file" in claims
    assert (f"- Reference costs of {ENV}: `Geometric2D-v1.json` (sha256 {reference_digest(path)[:16]}…): {ENV} "
            f"seeds {EVALUATION_SEED}–{EVALUATION_SEED + 1}: exact-visibility 2; unsolved 0\n") in claims
    assert f"--references {refs}" in claims and "--reference " in claims


def test_claims_only_refuses_a_reference_of_other_problems_and_keeps_results(best_found, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    before = (best_found / "out" / "results.csv").read_bytes()
    (out / "results.csv").write_bytes(before)
    with pytest.raises(InvalidInput, match="lacks 2 of them") as err:
        run_experiment(EXPERIMENT, out, quick=True, progress=False, claims_only=True, references=best_found / "other")
    assert err.value.field == "references"
    assert (out / "results.csv").read_bytes() == before
    assert not (out / "claims.md").exists()
    tampered = tmp_path / "tampered"
    tampered.mkdir()
    text = (best_found / "refs" / "Geometric2D-v1.json").read_text()
    first = json.loads(text)["entries"][0]["problem_sha256"]
    (tampered / "Geometric2D-v1.json").write_text(text.replace(first, "0" * 64))
    with pytest.raises(InvalidInput, match="other problems for 1 of 2 seeds"):
        run_experiment(EXPERIMENT, out, quick=True, progress=False, claims_only=True, references=tampered)
    assert (out / "results.csv").read_bytes() == before


def test_the_summary_of_reference_runs_names_planner_budget_runs_samplers_and_command(tmp_path):
    path = tmp_path / "Geometric2D-v1.json"
    run_reference(ReferenceConfig(ENV, problems=2, out=str(path), samples=200, runs=2, exact=False,
                                  command="lsd reference --env lsd/Geometric2D-v1 ..."), progress=False)
    doc = json.loads(path.read_text())
    unsolved = sum(e["reference_cost"] is None for e in doc["entries"])
    assert reference_summary(path) == (
        f"`Geometric2D-v1.json` (sha256 {reference_digest(path)[:16]}…): {ENV} seeds 0–1: best-of-runs 2 "
        f"(FMT*, N_ref = 200, R = 2, samplers uniform); unsolved {unsolved} — `lsd reference --env lsd/Geometric2D-v1 ...`")
    with pytest.raises(InvalidInput, match="a reference file of lsd reference"):
        (tmp_path / "bad.json").write_text("{}")
        reference_summary(tmp_path / "bad.json", field="references")
