"""The RL baseline: policy files (no pickles), rollouts, controllers, lsd rl train, lsd evaluate --rl, rl-rollouts."""

import json
import math
import os
import time

import numpy as np
import pytest

from lsd.cli import main
from lsd.evaluate import EvalConfig
from lsd.plots import plot_convergence
from lsd.results import COLUMNS, read_results
from lsd.rl.config import RLConfig
from lsd.rl.controllers import make_controller
from lsd.rl.envs import make_rl_env
from lsd.rl.evaluation import check_rl
from lsd.rl.policy import load_policy, save_policy
from lsd.rl.rollout import rollout, rollout_row
from planners.errors import InvalidInput, ModelFileError
from planners.samplers.conformance import check_sampler
from wrappers.samplers import SamplerSpec, make_sampler

sb3 = pytest.importorskip("stable_baselines3")
TINY = {"learning_starts": 250, "batch_size": 16, "net_arch": [16], "buffer_size": 2000}


def _tiny_policy(folder, env_id="lsd/Geometric2D-v0", seed=0):
    rng = np.random.default_rng(seed)
    env = make_rl_env(env_id)
    sizes = {k: int(np.prod(s.shape)) for k, s in env.observation_space.spaces.items()}
    width, a = sum(sizes.values()), env.action_space.shape[0]
    weights = {"layers.0.weight": rng.normal(size=(8, width)) * 0.1, "layers.0.bias": np.zeros(8),
               "head.weight": rng.normal(size=(a, 8)), "head.bias": np.zeros(a)}
    config = {"algo": "sac", "env_id": env_id, "env_kwargs": env.unwrapped.spec.kwargs and {
              "reward_type": "sparse", "collision": "stay", "rays": True}, "obs_keys": list(sizes),
              "obs_sizes": sizes, "net_arch": [8], "activation": "relu", "output": "tanh",
              "action_low": [-1.0] * a, "action_high": [1.0] * a, "max_episode_steps": 200}
    return save_policy(folder, weights, config)


def test_policy_loading_refuses_pickles_and_damage(tmp_path):
    for name in ("model.zip", "policy.pkl", "actor.pt", "x.pth"):
        path = tmp_path / name
        path.write_bytes(b"PK\x03\x04 not to be unpickled")
        with pytest.raises(ModelFileError, match="pickle"):
            load_policy(path)
    with pytest.raises(ModelFileError, match="not a policy folder"):
        load_policy(tmp_path)
    folder = _tiny_policy(tmp_path / "p")
    assert load_policy(folder).label == "rl:sac"
    data = bytearray((folder / "policy.safetensors").read_bytes())
    data[-1] ^= 1
    (folder / "policy.safetensors").write_bytes(bytes(data))
    with pytest.raises(ModelFileError, match="sha256"):
        load_policy(folder)
    cfg = json.loads((folder / "config.json").read_text())
    (folder / "config.json").write_text(json.dumps({**cfg, "format": "sb3"}))
    with pytest.raises(ModelFileError, match="format"):
        load_policy(folder)


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_exported_actor_acts_as_sb3_predict(tmp_path, algo):
    import torch

    from lsd.rl.train import export_weights

    torch.set_num_threads(1)
    env = make_rl_env("lsd/NarrowGap2D-v0")
    cls = {"sac": sb3.SAC, "ppo": sb3.PPO}[algo]
    model = cls("MultiInputPolicy", env, policy_kwargs={"net_arch": [32, 16]}, seed=0, device="cpu",
                **({"buffer_size": 100} if algo == "sac" else {"n_steps": 64}))
    weights, part = export_weights(model)
    folder = save_policy(tmp_path, weights, {"algo": algo, "env_id": "lsd/NarrowGap2D-v0", "env_kwargs": {}, **part})
    policy = load_policy(folder)
    for seed in range(5):
        obs, _ = env.reset(seed=50000 + seed)
        for _ in range(3):
            expected, _ = model.predict(obs, deterministic=True)
            got = policy.act(obs)
            assert np.allclose(got, expected, atol=1e-5), (got, expected)
            obs, *_ = env.step(env.action_space.sample())


