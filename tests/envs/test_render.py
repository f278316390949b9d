"""Rendering draws on its own Agg canvas: it neither imports pyplot nor changes matplotlib's backend."""

import os
import subprocess
import sys
import textwrap

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

from lsd_envs.render import draw_problem, new_axes, render_problem_rgb, save_problem_plot
from lsd_envs.worlds import maze_world, narrow_passage_world, random_box_world

SCRIPT = textwrap.dedent("""
    import sys
    import matplotlib
    before = matplotlib.get_backend()
    import gymnasium as gym
    import lsd_envs
    from lsd_envs.render import save_problem_plot
    env = gym.make("lsd/NarrowPassage-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    save_problem_plot(env.unwrapped.problem, sys.argv[1])
    after = matplotlib.get_backend()
    pyplot_imported = "matplotlib.pyplot" in sys.modules
    import matplotlib.pyplot as plt
    from lsd_envs.render import draw_problem
    fig, ax = plt.subplots()
    draw_problem(ax, env.unwrapped.problem)
    print(before, after, matplotlib.get_backend(), pyplot_imported, frame.shape)
""")


def test_render_and_save_leave_the_backend_alone(tmp_path):
    """In a fresh process with the (non-Agg, headless) svg backend chosen, as a notebook chooses its own."""
    out = tmp_path / "problem.png"
    env = {**os.environ, "MPLBACKEND": "svg"}
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    before, after, with_pyplot, pyplot_imported, shape = run.stdout.split(maxsplit=4)
    assert before == after == with_pyplot == "svg"
    assert pyplot_imported == "False"
    assert shape.strip() == "(400, 400, 3)"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("spec", [random_box_world(2, 0), random_box_world(3, 0), narrow_passage_world(0),
                                  maze_world(0, "high")], ids=["box2d", "box3d", "narrow_passage", "maze"])
def test_frames_files_and_user_axes(spec, tmp_path):
    backend = matplotlib.get_backend()
    problem = spec.to_problem()
    img = render_problem_rgb(problem, samples=np.random.default_rng(0).random((50, problem.dim)), size=120)
    assert img.shape == (120, 120, 3) and img.dtype == np.uint8 and img.std() > 10
    save_problem_plot(problem, tmp_path / "p.svg", title="t", size=120)
    assert (tmp_path / "p.svg").read_text().lstrip().startswith("<?xml")
    fig = Figure()  # a user's own figure and axes
    ax = fig.add_subplot(111, projection="3d") if problem.dim == 3 else fig.add_subplot(111)
    draw_problem(ax, problem, path=np.stack([problem.start, problem.goal.center]))
    fig_, ax_ = new_axes(problem, size=100)
    assert fig_.canvas.get_width_height() == (100, 100)
    assert matplotlib.get_backend() == backend


@pytest.mark.parametrize("env_id", ["lsd/Chain8-v0", "lsd/Spacecraft-v0", "lsd/MultiRobot3-v0"])
def test_scene_systems_draw_on_3d_and_on_plain_2d_axes(env_id):
    """``lsd demo`` draws every shipped system on a grid of 2-D axes: the 3-D scenes fall back to their x–y
    projection there, and both kinds of axes get the obstacles and the start and goal drawn."""
    import gymnasium as gym

    env = gym.make(env_id)
    env.reset(seed=3)
    problem = env.unwrapped.problem
    path = np.stack([problem.start, problem.goal.center])
    samples = np.stack([problem.start] * 5)
    for three_d in (True, False):
        fig = Figure()
        ax = fig.add_subplot(111, projection="3d") if three_d else fig.add_subplot(111)
        draw_problem(ax, problem, samples=samples, path=path)
        assert len(ax.lines) >= 2  # start and goal at least
        if not three_d and env_id != "lsd/MultiRobot3-v0":
            assert ax.get_aspect() == 1.0
