"""The learned λ-mixture's fixed cost per problem: building the sampler (its decoder prepared for the
problem's condition, weights snapshotted) and drawing N = 1000 states, for the shipped models.

Usage::

    python benchmarks/bench_sampler_overhead.py
"""

from __future__ import annotations

import timeit


def main() -> int:
    from lsd.shipped import shipped_model_dir
    from lsd_envs.registration import make_env
    from wrappers.samplers import cached_model, make_sampler, set_decoder_threads

    set_decoder_threads(1)
    print("| model | hidden | build the sampler (ms) | build + sample(1000) (ms) |\n|---|---|---:|---:|")
    for env_id, name in (("lsd/Geometric2D-v0", "geometric2d"), ("lsd/NarrowPassage-v0", "narrow_passage")):
        model = cached_model(shipped_model_dir(name))[0]
        env = make_env(env_id)
        env.reset(seed=100003)
        base = env.unwrapped
        problem, y = base.problem, base.conditioning_vector()

        def build(problem=problem, model=model, y=y):
            return make_sampler("learned:0.5", problem, seed=1, model=model, conditioning=y)

        build().sample(1000)  # warm
        t_build = min(timeit.repeat(build, number=50, repeat=5)) / 50 * 1e3
        t_all = min(timeit.repeat(lambda: build().sample(1000), number=50, repeat=5)) / 50 * 1e3
        print(f"| {name} | {'-'.join(map(str, model.hidden))} | {t_build:.2f} | {t_all:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
