"""The main demo: shipped learned samplers against uniform sampling on fresh problems (``lsd demo``).

For each model of :data:`DEMO_MODELS` (the shipped models of :data:`lsd.shipped.SHIPPED`, one per
system, and the lane change's ``lane_change``, trained on the scripted drivers of :mod:`lsd.drivers`, once
it ships), FMT* runs with uniform samples and with the learned λ = 0.5 mixture on problems
never used for training (seeds from 1,000,000 on), at several sample budgets;
the shipped RL policy for the same env (:mod:`lsd.rl.shipped`) adds one rollout
row per problem (``rl:<algo>``, N = 0).
Writes, under ``out``: per env ``results.csv``, ``summary.md`` and
``convergence.png``; ``summary.md`` with both tables; ``learned_samples.png``
(FMT* trees with uniform and with learned samples on one problem per env, as
the paper's Fig. 1). A few minutes on 2 CPU cores with the defaults.

Example:
    >>> from lsd.demo import draw_learned_samples
    >>> from lsd.shipped import shipped_model_dir
    >>> fig = draw_learned_samples([("lsd/Geometric2D-v0", shipped_model_dir("geometric2d"))], n=100)
    >>> len(fig.axes)
    2
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure

from lsd.evaluate import EvalConfig, run_evaluation
from lsd.outputs import check_output_dir
from lsd.results import summary_markdown
from lsd.rl.shipped import shipped_policy_dir
from lsd.shipped import MODELS, SHIPPED, shipped_model_dir
from lsd_envs.render import draw_problem
from planners.errors import InvalidInput
from planners.fmt import FMTStar
from planners.samplers import UniformSampler
from wrappers.learned_sampling import LearnedSampling

__all__ = ["DEMO_MODELS", "FIRST_SEED", "draw_learned_samples", "run_demo"]

FIRST_SEED = 1_000_000
#: the models the demo covers: name -> env id (the lane change's model where it ships)
DEMO_MODELS = {**SHIPPED, **{name: MODELS[name] for name in ("lane_change",) if name in MODELS}}


def run_demo(out, *, models=None, names=tuple(DEMO_MODELS), problems: int = 20,
             budgets=(50, 100, 200, 500, 1000), workers: int = 2, progress: bool = True) -> str:
    """Run the demo into ``out``; returns the summary's markdown.

    Args:
        out: output folder.
        models: folder of models named as :data:`DEMO_MODELS` (default: the shipped ones).
        names: which of them.
        problems: problems per env.
        budgets: sample budgets.
        workers: worker processes.
        progress: show progress bars.
    """
    out = check_output_dir(out, "out")
    unknown = [name for name in names if name not in DEMO_MODELS]
    if unknown:
        raise InvalidInput("names", f"models of the demo ({', '.join(DEMO_MODELS)})", ", ".join(unknown))
    dirs = {name: shipped_model_dir(name, models) for name in names}
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    for name, model_dir in dirs.items():
        env_id = DEMO_MODELS[name]
        policy = shipped_policy_dir(name, models)  # the shipped RL policy's rollout rows (lsd.rl)
        config = EvalConfig(env_id=env_id, samplers=["uniform", "learned:0.5"], budgets=list(budgets),
                            problems=problems, first_seed=FIRST_SEED, model=str(model_dir), workers=workers,
                            out=str(out / name), rl=[str(policy)] if policy is not None else [])
        rows = run_evaluation(config, progress=progress, overwrite=True)
        sections.append(f"## {env_id}\n\n" + summary_markdown(rows, config) + f"\n![convergence]({name}/convergence.png)\n")
    draw_learned_samples([(DEMO_MODELS[n], d) for n, d in dirs.items()], path=out / "learned_samples.png")
    text = "# lsd demo: learned vs uniform sampling (FMT*)\n\n" + "\n".join(sections) + "\n![samples](learned_samples.png)\n"
    (out / "summary.md").write_text(text)
    return text


def draw_learned_samples(items, path=None, n: int = 300, seed: int = FIRST_SEED + 7) -> Figure:
    """FMT* trees with uniform samples (left) and the learned λ = 0.5 mixture (right), one row per env.

    Args:
        items: ``(env_id, model_dir)`` pairs.
        path: also write the figure here.
        n: samples per tree.
        seed: the problem's seed.

    Returns:
        The figure (drawn without pyplot: the backend is left as it is).
    """
    fig = Figure(figsize=(8, 4 * len(items)), dpi=100)
    axes = fig.subplots(len(items), 2, squeeze=False)
    for row, (env_id, model_dir) in enumerate(items):
        env = LearnedSampling(gym.make(env_id), str(model_dir), lam=0.5)
        env.reset(seed=seed)
        problem = env.unwrapped.problem
        for col, (label, sampler) in enumerate((("uniform", UniformSampler(problem, rng=0)),
                                                ("learned (λ=0.5)", env.get_wrapper_attr("sampler")(seed=0)))):
            result = FMTStar(problem, sampler, seed=0).solve(n_samples=n)
            nodes, parent = result.info["nodes"], result.info["parent"]
            child = np.flatnonzero(parent >= 0)
            tree = np.stack([nodes[parent[child]], nodes[child]], axis=1)
            path_points = problem.connection.path_states(result.path, 0.01) if result.success else None
            outcome = f"cost {result.cost:.3f}" if result.success else "not solved"
            draw_problem(axes[row, col], problem, samples=nodes, tree=tree, path=result.path, path_points=path_points,
                         title=f"{env_id.split('/')[1]}: {label}, N={n}: {outcome}",
                         sample_color="tab:green" if col == 0 else "tab:red")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig
