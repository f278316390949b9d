"""lsd_envs imports only downward: planners and libraries, never wrappers, the application layer or torch."""

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import lsd_envs

ROOT = Path(lsd_envs.__file__).parent
FORBIDDEN = ("wrappers", "lsd", "torch", "lsd_envs.cli")
MODULES = sorted(p for p in ROOT.rglob("*.py") if "cli" not in p.relative_to(ROOT).parts[:1])


def _imported(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.module


def _forbidden(name: str) -> bool:
    return any(name == f or name.startswith(f + ".") for f in FORBIDDEN)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_upward_imports(path):
    names = list(_imported(ast.parse(path.read_text())))
    assert not [n for n in names if _forbidden(n)], f"{path.relative_to(ROOT)} imports upward"


def test_making_and_rendering_every_env_loads_no_upper_layer():
    script = textwrap.dedent("""
        import sys
        import gymnasium as gym
        import lsd_envs
        from lsd_envs.registration import ENVS
        for env_id in ENVS:
            env = gym.make(env_id, render_mode="rgb_array")
            env.reset(seed=0)
            env.render()
        print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] in ("wrappers", "lsd", "torch")
                              or m.startswith("lsd_envs.cli"))))
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == ""
