"""``lsd evaluate --ompl-db``: the runs as OMPL's benchmark database, checked against results.csv."""

from __future__ import annotations

import math
import sqlite3

import pytest

from lsd.cli import main
from lsd.results import read_results


def test_the_database_holds_the_csv_runs(tmp_path):
    out, db = tmp_path / "e", tmp_path / "runs.db"
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform,hybrid", "--samples", "30,300",
                 "--problems", "3", "--out", str(out), "--quiet", "--ompl-db", str(db)]) == 0
    rows = read_results(out / "results.csv")
    conn = sqlite3.connect(db)
    tables = {name for (name,) in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"experiments", "plannerConfigs", "runs", "progress", "enums"} <= tables
    configs = dict(conn.execute("SELECT id, name || ' | ' || settings FROM plannerConfigs"))
    assert len(configs) == 4 and any(v.startswith("FMT* hybrid | n_samples = 300;") for v in configs.values())
    got = conn.execute("SELECT plannerid, problem, solved, best_cost, time, collision_checks, status FROM runs "
                       "ORDER BY id").fetchall()
    assert len(got) == len(rows) == 3 * 2 * 2
    statuses = dict(conn.execute("SELECT value, description FROM enums WHERE name = 'status'"))
    for row, (pid, problem, solved, cost, seconds, checks, status) in zip(rows, got):
        assert configs[pid].startswith(f"FMT* {row['sampler']} | n_samples = {row['n_samples']};")
        assert (problem, bool(solved), checks) == (row["problem"], row["success"], row["collision_checks"])
        assert seconds == pytest.approx(row["time_s"]) and statuses[status] == row["status"]
        assert (cost is None) if not row["success"] else cost == pytest.approx(row["cost"])
    (runs,) = conn.execute("SELECT runcount FROM experiments").fetchone()
    assert runs == 3
    assert conn.execute("SELECT COUNT(*) FROM progress").fetchone()[0] == len(rows)
    assert not any(math.isnan(v) for (v,) in conn.execute("SELECT time FROM runs"))


def test_planner_arena_views_build_on_it(tmp_path):
    """OMPL's own statistics script computes its views (what Planner Arena shows) on the file."""
    stats = pytest.importorskip("ompl._benchmark_statistics")
    out, db = tmp_path / "e", tmp_path / "runs.db"
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--samples", "200",
                 "--problems", "2", "--out", str(out), "--quiet", "--ompl-db", str(db)]) == 0
    stats.computeViews(str(db), False)
    best = sqlite3.connect(db).execute("SELECT plannerid, avg_solved FROM bestPlannerConfigs").fetchall()
    assert len(best) == 1 and best[0][1] == 1.0


def test_an_unwritable_database_path_is_refused_before_the_work(tmp_path, capsys):
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--samples", "50",
                 "--problems", "1", "--out", str(tmp_path / "e"), "--quiet", "--ompl-db",
                 str(tmp_path / "no" / "runs.db")]) == 2
    assert "--ompl-db: expected a file in an existing folder" in capsys.readouterr().err
    assert not (tmp_path / "e" / "results.csv").exists()
