import numpy as np
import pytest

from planners.core import box_world_problem
from planners.errors import InvalidInput
from planners.fmt import FMTStar
from planners.samplers import HybridSampler, MixtureSampler, UniformSampler


@pytest.fixture
def corridor():
    """A wall x in [0.4, 0.6] with a 0.1-wide gap y in [0.45, 0.55]."""
    return box_world_problem(([0, 0], [1, 1]), [([0.4, 0.0], [0.6, 0.45]), ([0.4, 0.55], [0.6, 1.0])],
                             [0.1, 0.5], [0.9, 0.5], 0.05)


def test_uniform_is_free_seeded_and_estimates_free_fraction(corridor):
    a = UniformSampler(corridor, rng=3).sample(2000)
    b = UniformSampler(corridor, rng=3).sample(2000)
    assert np.array_equal(a, b) and corridor.is_valid(a).all()
    s = UniformSampler(corridor, rng=0)
    s.sample(20000)
    assert abs(s.free_fraction - 0.82) < 0.01
    assert abs(a[:, 1].mean() - 0.5) < 0.05


def test_bridge_samples_lie_between_obstacles(corridor):
    s = HybridSampler(corridor, ratios=(0, 0, 1), sigma=0.1, rng=0)
    x = s.sample(400)
    assert corridor.is_valid(x).all() and np.all(s.last_kinds == 2)
    inside = (x[:, 0] >= 0.4) & (x[:, 0] <= 0.6) & (x[:, 1] >= 0.45) & (x[:, 1] <= 0.55)
    assert inside.mean() > 0.9  # the bridge test finds the gap; uniform puts ~2.4% there


def test_gaussian_samples_hug_obstacle_surfaces(corridor):
    s = HybridSampler(corridor, ratios=(0, 1, 0), sigma=0.03, rng=1)
    x = s.sample(400)
    dist = np.minimum(np.abs(x[:, 0] - 0.4), np.abs(x[:, 0] - 0.6))
    assert np.median(dist) < 0.05 and corridor.is_valid(x).all()


def test_hybrid_ratios_and_fallback_without_obstacles():
    empty = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    s = HybridSampler(empty, rng=0, max_rounds=3)
    x = s.sample(300)
    assert x.shape == (300, 2) and s.shortfall == 200  # no obstacle: Gaussian/bridge fall back to uniform
    with pytest.raises(InvalidInput, match="ratios"):
        HybridSampler(empty, ratios=(1, -1, 0))


@pytest.mark.parametrize("n,lam", [(100, 0.5), (101, 0.5), (7, 0.9), (1000, 0.0), (33, 1.0)])
def test_mixture_exact_counts(corridor, n, lam):
    learned = UniformSampler(corridor, rng=1)
    mix = MixtureSampler(learned, UniformSampler(corridor, rng=2), lam=lam, rng=0)
    x = mix.sample(n)
    k = int(np.floor(lam * n))
    assert x.shape == (n, 2) and mix.last_counts == (k, n - k) and mix.last_from_primary.sum() == k


def test_mixture_decay_and_reset(corridor):
    mix = MixtureSampler(UniformSampler(corridor), UniformSampler(corridor), lam=0.8, decay=0.5, lam_min=0.1)
    mix.reset(0)
    counts = [mix.sample(100) is not None and mix.last_counts[0] for _ in range(4)]
    assert counts == [80, 40, 20, 10]
    mix.reset(0)
    a = mix.sample(50)
    mix.reset(0)
    assert np.array_equal(a, mix.sample(50))
    with pytest.raises(InvalidInput, match="lam"):
        MixtureSampler(UniformSampler(corridor), UniformSampler(corridor), lam=1.5)


def test_planners_accept_any_sampler(corridor):
    for sampler in (HybridSampler(corridor), MixtureSampler(HybridSampler(corridor), UniformSampler(corridor))):
        r = FMTStar(corridor, sampler, seed=0).solve(n_samples=800)
        assert r.success


def test_the_radius_counts_only_the_uniform_share_of_a_mixture(wall_problem):
    """Paper, Sec. IV: the guarantees hold with n read as (1 − λ)N, the uniform samples."""
    uni = UniformSampler(wall_problem, rng=0)
    uni.sample(30)
    assert uni.coverage_samples == 30
    uni.reset(1)
    assert uni.coverage_samples == 0
    mix = MixtureSampler(UniformSampler(wall_problem, rng=1), UniformSampler(wall_problem, rng=2), lam=0.75)
    mix.reset(3)
    mix.sample(400)
    assert mix.coverage_samples == 100
    planner = FMTStar(wall_problem, mix, seed=4)
    result = planner.solve(400)
    fixed = result.n_used - 400
    free = planner._free_measure()
    assert result.info["radius"] == pytest.approx(planner.connection_radius(100 + fixed, free))
    assert result.info["radius"] > planner.connection_radius(400 + fixed, free)
    # all-learned (λ = 1) has no uniform share: every state counts
    only = MixtureSampler(UniformSampler(wall_problem, rng=1), UniformSampler(wall_problem, rng=2), lam=1.0)
    r1 = FMTStar(wall_problem, only, seed=4).solve(400)
    assert r1.info["radius"] == pytest.approx(planner.connection_radius(400 + fixed, free), rel=0.05)
