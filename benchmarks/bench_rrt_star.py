"""Our RRT* (plain and informed) against OMPL's RRTstar and InformedRRTstar at fixed time budgets, in one run.

Problem ``s`` of dimension ``d`` is ``random_box_world(d, np.random.default_rng(s))`` (the
problems of ``lsd/Geometric{2,3}D-v0`` and of ``bench_planners.py``). For every (d, budget,
problem) the four planners run back to back, in an order that rotates with the problem, so
load on the machine hits them alike. Every path is judged by our code (:func:`run_ours`,
:func:`run_ompl` of ``bench_planners``): cost = Euclidean length of the waypoints, and the
exact segment-box test says whether it clips a box. Tables report the mean cost over the
problems every planner solved, once counting every path and once counting a clipped path as
not solved ("valid" columns). Timings are wall clock around ``solve``; our planner runs once
untimed first (numba compilation).

Usage::

    python benchmarks/bench_rrt_star.py --problems 20 --dims 2 3 --budgets 0.1 0.5 2 \\
        --out benchmarks/results/rrt_star.json --markdown benchmarks/results/rrt_star.md
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.bench_planners import fmt_num, guarded, machine_info, run_ompl, run_ours  # noqa: E402
from lsd_envs.worlds.box_world import random_box_world  # noqa: E402
from lsd_envs.worlds.problem_io import write_json_atomic  # noqa: E402
from planners.rrt_star import RRTStar  # noqa: E402

PLANNERS = ("RRTStar", "InformedRRTStar", "RRTstar", "InformedRRTstar")  # ours (plain, informed), then OMPL's
#: Our arms and their planner arguments; the others are OMPL's planners of those names.
OURS = {"RRTStar": {}, "InformedRRTStar": {"informed": True}}


def run_one(name, spec, problem, seed, budget, checker):
    if name in OURS:
        return guarded(run_ours, RRTStar, problem, spec, seed, OURS[name], time_limit=budget)
    return guarded(run_ompl, spec, name, seed, checker, time_limit=budget)


def table(runs: list[dict], dims, budgets) -> list[dict]:
    """One row per (d, budget, planner): success, valid, mean cost over the problems all four solved."""
    rows = []
    for d in dims:
        for t in budgets:
            cell = {p: {r["seed"]: r for r in runs if r["dim"] == d and r["budget"] == t and r["planner"] == p}
                    for p in PLANNERS}
            seeds = sorted(set.intersection(*(set(c) for c in cell.values())))
            both = [s for s in seeds if all(cell[p][s]["success"] for p in PLANNERS)]
            valid = [s for s in both if not any(cell[p][s]["clipped"] for p in PLANNERS)]
            ours = {s: cell["RRTStar"][s]["cost"] for s in both}
            informed = {s: cell["InformedRRTStar"][s]["cost"] for s in both}
            for p in PLANNERS:
                c = cell[p]
                costs = [c[s]["cost"] for s in both]
                vcosts = [c[s]["cost"] for s in valid]
                rows.append({
                    "dim": d, "budget": t, "planner": p, "runs": len(c),
                    "solved": sum(r["success"] for r in c.values()),
                    "valid": sum(r["success"] and not r["clipped"] for r in c.values()),
                    "all_solved": len(both), "mean_cost": float(np.mean(costs)) if costs else math.nan,
                    "all_valid": len(valid), "mean_cost_valid": float(np.mean(vcosts)) if vcosts else math.nan,
                    "ours_wins": sum(ours[s] < c[s]["cost"] - 1e-9 for s in both) if p != "RRTStar" else None,
                    "informed_wins": (sum(informed[s] < c[s]["cost"] - 1e-9 for s in both)
                                      if p not in OURS else None),
                    "median_time_s": float(np.median([r["time_s"] for r in c.values()])),
                    "median_samples": (float(np.median([r.get("n_samples", 0) for r in c.values()]))
                                       if p in OURS else None)})
    return rows


def render(meta: dict, rows: list[dict]) -> str:
    lines = [f"Command: `{meta['command']}`", "",
             f"Machine: {meta['machine'].get('Model name', '?')}, {meta['machine'].get('cpu_count')} CPUs, "
             f"OMPL {meta['machine']['ompl']}; load average before/after {meta['load_before']:.2f} / "
             f"{meta['load_after']:.2f}; {meta['elapsed_s']:.0f} s.", "",
             "| d | budget s | planner | solved | valid (no clip) | mean cost (all solved) | ratio to ours | "
             "mean cost (all valid) | ratio to ours | ours cheaper | ours informed cheaper | median s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ours = {(r["dim"], r["budget"]): r for r in rows if r["planner"] == "RRTStar"}
    for r in rows:
        o = ours[(r["dim"], r["budget"])]
        ratio = r["mean_cost"] / o["mean_cost"] if o["mean_cost"] > 0 else math.nan
        vratio = r["mean_cost_valid"] / o["mean_cost_valid"] if o["mean_cost_valid"] > 0 else math.nan
        wins = "—" if r["ours_wins"] is None else f"{r['ours_wins']}/{r['all_solved']}"
        iwins = "—" if r["informed_wins"] is None else f"{r['informed_wins']}/{r['all_solved']}"
        name = r["planner"] + (" (ours)" if r["planner"] in OURS else " (OMPL)")
        lines.append(f"| {r['dim']} | {r['budget']} | {name} | {r['solved']}/{r['runs']} | {r['valid']}/{r['runs']} | "
                     f"{fmt_num(r['mean_cost'])} ({r['all_solved']}) | {fmt_num(ratio, 3)} | "
                     f"{fmt_num(r['mean_cost_valid'])} ({r['all_valid']}) | {fmt_num(vratio, 3)} | {wins} | {iwins} | "
                     f"{fmt_num(r['median_time_s'], 3)} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problems", type=int, default=20, help="problems per dimension (seeds 0..N-1)")
    parser.add_argument("--dims", type=int, nargs="+", default=[2, 3])
    parser.add_argument("--budgets", type=float, nargs="+", default=[0.1, 0.5, 2.0])
    parser.add_argument("--checker", choices=["python", "numpy"], default="python")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "rrt_star.json")
    parser.add_argument("--markdown", type=Path, default=ROOT / "benchmarks" / "results" / "rrt_star.md")
    args = parser.parse_args(argv)
    command = "python " + " ".join(shlex.quote(a) for a in [sys.argv[0]] + list(sys.argv[1:] if argv is None else argv))
    t_start, load_before = time.perf_counter(), os.getloadavg()[0]
    specs = {(d, s): random_box_world(d, np.random.default_rng(s)) for d in args.dims for s in range(args.problems)}
    problems = {k: spec.to_problem() for k, spec in specs.items()}
    for d in args.dims:  # warm-up: compilation, OMPL's first import
        for name in PLANNERS:
            run_one(name, specs[(d, 0)], problems[(d, 0)], 0, 0.05, args.checker)
    runs = []
    for d in args.dims:
        for t in args.budgets:
            for s in range(args.problems):
                for j in range(len(PLANNERS)):
                    name = PLANNERS[(s + j) % len(PLANNERS)]
                    rec = run_one(name, specs[(d, s)], problems[(d, s)], s, t, args.checker)
                    rec.update(dim=d, budget=t, seed=s, planner=name, order=j)
                    rec.pop("traceback", None)
                    runs.append(rec)
            print(f"d={d} budget={t}: done", flush=True)
    rows = table(runs, args.dims, args.budgets)
    meta = {"command": command, "machine": machine_info(), "load_before": load_before,
            "load_after": os.getloadavg()[0], "elapsed_s": time.perf_counter() - t_start}
    clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in runs]
    write_json_atomic(args.out, {"meta": meta, "rows": rows, "runs": clean})
    args.markdown.parent.mkdir(parents=True, exist_ok=True)
    args.markdown.write_text(render(meta, rows))
    print(render(meta, rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
