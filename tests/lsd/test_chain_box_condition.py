"""The chain's cubes as a set condition (``lsd train --condition boxes`` on Chain8-v1, issue #24): the chain's
obstacles live in its workspace, not in its joint space, and the set holds them in place of the voxel grid."""

from __future__ import annotations

import numpy as np
import pytest

from lsd_envs.registration import make_env
from planners.core import box_world_problem
from planners.errors import InvalidInput
from wrappers.obstacle_sets import box_condition, box_set, condition_record, obstacle_boxes


def test_the_chain_s_workspace_cubes_are_its_set_and_replace_the_voxel_grid():
    env = make_env("lsd/Chain8-v1")
    env.reset(seed=3)
    base = env.unwrapped
    problem, cubes = base.problem, np.asarray(base.world.boxes)
    assert problem.boxes is None and cubes.shape[1:] == (2, 3)  # no joint-space boxes: the cubes are the workspace's
    lo, hi = obstacle_boxes(problem)
    np.testing.assert_array_equal(lo, cubes[:, 0])
    np.testing.assert_array_equal(hi, cubes[:, 1])
    s = box_set(problem, 30)
    assert s.shape == (30, 7) and s[:, -1].sum() == len(cubes)
    np.testing.assert_allclose(s[: len(cubes), :6], cubes.reshape(len(cubes), 6), rtol=1e-6)
    assert not s[len(cubes):].any()  # empty slots stay all zero
    vector = base.conditioning_vector()
    y = box_condition(vector, problem, 30)
    assert y.shape == (16 + 30 * 7,)  # start, goal, then the slots in place of the 11^3 voxels
    np.testing.assert_array_equal(y[:16], vector[:16])
    record = condition_record(vector, problem, 30)
    assert (record["box_dim"], record["grid_size"], record["vector_dim"]) == (3, 11**3, 16 + 11**3)


def test_state_space_boxes_come_first_and_malformed_workspace_corners_are_refused():
    problem = box_world_problem(([0, 0], [1, 1]), [([0.4, 0.4], [0.6, 0.6])], [0.1, 0.1], [0.9, 0.9], 0.05)
    lo, hi = obstacle_boxes(problem)
    assert lo.tolist() == [[0.4, 0.4]] and hi.tolist() == [[0.6, 0.6]]
    env = make_env("lsd/Chain8-v1")
    env.reset(seed=3)
    chain = env.unwrapped.problem
    chain.scene = {**chain.scene, "boxes": np.zeros((4, 3))}
    with pytest.raises(InvalidInput, match=r"scene\['boxes'\]"):
        obstacle_boxes(chain)
    chain.scene = {key: value for key, value in chain.scene.items() if key != "boxes"}
    with pytest.raises(InvalidInput, match="problem.boxes"):
        box_set(chain, 30)
