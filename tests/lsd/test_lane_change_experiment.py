"""The lane-change experiment's measures, claims and figures, on states whose answers are known.

(The quick form through ``lsd experiment`` runs in tests/lsd/test_experiments.py once the model ships.)
"""

from __future__ import annotations

import numpy as np
import pytest

from lsd.experiments import lane_change as lc
from lsd_envs.worlds.lane_change import CAR_LENGTH, CAR_WIDTH, LaneChangeValidity, lane_centers


def _side_by_side(dx, dy):
    """Both cars heading along the road (ψ = 0) at 30 m/s, blue ``dx`` ahead and ``dy`` to the left of red."""
    s = np.zeros((len(dx), 12))
    s[:, [4, 6]] = 30.0
    s[:, 0], s[:, 1] = 100.0, 1.875
    s[:, 2], s[:, 3] = 100.0 + dx, 1.875 + dy
    return s


def test_overlap_free_is_the_rectangles_overlap_whatever_the_road():
    """Aligned rectangles overlap exactly when |Δx| < length and |Δy| < width; the road test plays no part."""
    rng = np.random.default_rng(0)
    dx, dy = rng.uniform(-8, 8, 4000), rng.uniform(-3, 3, 4000)
    s = _side_by_side(dx, dy)
    truth = ~((np.abs(dx) < CAR_LENGTH) & (np.abs(dy) < CAR_WIDTH))
    margin = (np.abs(np.abs(dx) - CAR_LENGTH) > 1e-9) & (np.abs(np.abs(dy) - CAR_WIDTH) > 1e-9)
    np.testing.assert_array_equal(lc.overlap_free(s)[margin], truth[margin])
    assert not LaneChangeValidity().geometry_valid(s[dy < -1.0]).any()      # blue off the road: invalid...
    assert lc.overlap_free(s[(dy < -2.0) & (np.abs(dx) > 5)]).all()       # ...but apart from red


def test_lane_offsets_against_the_box_share_near_lane_centres():
    """Uniform y in the box [0.5, 7]: the share within 0.5 m of a centre is 2 × 1.0 / 6.5."""
    y = np.random.default_rng(1).uniform(0.5, 7.0, 20000)
    s = np.zeros((y.size, 12))
    s[:, 1] = s[:, 3] = y
    off = lc.lane_offsets(s)
    centres = lane_centers()
    np.testing.assert_allclose(np.min(np.abs(y[:, None] - centres), axis=1), np.abs(off[:, 0]))
    assert abs(np.mean(np.abs(off) < 0.5) - 2.0 / 6.5) < 0.01


def _start_as_model(problem, conditioning, n):
    """A 'model' that returns the start itself: valid, both cars at their lane centres, not moving laterally."""
    return np.repeat(problem.start[None], n, axis=0)


@pytest.fixture(scope="module")
def study():
    return lc.sample_study(None, lc.StudySize(rollouts=3, samples=100, starts=2, training=2), learned=_start_as_model)


def _rows(uniform_success, learned_success, costs, time_s):
    rows = {"uniform": [], "learned": []}
    for p, seed in enumerate((100000, 100001)):
        for n in (100, 1000):
            rows["uniform"].append({"problem": p, "seed": seed, "sampler": "uniform", "n_samples": n,
                                    "success": uniform_success, "cost": 50.0 if uniform_success else float("inf"),
                                    "time_s": 0.5, "normalized_cost": 1.0})
            rows["learned"].append({"problem": p, "seed": seed, "sampler": "learned:0.5", "n_samples": n,
                                    "success": learned_success, "cost": costs[p], "time_s": time_s,
                                    "normalized_cost": 1.0})
    return rows


def test_claims_on_known_samples_and_rows(study, monkeypatch):
    monkeypatch.setattr(lc, "_study", lambda quick: study)
    assert study.heldout_learned.shape == (200, 12) and study.learned.shape == (100, 12)
    text, ok = lc._valid(_rows(False, True, (40.0, 40.0), 1.0))
    assert ok is True and text.startswith("learned valid 100% [100%, 100%], no car–car overlap 100%")
    text, ok = lc._lane_centres(_rows(False, True, (40.0, 40.0), 1.0))
    assert "learned 100% [100%, 100%] of cars" in text and "(200 of 200 rows still)" in text
    start = study.fixed.start
    text, _ = lc._red_leads(_rows(False, True, (40.0, 40.0), 1.0))
    if len(study.rollout_leads):
        assert f"red ahead in learned {float(start[0] > start[2]):.0%}" in text
    rows = _rows(False, True, (40.0, 40.0), 1.0)
    table = lc._tables(rows)
    assert "| 1000 | 0% [0%, 0%] | 100% [100%, 100%] | — [—, —] (0) | 0.50 / 1.00 |" in table
    assert lc._uniform_fails(rows)[1] is True and lc._learned_succeeds(rows)[1] is True and lc._fast(rows)[1] is True
    rows = _rows(True, False, (40.0, 40.0), 3.0)
    assert lc._uniform_fails(rows)[1] is False and lc._learned_succeeds(rows)[1] is False and lc._fast(rows)[1] is False
    # the planned cost over the drivers': exp of the mean log ratio on the problems both solve
    study.demo_costs.clear()
    study.demo_costs.update({100000: 50.0, 100001: 80.0})
    text, ok = lc._below_demonstrations(_rows(False, True, (40.0, 40.0), 1.0))
    assert ok is True and f"{np.sqrt(0.8 * 0.5):.3f}" in text and "on 2 problems" in text
    assert lc._below_demonstrations(_rows(False, True, (60.0, 100.0), 1.0))[1] is False
    study.demo_costs.clear()
    assert lc._below_demonstrations(_rows(False, True, (40.0, 40.0), 1.0))[1] is None


def test_figures_are_drawn(study, tmp_path):
    for path in (lc.fig16(study, tmp_path / "fig16.png"), lc.metrics_figure(study, tmp_path / "m.png")):
        assert path.stat().st_size > 5000


def test_the_fixed_start_is_the_papers_case_where_both_orders_occur():
    from lsd.drivers import drive, lane_change_world

    assert lc.fixed_start(10, 0) == lc.FIXED_SEED
    seed = lc.fixed_start(8, 4)
    if seed != lc.FIXED_SEED:  # else no candidate qualified (the documented fallback)
        spec = lane_change_world(seed)
        assert spec.start[0] < spec.start[2] and spec.start[4] > spec.start[6]
        leads = [ep.red_leads for ep in (drive(spec, lc.PILOT_SEED + r) for r in range(4)) if ep.accepted]
        assert 0 < sum(leads) < len(leads)
