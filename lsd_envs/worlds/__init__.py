"""Problem worlds: random generators and the JSON interchange format, one module per world.

:mod:`~lsd_envs.worlds.box_world` (geometric cubes), and the double-integrator
worlds :mod:`~lsd_envs.worlds.narrow_passage` and :mod:`~lsd_envs.worlds.maze`
over their shared frame :mod:`~lsd_envs.worlds.double_integrator`;
:mod:`~lsd_envs.worlds.problem_io` reads and writes problem files of every kind.
"""

from lsd_envs.worlds.box_world import BoxWorldSpec, random_box_world
from lsd_envs.worlds.maze import MazeSpec, maze_world
from lsd_envs.worlds.narrow_passage import NarrowPassageSpec, narrow_passage_world
from lsd_envs.worlds.problem_io import (
    load_planning_problem,
    load_problem,
    planning_problem_from_dict,
    problem_from_dict,
    problem_to_dict,
    save_problem,
)

__all__ = ["BoxWorldSpec", "random_box_world", "load_problem", "save_problem", "problem_from_dict", "problem_to_dict",
           "NarrowPassageSpec", "narrow_passage_world", "MazeSpec", "maze_world", "load_planning_problem",
           "planning_problem_from_dict"]
