"""The problem core: OMPL's boundaries, batched. See each module for its example."""

from planners.core.boxes import BoxObstacles
from planners.core.connection import ConnectionModel, StraightLine, unit_ball_volume
from planners.core.goal import BallGoal, BoxGoal, GoalRegion
from planners.core.graph import NeighborGraph
from planners.core.motion import (
    ConservativeMotionValidator,
    DiscreteMotionValidator,
    MotionValidator,
    SegmentBoxValidator,
)
from planners.core.problem import PlanningProblem, box_world_problem
from planners.core.space import BoxStateSpace

__all__ = [
    "BallGoal",
    "BoxGoal",
    "BoxObstacles",
    "BoxStateSpace",
    "ConnectionModel",
    "ConservativeMotionValidator",
    "DiscreteMotionValidator",
    "GoalRegion",
    "MotionValidator",
    "NeighborGraph",
    "PlanningProblem",
    "SegmentBoxValidator",
    "StraightLine",
    "box_world_problem",
    "unit_ball_volume",
]