def test_rollout_rows_are_planner_rows():
    row = rollout_row(make_controller("controller:straight"), "lsd/Geometric2D-v0", seed=100000, index=4)
    assert set(row) == set(COLUMNS) and row["n_samples"] == 0 and row["problem"] == 4
    env = make_rl_env("lsd/Geometric2D-v0", {}, ["observation", "achieved_goal", "desired_goal"])
    solved = []
    for i in range(20):
        r = rollout(make_controller("controller:straight"), env, seed=100000 + i)
        solved.append(r)
        if r.success:  # cost = driven path length, every step re-checked
            base = env.unwrapped
            assert r.cost == pytest.approx(np.linalg.norm(np.diff(r.path, axis=0), axis=1).sum())
            assert base.problem.goal.contains_state(r.path[-1])
        else:
            assert math.isnan(r.cost) and r.status in ("collision", "not_solved")
    assert any(r.success for r in solved)
    di = rollout_row(make_controller("controller:random"), "lsd/NarrowPassage-v0", seed=100000, index=0)
    assert di["collision_checks"] >= 1 and di["status"] in ("collision", "not_solved", "solved")


def test_check_rl_refuses_unknown_controllers_other_envs_and_duplicates(tmp_path):
    with pytest.raises(InvalidInput, match="rl"):
        check_rl(["controller:pid"], "lsd/Geometric2D-v0")
    folder = _tiny_policy(tmp_path / "p")
    with pytest.raises(ModelFileError, match="Geometric2D"):
        check_rl([str(folder)], "lsd/NarrowGap2D-v0")
    with pytest.raises(InvalidInput, match="distinct"):
        check_rl(["controller:random", "controller:random"], "lsd/Geometric2D-v0")
    with pytest.raises(InvalidInput, match="rl"):
        EvalConfig("lsd/Geometric2D-v0", ["rl-rollouts:0.5"], [100], rl=["controller:straight"])
    assert SamplerSpec.parse("rl-rollouts:0.25").lam == 0.25 and "policy" in SamplerSpec.parse("rl-rollouts:0.25").needs
    with pytest.raises(InvalidInput, match="samplers"):
        SamplerSpec.parse("rl-rollouts:2", field="samplers")


def test_rl_rollouts_sampler_passes_the_sampler_conformance_suite(tmp_path):
    from lsd.rl.evaluation import rollout_policy

    folder = _tiny_policy(tmp_path / "p")
    env = make_rl_env("lsd/Geometric2D-v0")
    env.reset(seed=100003)
    problem = env.unwrapped.problem

    def make(p):
        policy, policy_env = rollout_policy([str(folder)], "lsd/Geometric2D-v0", env.unwrapped.problem_dict())
        return make_sampler("rl-rollouts:0.5", p, seed=0, policy=policy, policy_env=policy_env)

    check_sampler(make, problem)
    mix = make(problem)
    states = mix.sample(100)
    assert mix.last_counts == (50, 50) and mix.coverage_samples == 50 and states.shape == (100, 2)
    with pytest.raises(InvalidInput, match="policy"):
        make_sampler("rl-rollouts:0.5", problem, seed=0)


def test_plots_draw_rl_rows(tmp_path):
    rows = [{"problem": p, "sampler": s, "n_samples": n, "success": True, "cost": 1.0, "normalized_cost": 1.1,
             "time_s": 0.01} for p in range(3) for s, ns in (("uniform", (100, 200)), ("rl:sac", (0,))) for n in ns]
    fig = plot_convergence(rows, tmp_path / "c.png")
    assert os.path.getsize(tmp_path / "c.png") > 1000 and len(fig.axes) == 4


