"""The RL policies shipped as package data (``lsd/models/policies/<name>/``, made by ``scripts/make_policies.sh``).

Example:
    >>> from lsd.rl.shipped import SHIPPED_POLICIES, shipped_policy_dir
    >>> sorted(SHIPPED_POLICIES)  # doctest: +NORMALIZE_WHITESPACE
    ['chain8', 'geometric2d', 'lane_change', 'maze_low', 'multirobot3', 'narrow_gap2d', 'narrow_passage',
     'spacecraft']
    >>> shipped_policy_dir("no_such_policy") is None
    True
"""

from __future__ import annotations

from pathlib import Path

from lsd.rl.policy import CONFIG_FILE, POLICY_FILE
from lsd.shipped import shipped_models_dir

__all__ = ["SHIPPED_POLICIES", "shipped_policy_dir"]

#: shipped policy folder name -> the env id it was trained for
SHIPPED_POLICIES = {"geometric2d": "lsd/Geometric2D-v0", "narrow_gap2d": "lsd/NarrowGap2D-v0",
                    "narrow_passage": "lsd/NarrowPassage-v0", "maze_low": "lsd/MazeLow-v0",
                    "multirobot3": "lsd/MultiRobot3-v0", "chain8": "lsd/Chain8-v0", "spacecraft": "lsd/Spacecraft-v0",
                    "lane_change": "lsd/LaneChange-v0"}


def shipped_policy_dir(name: str, models: Path | None = None) -> Path | None:
    """The folder of shipped policy ``name``, or None when the package holds none by that name."""
    folder = (shipped_models_dir() if models is None else Path(models)) / "policies" / name
    return folder if (folder / POLICY_FILE).is_file() and (folder / CONFIG_FILE).is_file() else None
