import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lsd_envs.worlds import load_problem, problem_from_dict, problem_to_dict, random_box_world, save_problem
from planners.errors import InvalidProblem, ProblemFileError


def spec_dict(seed=0, dim=2):
    return problem_to_dict(random_box_world(dim, seed))


def test_schema_keys_exact():
    data = spec_dict()
    assert list(data) == ["dim", "bounds", "boxes", "start", "goal", "goal_radius"]
    assert len(data["boxes"]) == 10 and len(data["boxes"][0]) == 2 and len(data["boxes"][0][0]) == 2


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.sampled_from([2, 3]))
def test_round_trip_exact(tmp_path_factory, seed, dim):
    spec = random_box_world(dim, seed)
    path = tmp_path_factory.mktemp("p") / "p.json"
    save_problem(spec, path)
    again = load_problem(path)
    for name in ("low", "high", "boxes", "start", "goal"):
        assert np.array_equal(getattr(again, name), getattr(spec, name))
    assert again.goal_radius == spec.goal_radius
    assert problem_to_dict(again) == json.loads(path.read_text())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False), min_size=2, max_size=2))
def test_arbitrary_floats_round_trip(start):
    data = spec_dict()
    data["start"] = start
    spec = problem_from_dict(data)
    assert problem_to_dict(spec)["start"] == start


def test_extra_keys_kept():
    data = spec_dict()
    data["note"] = "hello"
    assert problem_to_dict(problem_from_dict(data))["note"] == "hello"


@pytest.mark.parametrize("field", ["dim", "bounds", "boxes", "start", "goal", "goal_radius"])
def test_missing_field(field):
    data = spec_dict()
    del data[field]
    with pytest.raises(ProblemFileError, match=f"{field}: expected this field to be present"):
        problem_from_dict(data)


def test_box_of_wrong_dimension_names_the_box():
    data = spec_dict()
    data["boxes"][3] = [[0.1, 0.1, 0.1], [0.2, 0.2, 0.2]]
    with pytest.raises(ProblemFileError, match=r"boxes\[3\]: expected .*dimension 2"):
        problem_from_dict(data)


@pytest.mark.parametrize("key,value,match", [
    ("start", [0.1], "start: expected a list of 2 numbers"),
    ("goal", [0.1, float("nan")], "goal: expected finite numbers"),
    ("goal_radius", 0, "goal_radius: expected a finite number > 0"),
    ("dim", "2", "dim: expected an integer"),
    ("bounds", [[0, 0], [0, 1]], "bounds: expected high > low"),
])
def test_bad_fields(key, value, match):
    data = spec_dict()
    data[key] = value
    with pytest.raises(ProblemFileError, match=match):
        problem_from_dict(data)


def test_corrupt_file_names_the_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"dim": 2, "bounds": [')
    with pytest.raises(ProblemFileError, match="broken.json: file: expected valid JSON"):
        load_problem(path)
    with pytest.raises(ProblemFileError, match="readable"):
        load_problem(tmp_path / "missing.json")


def test_start_in_obstacle_is_caught_when_building_the_problem():
    data = spec_dict()
    box = data["boxes"][0]
    data["start"] = [(box[0][0] + box[1][0]) / 2, (box[0][1] + box[1][1]) / 2]
    with pytest.raises(InvalidProblem, match="start: expected a collision-free state"):
        problem_from_dict(data).to_problem()
