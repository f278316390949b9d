"""The models shipped with the package (package data, found through :mod:`importlib.resources`).

Example:
    >>> from lsd.shipped import SHIPPED, shipped_model_dir
    >>> sorted(SHIPPED)
    ['chain8', 'geometric2d', 'lane_change', 'multirobot3', 'narrow_passage', 'spacecraft']
    >>> (shipped_model_dir("geometric2d") / "config.json").is_file()
    True
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from planners.errors import InvalidInput, ModelFileError

__all__ = ["EXPERIMENT_MODELS", "MODELS", "REFUSED_ON", "SHIPPED", "shipped_models_dir", "shipped_model_dir"]

#: shipped model folder name -> the env id it was trained for
SHIPPED = {"geometric2d": "lsd/Geometric2D-v0", "narrow_passage": "lsd/NarrowPassage-v0",
           "multirobot3": "lsd/MultiRobot3-v0", "spacecraft": "lsd/Spacecraft-v0", "chain8": "lsd/Chain8-v0",
           "lane_change": "lsd/LaneChange-v0"}

#: models shipped for one experiment only (not in ``lsd demo``): name -> env id
EXPERIMENT_MODELS = {"narrow_passage_single": "lsd/NarrowPassage-v0", "narrow_passage_dependent": "lsd/NarrowPassage-v0",
                     "maze_low": "lsd/MazeLow-v0", "maze_medium": "lsd/MazeMedium-v0", "maze_high": "lsd/MazeHigh-v0",
                     "maze_mixed": "lsd/MazeMixed-v0", **{f"multirobot3_round{i}": "lsd/MultiRobot3-v0" for i in (1, 2, 3)},
                     "geometric2d_v1": "lsd/Geometric2D-v1", "narrow_passage_single_v1": "lsd/NarrowPassage-v1",
                     "geometric3d_v1": "lsd/Geometric3D-v1",
                     "narrow_passage_dependent_v1": "lsd/NarrowPassage-v1", "multirobot3_v1": "lsd/MultiRobot3-v1",
                     "multirobot3_round0_v1": "lsd/MultiRobot3-v1", "multirobot3_round1_v1": "lsd/MultiRobot3-v1",
                     "chain8_v1": "lsd/Chain8-v1",
                     **{f"maze_{c}_v1": f"lsd/Maze{c.capitalize()}-v1" for c in ("low", "medium", "high", "mixed")}}

#: every shipped model: name -> env id
MODELS = {**SHIPPED, **EXPERIMENT_MODELS}

#: shipped models known not to sample for an env version's problems: version -> name -> why (``lsd experiment
#: list`` says so; the refusal itself is the check when an experiment runs, :func:`wrappers.samplers.check_model_dir`)
REFUSED_ON = {"v1": {name: "takes 157 conditioning values, lsd/MultiRobot3-v1 gives 141 (no v1 version: MultiRobot3-v1 "
                           "ships rounds 0-1 as multirobot3_round0_v1, multirobot3_round1_v1)"
                    for name in (f"multirobot3_round{i}" for i in (2, 3))}}


def shipped_models_dir() -> Path:
    """The folder that holds the shipped models (inside the installed package)."""
    return Path(str(files("lsd") / "models"))


def shipped_model_dir(name: str, models: Path | None = None) -> Path:
    """The folder of shipped model ``name`` (a key of :data:`MODELS`), checked to hold a model.

    Args:
        name: the model's name.
        models: look here instead of the package's own folder.

    Raises:
        InvalidInput: an unknown name.
        ModelFileError: no model in that folder.
    """
    if name not in MODELS:
        raise InvalidInput("name", f"one of {sorted(MODELS)}", name)
    folder = (shipped_models_dir() if models is None else Path(models)) / name
    if not (folder / "config.json").is_file():
        raise ModelFileError(f"{folder}: no shipped model here (regenerate with `bash scripts/make_models.sh`)")
    return folder
