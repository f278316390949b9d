"""An evaluation's runs as OMPL's benchmark database, so Planner Arena opens them directly.

The schema is the one OMPL's ``ompl_benchmark_statistics.py`` writes (and Planner
Arena reads): tables ``experiments``, ``plannerConfigs``, ``runs`` (one column per
run property), ``progress`` and ``enums``. One evaluation is one experiment; each
sampler at each budget is one planner configuration (name ``"FMT* learned:0.5"``,
settings ``n_samples = 500``), so Planner Arena compares samplers at equal budgets;
each problem is one run, with OMPL's usual ``time``, ``solved`` and ``best_cost``
beside lsd's own columns. The file is written to a temporary name and moved into
place.

Example:
    >>> import os, sqlite3, tempfile
    >>> from lsd.ompl_db import write_ompl_db
    >>> rows = [{"problem": 0, "sampler": "uniform", "n_samples": 100, "success": True, "cost": 1.2,
    ...          "time_s": 0.01, "collision_checks": 90, "normalized_cost": 1.0, "planner": "fmt", "seed": 0,
    ...          "status": "solved", "n_used": 102, "rejection_rate": float("nan")}]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "runs.db")
    ...     _ = write_ompl_db(path, rows, {"env_id": "lsd/Geometric2D-v0", "planner": "fmt"})
    ...     sqlite3.connect(path).execute("SELECT solved, best_cost FROM runs").fetchall()
    [(1, 1.2)]
"""

from __future__ import annotations

import json
import math
import os
import platform
import secrets
import socket
import sqlite3
import time
from pathlib import Path

from planners.result import Status

__all__ = ["RUN_COLUMNS", "write_ompl_db"]

#: the runs table's property columns: (column, SQL type, results.csv key)
RUN_COLUMNS = (
    ("time", "REAL", "time_s"),
    ("solved", "BOOLEAN", "success"),
    ("best_cost", "REAL", "cost"),
    ("normalized_cost", "REAL", "normalized_cost"),
    ("collision_checks", "INTEGER", "collision_checks"),
    ("graph_states", "INTEGER", "n_used"),
    ("status", "ENUM", "status"),
    ("problem", "INTEGER", "problem"),
    ("seed", "INTEGER", "seed"),
    ("rejection_rate", "REAL", "rejection_rate"),
)
_STATUSES = [s.value for s in Status]

_SCHEMA = """
CREATE TABLE experiments (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL, timelimit REAL,
    memorylimit REAL, runcount INTEGER, version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT, date DATETIME,
    seed VARCHAR(24), setup TEXT);
CREATE TABLE plannerConfigs (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE enums (name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER, {columns},
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE progress (runid INTEGER, time REAL, best_cost REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""


def _value(key: str, value):
    if key == "status":
        return _STATUSES.index(value) if value in _STATUSES else None
    if key == "success":
        return int(bool(value))
    if isinstance(value, float) and not math.isfinite(value):
        return None  # OMPL stores nan and inf as NULL
    return value


def _planner_label(planner: str) -> str:
    return planner.upper() + "*"


def write_ompl_db(path, rows: list[dict], record: dict) -> Path:
    """Write ``rows`` (results.csv rows) of one evaluation (``record``: its eval_config) as an OMPL database.

    Args:
        path: the ``.db`` file (replaced if it exists).
        rows: the evaluation's rows (:data:`lsd.results.COLUMNS`).
        record: what defines the evaluation (``EvalConfig.record()``): ``env_id``, ``planner``, ...

    Returns:
        The path written.
    """
    path = Path(path)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    conn = sqlite3.connect(tmp)
    try:
        columns = ", ".join(f"{name} {kind}" for name, kind, _ in RUN_COLUMNS)
        conn.executescript(_SCHEMA.format(columns=columns))
        conn.executemany("INSERT INTO enums VALUES (?, ?, ?)", [("status", i, s) for i, s in enumerate(_STATUSES)])
        from lsd.dataset_format import software_versions

        planner = record.get("planner", rows[0]["planner"] if rows else "fmt")
        cur = conn.execute(
            "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, version, hostname, cpuinfo, "
            "date, seed, setup) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (f"lsd evaluate {record.get('env_id')} ({_planner_label(planner)})",
             float(sum(r["time_s"] for r in rows)), float(record.get("time_limit") or 0.0), 0.0,
             len({r["problem"] for r in rows}), f"lsd {software_versions().get('lsd') or '0.0.0'}",
             socket.gethostname(), platform.processor() or platform.machine(),
             time.strftime("%Y-%m-%d %H:%M:%S"), str(record.get("first_seed", 0)),
             json.dumps(record, sort_keys=True, default=str)))
        experiment = cur.lastrowid
        configs: dict[tuple, int] = {}
        for row in rows:
            key = (row["sampler"], int(row["n_samples"]))
            if key not in configs:
                cur = conn.execute("INSERT INTO plannerConfigs (name, settings) VALUES (?, ?)",
                                   (f"{_planner_label(row['planner'])} {row['sampler']}",
                                    f"n_samples = {key[1]};sampler = {row['sampler']};"))
                configs[key] = cur.lastrowid
            names = ", ".join(name for name, _, _ in RUN_COLUMNS)
            marks = ", ".join("?" for _ in RUN_COLUMNS)
            cur = conn.execute(f"INSERT INTO runs (experimentid, plannerid, {names}) VALUES (?, ?, {marks})",
                               (experiment, configs[key], *(_value(k, row.get(k)) for _, _, k in RUN_COLUMNS)))
            conn.execute("INSERT INTO progress (runid, time, best_cost) VALUES (?, ?, ?)",
                         (cur.lastrowid, float(row["time_s"]), _value("cost", row.get("cost"))))
        conn.commit()
        conn.close()
        os.replace(tmp, path)
    except BaseException:
        conn.close()
        tmp.unlink(missing_ok=True)
        raise
    return path
