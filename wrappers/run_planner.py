"""``plan(env, ...)``: run a planner on the current problem of a (wrapped) env, recorded.

The sampler is the env's learned sampler when a :class:`LearnedSampling` is in
the stack (unless one is given), else uniform; a :class:`PlanningStats` in the
stack records the run.

Example:
    >>> import gymnasium as gym, lsd_envs
    >>> from wrappers.planning_stats import PlanningStats
    >>> from wrappers.run_planner import plan
    >>> env = PlanningStats(gym.make("lsd/Geometric2D-v0"))
    >>> _ = env.reset(seed=0)
    >>> result = plan(env, "fmt", n_samples=500, seed=0)
    >>> result.success, env.get_wrapper_attr("planning_records")[-1]["source"]
    (True, 'fmt:uniform')
"""

from __future__ import annotations

from planners.errors import InvalidInput
from planners.registry import planner_class
from planners.result import PlanResult
from planners.samplers import UniformSampler


def _wrapper_attr(env, name):
    try:
        return env.get_wrapper_attr(name)
    except AttributeError:
        return None


def plan(env, planner: str = "fmt", n_samples: int | None = 1000, time_limit: float | None = None, sampler=None,
         seed: int = 0, **planner_kwargs) -> PlanResult:
    """Solve the env's current problem with ``planner`` (a name of :data:`planners.registry.PLANNERS`)."""
    problem = env.unwrapped.problem
    if problem is None:
        raise InvalidInput("env", "an env after reset()", "no problem drawn")
    label = type(sampler).__name__
    if sampler is None:
        make = _wrapper_attr(env, "sampler")
        if callable(make):
            sampler, label = make(seed=seed), f"learned:{_wrapper_attr(env, 'lam')}"
        else:
            sampler, label = UniformSampler(problem, rng=seed), "uniform"
    result = planner_class(planner)(problem, sampler, seed=seed, **planner_kwargs).solve(n_samples=n_samples,
                                                                                         time_limit=time_limit)
    record = _wrapper_attr(env, "record_plan")
    if callable(record):
        record(result, f"{planner}:{label}")
    return result
