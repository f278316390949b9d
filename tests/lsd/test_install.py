"""A regular (non-editable) install ships the models: ``lsd demo`` works from any directory.

The package is built and installed into a folder of its own with pip, then run
with Python's site hook off (``-S``), so neither the source checkout nor an
editable install of it can be found: only what the wheel holds. The wheel and the
sdist carry the licence and the citation file; ``lsd --version`` and every
package's ``__version__`` are the installed distribution's version.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tomllib
from pathlib import Path

import pytest

from lsd.shipped import MODELS

ROOT = Path(__file__).resolve().parents[2]
#: The top-level packages pyproject.toml lists (with their subpackages and package data).
PACKAGES = ("planners", "lsd_envs", "wrappers", "lsd")
#: The files at the root that the build reads (pyproject.toml names the last two as license-files).
ROOT_FILES = ("pyproject.toml", "README.md", "LICENSE", "CITATION.cff")
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
DIST, VERSION = PROJECT["name"], PROJECT["version"]


def copy_sources(tmp_path: Path) -> Path:
    """The package sources and the root files, copied (a checkout's stale build/ folder, which setuptools reuses,
    must not put files into the wheel that the tree no longer has)."""
    source = tmp_path / "source"
    for name in PACKAGES:
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi",
                                                                                   "*.nbc", "checkpoints"))
    for name in ROOT_FILES:
        shutil.copy2(ROOT / name, source / name)
    return source


@pytest.mark.slow
def test_a_regular_install_ships_the_models_and_runs_the_demo(tmp_path):
    site = tmp_path / "site"
    source = copy_sources(tmp_path)
    build = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                            "--target", str(site), str(source)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    # the licence and the citation file, as the wheel's license files
    dist_info = site / f"{DIST.replace('-', '_')}-{VERSION}.dist-info"
    for name in ("LICENSE", "CITATION.cff"):
        assert (dist_info / "licenses" / name).read_bytes() == (ROOT / name).read_bytes(), name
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

    # where each package comes from, and one version: the installed distribution's metadata, as each
    # package's __version__ and lsd --version
    packages = python("-c", "import importlib.metadata as m, lsd, lsd_envs, planners, wrappers; "
                            "print(*(p.__file__ for p in (lsd, lsd_envs, planners, wrappers)), sep='\\n'); "
                            f"print(m.version({DIST!r}), lsd.__version__, lsd_envs.__version__, planners.__version__, "
                            "wrappers.__version__)")
    assert packages.returncode == 0, packages.stderr
    *where, versions = packages.stdout.splitlines()
    assert len(where) == 4 and all(line.startswith(str(site)) for line in where), packages.stdout
    assert versions.split() == [VERSION] * 5
    version = python("-m", "lsd", "--version")
    assert version.returncode == 0, version.stderr
    assert version.stdout == f"lsd {VERSION}\n"
    demo = python("-m", "lsd", "demo", "--out", "demo", "--problems", "1", "--samples", "50", "--workers", "1",
                  "--quiet")
    assert demo.returncode == 0, demo.stderr
    text = (elsewhere / "demo" / "summary.md").read_text()
    assert "lsd/Geometric2D-v0" in text and "lsd/NarrowPassage-v0" in text
    assert (elsewhere / "demo" / "learned_samples.png").stat().st_size > 1000


@pytest.mark.slow
def test_the_sdist_ships_the_licence_and_the_citation(tmp_path):
    source = copy_sources(tmp_path)
    out = tmp_path / "sdist"
    build = subprocess.run([sys.executable, "-c", "import sys; from setuptools import build_meta; "
                            "print(build_meta.build_sdist(sys.argv[1]))", str(out)],
                           capture_output=True, text=True, timeout=300, cwd=source)
    assert build.returncode == 0, build.stderr
    name = build.stdout.split()[-1]
    assert name == f"{DIST.replace('-', '_')}-{VERSION}.tar.gz"
    with tarfile.open(out / name) as sdist:
        top = name.removesuffix(".tar.gz")
        for file in ("LICENSE", "CITATION.cff"):
            assert sdist.extractfile(f"{top}/{file}").read() == (ROOT / file).read_bytes(), file
        assert "License-File: LICENSE" in sdist.extractfile(f"{top}/PKG-INFO").read().decode()
