"""Crowding: FMT* with learned samples, density-adapted neighbourhoods against full ones and uniform (issue 16).

On each held-out problem (the evaluation's seeds, 100000 on; training used 0-9999) and at each N,
three configurations run back to back with the evaluation's sampler seeds, so machine load
falls on all of them alike:

* ``uniform``: uniform samples (the graph is the same with or without ``local_radius``);
* ``full``: ``learned:λ`` with every edge within the (1 − λ)N radius (``local_radius=False``);
* ``local``: ``learned:λ`` with density-adapted neighbourhoods (``local_radius=True``);
* ``reach W`` (with ``--core-reach W ...``): ``local`` with ``core_reach=W``.

Written: success, mean normalized cost (cost / the best any run found on that problem), the paired
cost ratio local / full on problems both solve, median time (sampling included, as in the
evaluation) and its ratio to uniform's, the median time without sampling, and the mean out-degree.
``--lambdas`` adds a λ sweep at one N (``full`` and ``local`` for each λ).

Usage:
    python benchmarks/bench_crowding.py --env lsd/NarrowPassage-v0 --model narrow_passage \\
        --samples 200 500 1000 2000 --problems 50 --out benchmarks/results/crowding_np.md
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np


def run_one(problem, base, spec, model, seed, n, local, core_reach=0.0):
    from planners.fmt import FMTStar
    from wrappers.samplers import make_sampler

    sampler = make_sampler(spec, problem, seed=seed, model=model,
                           conditioning=base.conditioning_vector() if spec.startswith("learned") else None)
    r = FMTStar(problem, sampler, seed=seed, local_radius=local, core_reach=core_reach).solve(n_samples=n)
    return {"success": bool(r.success), "cost": float(r.cost) if r.success else None, "time_s": r.time_s,
            "sampling_s": r.info["time_split"]["sampling_s"], "degree": r.info["n_edges"] / r.n_used}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="lsd/NarrowPassage-v0")
    parser.add_argument("--model", default="narrow_passage", help="a shipped model's name")
    parser.add_argument("--samples", type=int, nargs="+", default=[200, 500, 1000, 2000])
    parser.add_argument("--problems", type=int, default=50)
    parser.add_argument("--first-seed", type=int, default=100_000)
    parser.add_argument("--lam", type=float, default=0.5)
    parser.add_argument("--lambdas", type=float, nargs="*", default=[], help="λ sweep at --sweep-n")
    parser.add_argument("--sweep-n", type=int, default=1000)
    parser.add_argument("--sweep-problems", type=int, default=20)
    parser.add_argument("--out", default="benchmarks/results/crowding.md")
    parser.add_argument("--json", default=None)
    parser.add_argument("--core-reach", type=float, nargs="*", default=[],
                        help="also run local radii with these core_reach values (configs 'reach W')")
    args = parser.parse_args(argv)

    from lsd.seeding import evaluation_run_seed
    from lsd.shipped import shipped_model_dir
    from lsd_envs.registration import make_env
    from wrappers.samplers import cached_model, set_decoder_threads

    set_decoder_threads(1)
    model = cached_model(shipped_model_dir(args.model))[0]
    env = make_env(args.env)
    env.reset(seed=10_000)
    run_one(env.unwrapped.problem, env.unwrapped, f"learned:{args.lam:g}", model, 0, 200, True)  # compile, load
    learned = f"learned:{args.lam:g}"
    configs = [("uniform", "uniform", False, 0.0), ("full", learned, False, 0.0), ("local", learned, True, 0.0)]
    configs += [(f"reach {w:g}", learned, True, w) for w in args.core_reach]
    rows, load = [], [os.getloadavg()[0]]
    t0 = time.perf_counter()
    for p in range(args.problems):
        seed = args.first_seed + p
        env.reset(seed=seed)
        base = env.unwrapped
        for j, n in enumerate(args.samples):
            run_seed = evaluation_run_seed(seed, j)
            for name, spec, local, reach in configs:
                rows.append({"problem": seed, "n": n, "config": name,
                             **run_one(base.problem, base, spec, model, run_seed, n, local, reach)})
        load.append(os.getloadavg()[0])
    sweep = []
    for p in range(args.sweep_problems if args.lambdas else 0):
        seed = args.first_seed + p
        env.reset(seed=seed)
        base = env.unwrapped
        for lam in args.lambdas:
            for name, local in (("full", False), ("local", True)):
                sweep.append({"problem": seed, "lam": lam, "config": name,
                              **run_one(base.problem, base, f"learned:{lam:g}", model,
                                        evaluation_run_seed(seed, 0), args.sweep_n, local)})
        load.append(os.getloadavg()[0])
    wall = time.perf_counter() - t0

    best = {}
    for r in rows:
        if r["success"]:
            best[r["problem"]] = min(best.get(r["problem"], np.inf), r["cost"])
    lines = [f"Command: `python {' '.join(sys.argv)}`", "",
             f"{args.problems} problems (seeds {args.first_seed}–{args.first_seed + args.problems - 1}), "
             f"{wall:.1f} s; 1-min load average during the run: {min(load):.1f}–{max(load):.1f} "
             f"(median {np.median(load):.1f}) on {os.cpu_count()} cores.", "",
             "| N | config | success | normalized cost (mean ± std, solved) | local / full cost (paired: mean, max) "
             "| median time (ms) | × uniform | median time less sampling (ms) | mean out-degree |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for n in args.samples:
        med_uniform = np.median([r["time_s"] for r in rows if r["n"] == n and r["config"] == "uniform"])
        by = {c[0]: {r["problem"]: r for r in rows if r["n"] == n and r["config"] == c[0]} for c in configs}
        for name, *_ in configs:
            rs = list(by[name].values())
            norm = [r["cost"] / best[r["problem"]] for r in rs if r["success"]]
            paired = ""
            if name not in ("uniform", "full"):
                ratio = [r["cost"] / by["full"][p]["cost"] for p, r in by[name].items()
                         if r["success"] and by["full"][p]["success"]]
                paired = f"{np.mean(ratio):.4f}, {np.max(ratio):.3f}" if ratio else "–"
            med = np.median([r["time_s"] for r in rs])
            less = np.median([r["time_s"] - r["sampling_s"] for r in rs])
            lines.append(f"| {n} | {name} | {np.mean([r['success'] for r in rs]):.2f} | "
                         f"{np.mean(norm):.3f} ± {np.std(norm):.3f} | {paired} | {1e3 * med:.1f} | "
                         f"{med / med_uniform:.2f} | {1e3 * less:.1f} | {np.mean([r['degree'] for r in rs]):.0f} |")
    if sweep:
        lines += ["", f"λ sweep at N = {args.sweep_n}, {args.sweep_problems} problems (seeds {args.first_seed} on):", "",
                  "| λ | success full / local | local / full cost (paired mean) | median time full (ms) "
                  "| median time local (ms) | out-degree full / local |", "|---:|---:|---:|---:|---:|---:|"]
        for lam in args.lambdas:
            f = {r["problem"]: r for r in sweep if r["lam"] == lam and r["config"] == "full"}
            lo = {r["problem"]: r for r in sweep if r["lam"] == lam and r["config"] == "local"}
            ratio = [lo[p]["cost"] / f[p]["cost"] for p in f if f[p]["success"] and lo[p]["success"]]
            lines.append(f"| {lam:g} | {np.mean([r['success'] for r in f.values()]):.2f} / "
                         f"{np.mean([r['success'] for r in lo.values()]):.2f} | "
                         f"{np.mean(ratio) if ratio else float('nan'):.4f} | "
                         f"{1e3 * np.median([r['time_s'] for r in f.values()]):.1f} | "
                         f"{1e3 * np.median([r['time_s'] for r in lo.values()]):.1f} | "
                         f"{np.mean([r['degree'] for r in f.values()]):.0f} / "
                         f"{np.mean([r['degree'] for r in lo.values()]):.0f} |")
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "sweep": sweep}))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
