"""The chain experiment (the paper's Fig. 9): the 8-DoF kinematic chain in clutter, learned against uniform.

The paper's claim reads against time: "within approximately 25 ms, the performance of the learned
sampling approach exceeds the performance of the uniform sampling approach after 300 ms". We measure
it the same way: each learned mixture at its smallest budget (its median planning time stated) against
uniform at the first budget whose median planning time reaches 300 ms, in success and normalized cost.

Example:
    >>> from lsd.experiments.chain import CHAIN
    >>> CHAIN.runs[0].samplers, CHAIN.runs[0].model
    (('uniform', 'hybrid', 'learned:0.5', 'learned:0.9'), 'chain8')
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
from matplotlib.figure import Figure

from lsd.experiments.base import EVALUATION_SEED, Claim, Experiment, Run, median_time, number, table
from lsd.shipped import shipped_model_dir
from lsd_envs.render import draw_scene
from planners.registry import planner_class
from wrappers.samplers import make_sampler

__all__ = ["CHAIN", "CHAIN_BUDGETS"]

ENV_ID = "lsd/Chain8-v0"
CHAIN_BUDGETS = (50, 100, 200, 500, 1000)
LEARNED = ("learned:0.5", "learned:0.9")
#: the paper's two times: learned "within approximately 25 ms", uniform "after 300 ms"
LEARNED_TIME_S, UNIFORM_TIME_S = 0.025, 0.300


def _uniform_reference(rows) -> int | None:
    """The first budget at which uniform's median planning time reaches 300 ms (None: it never does)."""
    for n in sorted(table(rows, "uniform", "success")):
        if median_time(rows, "uniform", n) >= UNIFORM_TIME_S:
            return n
    return None


def _fast_beats_slow(rows_by_run) -> tuple[str, bool | None]:
    """Some learned mixture at its smallest N (stated median time, the paper's ~25 ms) solves at least as many
    problems as uniform at its first N taking >= 300 ms, with a lower mean normalized cost."""
    rows = rows_by_run["fmt"]
    nu = _uniform_reference(rows)
    if nu is None:
        return "uniform never takes 300 ms at these budgets", None
    us, uc = table(rows, "uniform", "success")[nu], table(rows, "uniform", "cost")[nu]
    parts, verdict = [], False
    for spec in LEARNED:
        n = min(table(rows, spec, "success"))
        ls, lc = table(rows, spec, "success")[n], table(rows, spec, "cost")[n]
        parts.append(f"{spec} at N = {n} ({1e3 * median_time(rows, spec, n):.0f} ms): {ls:.0%} solved, {number(lc)}")
        verdict = verdict or (ls >= us and math.isfinite(lc) and lc < uc)
    text = "; ".join(parts) + (f" — uniform at N = {nu} ({1e3 * median_time(rows, 'uniform', nu):.0f} ms): "
                               f"{us:.0%} solved, {number(uc)} (normalized cost, solved problems)")
    return text, bool(verdict)


def _similar_gains(rows_by_run) -> tuple[str, bool | None]:
    """"Similar performance increases" per sample: learned:0.5 no costlier than uniform at every N, and
    solving no fewer problems (within 2 points)."""
    rows = rows_by_run["fmt"]
    ls, lc = table(rows, "learned:0.5", "success"), table(rows, "learned:0.5", "cost")
    us, uc = table(rows, "uniform", "success"), table(rows, "uniform", "cost")
    text = "; ".join(f"N = {n}: {ls[n]:.0%} / {number(lc[n])} vs {us[n]:.0%} / {number(uc[n])}" for n in sorted(ls))
    ok = all(ls[n] >= us[n] - 0.02 and lc[n] <= uc[n] for n in ls)
    return f"learned:0.5 vs uniform (solved / normalized cost) — {text}", bool(ok)


def _configurations(out: Path, quick: bool) -> Path:
    """Fig. 9a–b: a held-out problem with the start (red) and goal (blue) configurations, the learned samples'
    tip positions, and FMT*'s solution with learned:0.5 (configurations along it in orange)."""
    env = gym.make(ENV_ID)
    env.reset(seed=EVALUATION_SEED)
    base = env.unwrapped
    problem = base.problem
    model = str(shipped_model_dir("chain8"))
    samples = make_sampler("learned:1", problem, seed=0, model=model,
                           conditioning=base.conditioning_vector()).sample(100 if quick else 400)
    mixture = make_sampler("learned:0.5", problem, seed=1, model=model, conditioning=base.conditioning_vector())
    result = planner_class("fmt")(problem, mixture, seed=1).solve(n_samples=100 if quick else 500)
    fig = Figure(figsize=(10, 4.8), dpi=100)
    ax1 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    draw_scene(ax1, problem, samples=samples, title=f"problem {EVALUATION_SEED}: learned samples (tips, green)")
    draw_scene(ax2, problem, path=result.path if result.success else None,
               title="FMT*, learned:0.5: " + (f"cost {result.cost:.3f}" if result.success else "not solved"))
    fig.tight_layout()
    path = Path(out) / "chain_solution.png"
    fig.savefig(path)
    return path


def _figures(out: Path, rows_by_run, quick: bool) -> list[Path]:
    return [_configurations(out, quick)]


CHAIN = Experiment(
    name="chain", figure="Fig. 9",
    summary="Chain8 (8-DoF kinematic chain among 10 cubes): learned λ = 0.5 and 0.9 against uniform and hybrid, FMT*.",
    runs=(Run("fmt", ENV_ID, ("uniform", "hybrid", *LEARNED), CHAIN_BUDGETS, "fmt", "chain8", quick_budgets=(50, 100)),),
    claims=(Claim("within approximately 25 ms, learned sampling exceeds uniform sampling after 300 ms", _fast_beats_slow),
            Claim("similar performance increases to the other systems (per sample: better cost, no fewer solved)",
                  _similar_gains)),
    figures=_figures,
    notes=("Times are `time_s` medians (sampling and decoding included, compilation never) on the machine that ran "
           "the rows; the 25 ms / 300 ms pair is read at the budgets nearest those times.",),
)
