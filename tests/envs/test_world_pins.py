"""Pinned problems: the same seed draws the same problem dict and conditioning vector, across refactors.

A change here is a behaviour change: it needs a new env version (`-vN`), not a new pin.
"""

import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest

import lsd_envs  # noqa: F401
from lsd_envs.registration import ENVS

#: (id, seed) -> (sha256 of json.dumps(problem_dict()) (key order counts), sha256 of the float32 conditioning vector)
PINS = {
    ("lsd/Geometric2D-v0", 0): ("f1b14d62e0c39c8f", "8a92710d91077961"),
    ("lsd/Geometric2D-v0", 1): ("c874bc1d226aff0c", "62144ff5c98113ed"),
    ("lsd/Geometric2D-v0", 7): ("e33bcecfe1b54ee7", "fc2a70b87978388b"),
    ("lsd/Geometric3D-v0", 0): ("4b97c9ca9c104913", "4150a7c69d6faf53"),
    ("lsd/Geometric3D-v0", 1): ("95ae20f394b86db5", "cf86b2d1d6f3201e"),
    ("lsd/Geometric3D-v0", 7): ("e24a12ea2637c6ed", "19515d17d9e67f06"),
    ("lsd/MazeHigh-v0", 0): ("bba837d8dd554f38", "393a1dc4f06f26fd"),
    ("lsd/MazeHigh-v0", 1): ("f86f68e202e711c9", "9199f2df330da1ed"),
    ("lsd/MazeHigh-v0", 7): ("56a73465711f2998", "54d59e28ede11033"),
    ("lsd/MazeLow-v0", 0): ("e6260cbaf1669ac1", "952e046a3928c403"),
    ("lsd/MazeLow-v0", 1): ("be8439333eeb7b35", "e53f0b39d488b494"),
    ("lsd/MazeLow-v0", 7): ("e80d34d279c30353", "0dd8eccf84938bb7"),
    ("lsd/MazeMedium-v0", 0): ("9c3b863bb5ae4967", "721c9075f25d914a"),
    ("lsd/MazeMedium-v0", 1): ("f8f971847dfca68e", "ce55fec8c57dfe71"),
    ("lsd/MazeMedium-v0", 7): ("5c2cfc5c2638a427", "590e72dae58ce5f9"),
    ("lsd/MazeMixed-v0", 0): ("2599dea5cc7c97a9", "81fd98a757b83f0f"),  # high
    ("lsd/MazeMixed-v0", 1): ("7ab20c0f4da7e923", "4cd4ae1b976f7c39"),  # medium
    ("lsd/MazeMixed-v0", 7): ("2683ecb72a35d2da", "d07d36f24adbdbf7"),  # high
    ("lsd/NarrowGap2D-v0", 0): ("2862a71deecfdb42", "6b45e0ed49c5a13f"),
    ("lsd/NarrowGap2D-v0", 1): ("5df085836ec7dd1b", "bf159df767dec681"),
    ("lsd/NarrowGap2D-v0", 7): ("0217ebb9504c70cf", "f45e20556040b582"),
    ("lsd/NarrowPassage-v0", 0): ("e5004dcfb990f621", "3359f2e7091ec6e3"),
    ("lsd/NarrowPassage-v0", 1): ("be353b122638b266", "9238ed2b5412365c"),
    ("lsd/NarrowPassage-v0", 7): ("cc34c7f20e529541", "e1e2db9134a8042e"),
    ("lsd/Chain8-v0", 0): ("a89de708f72b9ba3", "01bc6f3f0d8277c2"),
    ("lsd/Chain8-v0", 1): ("51977d82ef6827f4", "35cff8462a5cb73a"),
    ("lsd/Chain8-v0", 7): ("b9d920790bcef1be", "e9054d6bcd0735c2"),
    ("lsd/MultiRobot3-v0", 0): ("f67d8059800c338f", "bbdbc91fcd2fad3e"),
    ("lsd/MultiRobot3-v0", 1): ("a736d1034af912ed", "ad2edca63ac9d71d"),
    ("lsd/MultiRobot3-v0", 7): ("b25eb9128c90ffd5", "4ee580541d970744"),
    ("lsd/Spacecraft-v0", 0): ("4edf0b638158a4e9", "d04dde40b24f308f"),
    ("lsd/Spacecraft-v0", 1): ("4413dcb0397eb5ff", "fbefc56e70ed523d"),
    ("lsd/Spacecraft-v0", 7): ("ec335141d667f10f", "6a08b635891b259f"),
    ("lsd/LaneChange-v0", 0): ("67f8e20fa090d062", "be7612a0d7809555"),
    ("lsd/LaneChange-v0", 1): ("647831d78fae6f32", "1f3d6e65ad6c4843"),
    ("lsd/LaneChange-v0", 7): ("d8f5033b567804e7", "e0e4d1676284fbf6"),
    ("lsd/Chain8-v1", 0): ("c663c6c82af10488", "b9c43e27f56a1fd4"),
    ("lsd/Chain8-v1", 1): ("304d83e5e071acac", "9cfe2b60979f161a"),
    ("lsd/Chain8-v1", 7): ("418b28263131686e", "456d9f303ff30ca1"),
    ("lsd/MultiRobot3-v1", 0): ("e67756315d2246ed", "148f74c3a37e9607"),
    ("lsd/MultiRobot3-v1", 1): ("0312666d524af714", "61bbf80fc8f518b3"),
    ("lsd/MultiRobot3-v1", 7): ("159bd635ebb821be", "9fda9bfcf8faae0d"),
    ("lsd/Geometric2D-v1", 0): ("19531828e0c5102a", "6303515c595b752a"),
    ("lsd/Geometric2D-v1", 1): ("9f439bec0c36c1ef", "682627089bc6d450"),
    ("lsd/Geometric2D-v1", 7): ("462f3e615da6d7c8", "ef0a789936f7c895"),
    ("lsd/Geometric3D-v1", 0): ("5a78979a9a6fcf65", "64eaf6d53585da50"),
    ("lsd/Geometric3D-v1", 1): ("bfa0a514978864af", "4fba8790e46785b0"),
    ("lsd/Geometric3D-v1", 7): ("3949434246bd5fe3", "d996b3b64827702c"),
    ("lsd/NarrowPassage-v1", 0): ("fedfb50f17064ec1", "79c2fff13568d0b2"),
    ("lsd/NarrowPassage-v1", 1): ("be353b122638b266", "9238ed2b5412365c"),  # = v0's seed 1 (non-trivial there)
    ("lsd/NarrowPassage-v1", 7): ("b76028ab9e67bf7e", "4a2ab888dafe217a"),
    ("lsd/Spacecraft-v1", 0): ("5c913e0fdae1cd13", "e032eabefeff5313"),
    ("lsd/Spacecraft-v1", 1): ("6ec67cb7b07729cd", "a7ac70dbd87092c8"),
    ("lsd/Spacecraft-v1", 7): ("f832c361b9062d23", "b435230b67f7cd78"),
    ("lsd/MazeHigh-v1", 0): ("ec589aac00bf8096", "7d43e59532004f83"),
    ("lsd/MazeHigh-v1", 1): ("6056e33ded1c66c2", "b127c1a24715adb4"),
    ("lsd/MazeHigh-v1", 7): ("f5d8c76ffdd8de39", "d32da6f748f3a633"),
    ("lsd/MazeLow-v1", 0): ("6c7d24a5168d5f3a", "24992e620fe326dd"),
    ("lsd/MazeLow-v1", 1): ("d92f47309f47097b", "7c0aed16267ef727"),
    ("lsd/MazeLow-v1", 7): ("1fa07c6dbcfb265b", "fcf9e475a9037631"),
    ("lsd/MazeMedium-v1", 0): ("dc06bc6988cfce50", "4b1df8c9eeab4856"),
    ("lsd/MazeMedium-v1", 1): ("0642b4d888d013c5", "a4009ce6617f084d"),
    ("lsd/MazeMedium-v1", 7): ("c095f63812ef856a", "9943f0efd58c4e3e"),
    ("lsd/MazeMixed-v1", 0): ("8234201911e7e611", "453895ffddb15ad9"),  # high
    ("lsd/MazeMixed-v1", 1): ("4b23bdbe528aeb34", "99b0401fb2a59c7c"),  # medium
    ("lsd/MazeMixed-v1", 7): ("57cc239767eadfc6", "999bedafc4a5474e"),  # high
}


