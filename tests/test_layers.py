"""The one-way architecture: planners → lsd_envs → wrappers → lsd, and nothing imports upward.

Every import statement of every module counts, function-local ones included (a
lazy import is still a dependency). Beyond the order of the layers:
``planners`` never imports gymnasium, torch or fcl; ``lsd_envs`` never imports
torch; in ``wrappers`` only the fenced ``wrappers.learning`` imports torch at
module level. A second check imports each layer in a fresh interpreter and looks
at what actually got loaded.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["planners", "lsd_envs", "wrappers", "lsd"]
#: third-party packages a layer must never import, even lazily
BANNED = {"planners": {"gymnasium", "torch", "fcl", "stable_baselines3", "safetensors"}, "lsd_envs": {"torch"}}
MODULES = sorted(p for layer in LAYERS for p in (ROOT / layer).rglob("*.py"))


def imports(path: Path) -> list[tuple[str, bool]]:
    """``(module, at_module_level)`` for every absolute import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.module, id(node) in top))
    return found


def layer_of(path: Path) -> str:
    return path.relative_to(ROOT).parts[0]


def violations(path: Path, layer: str) -> list[str]:
    """The imports of ``path`` that a module of ``layer`` may not make."""
    own = LAYERS.index(layer)
    bad = []
    for name, _ in imports(path):
        root = name.split(".")[0]
        if root in LAYERS and LAYERS.index(root) > own:
            bad.append(f"{name} (layer {root} is above {layer})")
        if root in BANNED.get(layer, ()):
            bad.append(f"{name} (never in {layer})")
    return bad


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_upward_import(path):
    bad = violations(path, layer_of(path))
    assert not bad, f"{path.relative_to(ROOT)} imports upward: {bad}"


@pytest.mark.parametrize("path", [p for p in MODULES if layer_of(p) == "wrappers"
                                  and "learning" not in p.relative_to(ROOT).parts],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_torch_is_fenced_in_wrappers_learning(path):
    eager = [name for name, top in imports(path) if top and name.split(".")[0] in ("torch", "safetensors")]
    eager += [name for name, top in imports(path) if top and name.startswith("wrappers.learning")]
    assert not eager, f"{path.relative_to(ROOT)} needs torch to import: {eager}"


def test_the_checks_catch_an_upward_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from lsd.cli import main\n\nimport torch\n")
    assert sorted(imports(probe)) == [("lsd.cli", False), ("torch", True)]
    assert len(violations(probe, "planners")) == 2 and len(violations(probe, "wrappers")) == 1
    assert violations(probe, "lsd") == []


LOADED = textwrap.dedent("""
    import importlib, pkgutil, sys
    layer = sys.argv[1]
    package = importlib.import_module(layer)
    for info in pkgutil.walk_packages(package.__path__, layer + "."):
        if layer == "wrappers" and info.name.startswith("wrappers.learning"):
            continue
        importlib.import_module(info.name)
    if layer == "lsd_envs":  # making, resetting and rendering every env loads nothing above either
        import gymnasium as gym
        from lsd_envs.registration import ENVS
        for env_id in ENVS:
            env = gym.make(env_id, render_mode="rgb_array")
            env.reset(seed=0)
            env.render()
    print(" ".join(sorted({m.split(".")[0] for m in sys.modules})))
""")


@pytest.mark.parametrize("layer, absent", [
    ("planners", {"gymnasium", "torch", "fcl", "lsd_envs", "wrappers", "lsd"}),
    ("lsd_envs", {"torch", "wrappers", "lsd"}),
    ("wrappers", {"torch", "lsd"}),
])
def test_importing_a_layer_loads_nothing_above_it(layer, absent):
    run = subprocess.run([sys.executable, "-c", LOADED, layer], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    assert not absent & set(run.stdout.split())