@pytest.mark.slow
def test_tiny_train_then_evaluate_with_rl(tmp_path, capsys):
    """lsd rl train -> policy files -> lsd evaluate --rl (and resume), end to end through the CLI."""
    t0 = time.perf_counter()
    run = tmp_path / "run"
    args = ["rl", "train", "--env", "lsd/Geometric2D-v0", "--algo", "sac", "--her", "--steps", "300",
            "--out", str(run), "--eval-every", "300", "--eval-episodes", "3", "--algo-kwargs", json.dumps(TINY),
            "--quiet"]
    assert main(args) == 0
    assert {"policy.safetensors", "config.json", "learning_curve.csv", "learning_curve.png", "run.json"} <= {
        p.name for p in run.iterdir()}
    assert main(args) == 2  # a second run into the same folder needs --resume
    assert "--resume" in capsys.readouterr().err
    assert main([*args[:8], "600", *args[9:], "--resume"]) == 0
    curve = (run / "learning_curve.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in curve[1:]] == ["300", "600"]
    config = json.loads((run / "config.json").read_text())
    assert config["format"] == "lsd-rl-policy" and config["algo"] == "sac" and config["env_id"] == "lsd/Geometric2D-v0"
    assert {"versions", "wall_time_s", "steps", "obs_keys", "env_kwargs", "net_arch"} <= set(config)
    out = tmp_path / "eval"
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform,rl-rollouts:0.5", "--samples",
                 "50,100", "--problems", "2", "--first-seed", "100000", "--rl", str(run), "--rl",
                 "controller:straight", "--rl", "controller:random", "--out", str(out), "--quiet"]) == 0
    rows = read_results(out / "results.csv")
    assert {r["sampler"] for r in rows} == {"uniform", "rl-rollouts:0.5", "rl:sac", "controller:straight",
                                            "controller:random"}
    rl = [r for r in rows if r["sampler"] == "rl:sac"]
    assert len(rl) == 2 and all(r["n_samples"] == 0 for r in rl)
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--problems", "1",
                 "--rl", str(run / "checkpoints" / "model.zip"), "--out", str(tmp_path / "e2"), "--quiet"]) == 2
    assert "pickle" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 60


def test_rl_config_validation():
    with pytest.raises(InvalidInput, match="her"):
        RLConfig(env_id="lsd/Geometric2D-v0", algo="ppo", her=True)
    with pytest.raises(InvalidInput, match="reward_type"):
        RLConfig(env_id="lsd/Geometric2D-v0", her=True, env_kwargs={"reward_type": "cost"})
    with pytest.raises(InvalidInput, match="algo_kwargs"):
        RLConfig(env_id="lsd/Geometric2D-v0", algo_kwargs={"learning_rat": 1})
    assert RLConfig(env_id="lsd/NarrowGap2D-v0").obs_keys[-1] == "gap"


def test_shipped_policies_load_for_their_envs():
    from lsd.rl.shipped import SHIPPED_POLICIES, shipped_policy_dir

    shipped = {name: shipped_policy_dir(name) for name in SHIPPED_POLICIES}
    assert all(shipped.values()), [name for name, folder in shipped.items() if folder is None]  # every one registered ships
    for name, folder in shipped.items():
        assert check_rl([str(folder)], SHIPPED_POLICIES[name]) == [f"rl:{load_policy(folder).algo}"]
        assert (folder / "learning_curve.csv").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("algo, extra, kwargs", [
    ("ppo", [], {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "net_arch": [16]}),
    ("tqc", ["--her"], TINY),
])
def test_every_algorithm_trains_exports_and_rolls_out(tmp_path, algo, extra, kwargs):
    """PPO and TQC (sb3-contrib) through the same train -> policy files -> lsd evaluate --rl path as SAC."""
    if algo == "tqc":
        pytest.importorskip("sb3_contrib")
    run = tmp_path / "run"
    assert main(["rl", "train", "--env", "lsd/Geometric2D-v0", "--algo", algo, *extra, "--steps", "300",
                 "--out", str(run), "--eval-every", "300", "--eval-episodes", "2", "--algo-kwargs",
                 json.dumps(kwargs), "--quiet"]) == 0
    assert json.loads((run / "config.json").read_text())["algo"] == algo
    out = tmp_path / "eval"
    assert main(["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--samples", "50",
                 "--problems", "2", "--first-seed", "100000", "--rl", str(run), "--out", str(out), "--quiet"]) == 0
    rows = [r for r in read_results(out / "results.csv") if r["sampler"] == f"rl:{algo}"]
    assert len(rows) == 2 and all(r["n_samples"] == 0 and r["collision_checks"] > 0 for r in rows)