def _digest_dict(data: dict) -> str:
    return hashlib.sha256(json.dumps(data).encode()).hexdigest()[:16]


def _digest_vector(y: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(y, dtype=np.float32).tobytes()).hexdigest()[:16]


def test_every_registered_id_is_pinned():
    assert {env_id for env_id, _ in PINS} == set(ENVS)


@pytest.mark.parametrize(("env_id", "seed"), sorted(PINS))
def test_problem_dict_and_conditioning_are_pinned(env_id, seed):
    env = gym.make(env_id)
    env.reset(seed=seed)
    want_dict, want_vector = PINS[env_id, seed]
    assert _digest_dict(env.unwrapped.problem_dict()) == want_dict
    assert _digest_vector(env.unwrapped.conditioning_vector()) == want_vector


def test_readable_pins():
    """A few values in the clear, so a failing digest above can be told apart from a schema change."""
    env = gym.make("lsd/NarrowPassage-v0")
    env.reset(seed=0)
    data = env.unwrapped.problem_dict()
    assert list(data) == ["system", "world", "dim", "position_dims", "bounds", "boxes", "start", "goal",
                          "goal_tolerance", "resolution", "gaps", "wall_thickness"]
    assert data["gaps"]["g1x"] == 0.05536490990903111 and data["gaps"]["g3x"] == 0.4870357691743405
    assert data["start"][0] == 0.595972198190462
    env = gym.make("lsd/MazeLow-v0")
    env.reset(seed=0)
    data = env.unwrapped.problem_dict()
    assert list(data) == ["system", "world", "dim", "position_dims", "bounds", "boxes", "start", "goal",
                          "goal_tolerance", "resolution", "maze"]
    assert data["start"] == [0.826861030114898, 0.5373150982241826, 0.1495981898580574, -0.08885663763008411]
    env = gym.make("lsd/Geometric2D-v0")
    env.reset(seed=0)
    assert list(env.unwrapped.problem_dict()) == ["dim", "bounds", "boxes", "start", "goal", "goal_radius"]
