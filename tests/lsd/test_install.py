"""A regular (non-editable) install ships the models: ``lsd demo`` works from any directory.

The package is built and installed into a folder of its own with pip, then run
with Python's site hook off (``-S``), so neither the source checkout nor an
editable install of it can be found: only what the wheel holds.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from lsd.shipped import MODELS

ROOT = Path(__file__).resolve().parents[2]
#: The top-level packages pyproject.toml lists (with their subpackages and package data).
PACKAGES = ("planners", "lsd_envs", "wrappers", "lsd")


@pytest.mark.slow
def test_a_regular_install_ships_the_models_and_runs_the_demo(tmp_path):
    site = tmp_path / "site"
    # built from a copy of the sources: a checkout's stale build/ folder (setuptools reuses what it holds) must
    # not put files into the wheel that the tree no longer has
    source = tmp_path / "source"
    for name in PACKAGES:
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi",
                                                                                   "*.nbc", "checkpoints"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source / name)
    build = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                            "--target", str(site), str(source)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    # every model lsd.shipped names (the demo's and the experiments'), and the RL policies' folder
    assert sorted(p.name for p in (site / "lsd" / "models").iterdir()) == sorted([*MODELS, "policies"])
    for name in MODELS:
        assert {"model.safetensors", "config.json", "data_manifest.json"} <= {
            p.name for p in (site / "lsd" / "models" / name).iterdir()}, name
    for policy in (site / "lsd" / "models" / "policies").iterdir():  # the shipped RL policies (lsd.rl.shipped)
        assert {"policy.safetensors", "config.json"} <= {p.name for p in policy.iterdir()}, policy
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), sysconfig.get_paths()["purelib"]]))

    def python(*args):
        return subprocess.run([sys.executable, "-S", *args], capture_output=True, text=True, timeout=600,
                              cwd=elsewhere, env=env)

    where = python("-c", "import lsd, planners; print(lsd.__file__); print(planners.__file__)")
    assert where.returncode == 0, where.stderr
    assert all(line.startswith(str(site)) for line in where.stdout.split()), where.stdout
    demo = python("-m", "lsd", "demo", "--out", "demo", "--problems", "1", "--samples", "50", "--workers", "1",
                  "--quiet")
    assert demo.returncode == 0, demo.stderr
    text = (elsewhere / "demo" / "summary.md").read_text()
    assert "lsd/Geometric2D-v0" in text and "lsd/NarrowPassage-v0" in text
    assert (elsewhere / "demo" / "learned_samples.png").stat().st_size > 1000
