"""The chain experiment (the paper's Fig. 9): the 8-DoF kinematic chain in clutter, learned against uniform.

The paper's claim reads against time: "within approximately 25 ms, the performance of the learned
sampling approach exceeds the performance of the uniform sampling approach after 300 ms". We read it
as time-to-quality (:mod:`lsd.measures`): the median planning time uniform needs to be within 5% of
the reference on half the problems, over the time learned:0.5 needs, at least 300 / 25 = 12 (times
measured in one run, on one machine).

Example:
    >>> from lsd.experiments.chain import CHAIN
    >>> CHAIN.runs[0].samplers, CHAIN.runs[0].model
    (('uniform', 'hybrid', 'learned:0.5', 'learned:0.9'), 'chain8')
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
from matplotlib.figure import Figure

from lsd.experiments.base import (
    EVALUATION_SEED,
    Claim,
    Experiment,
    Run,
    all_of,
    evaluation,
    straddle,
    to_quality_text,
    versioned_env,
    versioned_model,
)
from lsd.measures import SOLVED_90, WITHIN_50, at_least, at_most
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


def _fast_beats_slow(rows_by_run) -> tuple[str, bool | None]:
    """Time-to-quality (within 5% on half the problems) of learned:0.5 against uniform at least 300 / 25 = 12;
    90% solved and learned:0.9 reported beside it."""
    ev = evaluation(rows_by_run, ["fmt"])
    need = UNIFORM_TIME_S / LEARNED_TIME_S
    text, est = to_quality_text(ev, "uniform", "learned:0.5", WITHIN_50, on_time=True)
    more = [to_quality_text(ev, "uniform", "learned:0.5", SOLVED_90, on_time=True)[0],
            "learned:0.9 " + to_quality_text(ev, "uniform", "learned:0.9", WITHIN_50, on_time=True)[0]]
    return f"{text}{straddle(est, need)}; " + "; ".join(more), at_least(est, need)


def _similar_gains(rows_by_run) -> tuple[str, bool | None]:
    """"Similar performance increases" per sample: learned:0.5's paired cost against uniform at most 1 at every N,
    and samples-to-quality (90% solved) at least 1 where the budgets can tell."""
    ev = evaluation(rows_by_run, ["fmt"])
    ns = [int(n) for n in ev.budgets["learned:0.5"] if ev.has("uniform", n)]
    paired = {n: ev.paired_cost("learned:0.5", "uniform", n) for n in ns}
    text, est = to_quality_text(ev, "uniform", "learned:0.5", SOLVED_90)
    parts = "; ".join(f"N = {n}: {e.text(3)}" for n, e in paired.items())
    by_quality = at_least(est, 1.0)  # None where both reach it at the first budget: the paired costs decide
    verdict = all_of([*(at_most(e, 1.0) for e in paired.values()), *([] if by_quality is None else [by_quality])])
    return f"paired cost learned:0.5 / uniform — {parts}; {text}", verdict


def _configurations(out: Path, quick: bool, env_version: str = "v0") -> Path:
    """Fig. 9a–b: a held-out problem with the start (red) and goal (blue) configurations, the learned samples'
    tip positions, and FMT*'s solution with learned:0.5 (configurations along it in orange)."""
    env = gym.make(versioned_env(ENV_ID, env_version))
    env.reset(seed=EVALUATION_SEED)
    base = env.unwrapped
    problem = base.problem
    model = str(shipped_model_dir(versioned_model("chain8", env_version)))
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


def _figures(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    return [_configurations(out, quick, env_version)]


CHAIN = Experiment(
    name="chain", figure="Fig. 9",
    summary="Chain8 (8-DoF kinematic chain among cubes: 10 on -v0; 20–30 within its reach, goal ball 0.1, non-trivial "
            "problems on -v1): learned λ = 0.5 and 0.9 against uniform and hybrid, FMT*.",
    runs=(Run("fmt", ENV_ID, ("uniform", "hybrid", *LEARNED), CHAIN_BUDGETS, "fmt", "chain8", quick_budgets=(50, 100)),),
    claims=(Claim("within approximately 25 ms, learned sampling exceeds uniform sampling after 300 ms", _fast_beats_slow),
            Claim("similar performance increases to the other systems (per sample: better cost, no fewer solved)",
                  _similar_gains)),
    figures=_figures,
    notes=("Times are `time_s` medians (sampling and decoding included, compilation never) on the machine that ran "
           "the rows, all in one run; the 25 ms / 300 ms pair is read as a time-to-quality of 12.",),
)
