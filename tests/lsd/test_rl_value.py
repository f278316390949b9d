"""Policy critics (format 2, fitted by lsd.rl.critic) and the rl-value sampler."""

from __future__ import annotations

import json
import shutil
import warnings

import numpy as np
import pytest

from lsd.rl.critic import fit_critic
from lsd.rl.policy import CONFIG_FILE, CRITIC_FILE, load_policy
from lsd.rl.shipped import shipped_policy_dir
from lsd.sampling import sampler_for_env
from lsd_envs.registration import make_env
from planners.core import box_world_problem
from planners.errors import InvalidInput, ModelFileError
from planners.registry import planner_class
from wrappers.value_sampler import ValueSampler


class _Euclid:
    """A stand-in critic: steps = straight distance / 0.05 (inf to goals beyond ``reach``)."""

    obs_keys = ["observation", "desired_goal"]

    def __init__(self, reach=np.inf):
        self.reach = reach

    def steps_to_goal(self, obs):
        d = np.linalg.norm(obs["desired_goal"] - obs["observation"], axis=1)
        return np.where(d <= self.reach, d / 0.05, np.inf)


@pytest.fixture(scope="module")
def critic_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("policy")
    shutil.copytree(shipped_policy_dir("geometric2d"), folder, dirs_exist_ok=True)
    fit_critic(folder, episodes=3, epochs=1)
    return folder


def test_format_1_folders_load_without_a_critic_and_save_critic_adds_one(critic_folder):
    old = load_policy(shipped_policy_dir("geometric2d"))
    assert old.config["format_version"] == 1 and old.critic is None
    with pytest.raises(InvalidInput, match="policy: expected a policy with a critic"):
        old.value_batch({k: np.zeros(s) for k, s in old.obs_sizes.items()})
    new = load_policy(critic_folder)
    config = json.loads((critic_folder / CONFIG_FILE).read_text())
    assert config["format_version"] == 2 and config["critic"]["episodes"] == 3
    assert config["tensors"] == old.config["tensors"]  # the actor untouched
    obs = {k: np.random.default_rng(0).uniform(size=(5, s)) for k, s in new.obs_sizes.items()}
    v = new.value_batch(obs)
    assert v.shape == (5,) and np.all((v >= 0) & (v <= 1))
    steps = new.steps_to_goal(obs)
    assert np.allclose(1 - 0.95 ** steps[np.isfinite(steps)], v[np.isfinite(steps)])
    np.testing.assert_array_equal(new.act_batch(obs), old.act_batch(obs))


def test_a_damaged_or_missing_critic_is_refused(critic_folder, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(critic_folder, bad)
    data = bytearray((bad / CRITIC_FILE).read_bytes())
    data[-1] ^= 1
    (bad / CRITIC_FILE).write_bytes(bytes(data))
    with pytest.raises(ModelFileError, match="sha256"):
        load_policy(bad)
    (bad / CRITIC_FILE).unlink()
    with pytest.raises(ModelFileError, match="names a critic"):
        load_policy(bad)


def test_kept_candidates_pass_the_route_test_and_an_unknown_route_is_uniform():
    problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    sampler = ValueSampler(problem, _Euclid(), {}, rng=0, margin=0.1, slack=0.0)
    s = sampler.sample(300)
    ellipse = np.linalg.norm(s - 0.1, axis=1) + np.linalg.norm(s - 0.9, axis=1)  # checked here, not by the critic
    assert s.shape == (300, 2) and sampler.shortfall == 0 and np.all(ellipse <= 1.1 * 0.8 * np.sqrt(2) + 1e-9)
    assert sampler.acceptance_rate < 0.5  # most uniform candidates lie off the route
    blind = ValueSampler(problem, _Euclid(reach=0.5), {}, rng=0)  # the start -> goal route is unknown: all kept
    assert not np.isfinite(blind.route) and blind.keep(np.random.default_rng(1).uniform(size=(50, 2))).all()
    far = ValueSampler(problem, _Euclid(), {}, rng=0, horizon=22.0)  # route 22.6 steps: beyond the horizon
    assert far.route > 22.0 and far.keep(np.random.default_rng(1).uniform(size=(50, 2))).all()
    tight = ValueSampler(problem, _Euclid(), {}, rng=0, margin=-0.5, slack=0.0, tries=3)  # nothing passes
    out = tight.sample(20)
    assert out.shape == (20, 2) and tight.shortfall == 20 and problem.is_valid(out).all()


def test_rl_value_needs_a_critic_and_plans_with_one(critic_folder):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = make_env("lsd/Geometric2D-v0")
    env.reset(seed=0)
    with pytest.raises(InvalidInput, match="rl: expected a policy folder with a critic"):
        sampler_for_env("rl-value:0.5", env, seed=0, rl=[str(shipped_policy_dir("geometric2d"))])
    sampler = sampler_for_env("rl-value:0.5", env, seed=0, rl=[str(critic_folder)])
    problem = env.unwrapped.problem
    samples = sampler.sample(64)
    assert samples.shape == (64, 2) and problem.is_valid(samples).all()
    result = planner_class("fmt")(problem, sampler, seed=0).solve(n_samples=300)
    if result.success:  # the path rechecked by the problem's own motion check
        assert problem.check_motions(result.path[:-1], result.path[1:]).all()


class _Counting(_Euclid):
    """``_Euclid`` that counts its calls and the rows each call scores."""

    def __init__(self):
        super().__init__()
        self.rows = []

    def steps_to_goal(self, obs):
        self.rows.append(len(obs["observation"]))
        return super().steps_to_goal(obs)


def test_the_route_test_is_one_critic_call_per_round_and_rounds_grow_with_refusals():
    problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    critic = _Counting()
    sampler = ValueSampler(problem, critic, {}, rng=0, margin=0.02, slack=0.0)
    critic.rows.clear()  # the route itself was one call of one row
    candidates = np.random.default_rng(2).uniform(size=(40, 2))
    kept = sampler.keep(candidates)
    assert critic.rows == [80]  # both legs of all 40 candidates in one call
    legs = (np.linalg.norm(candidates - 0.1, axis=1) + np.linalg.norm(candidates - 0.9, axis=1)) / 0.05
    np.testing.assert_array_equal(kept, legs <= 1.02 * 0.8 * np.sqrt(2) / 0.05)
    critic.rows.clear()
    out = sampler.sample(200)  # a thin ellipse keeps few: later rounds draw for the acceptance seen
    assert len(out) == 200 and sampler.shortfall == 0 and len(critic.rows) <= 4
    assert sum(critic.rows) // 2 == sampler.drawn <= sampler.tries * 200
