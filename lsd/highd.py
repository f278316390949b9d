"""Read a user's own highD copy into lane-change demonstrations (``lsd generate --source highd``).

highD (ika, RWTH Aachen) is free for non-commercial use after an application and may not be
redistributed in any form: this package ships no highD data, nothing derived from it and no model
trained on it, and :func:`check_out_of_package` refuses an output folder inside the installed
packages. Every dataset written from it says so in its manifest (``highd.licence``).

**Files.** For every recording ``NN`` in the folder: ``NN_tracks.csv``, ``NN_tracksMeta.csv`` and
``NN_recordingMeta.csv``, read with :mod:`csv`; the columns of :data:`COLUMNS` are required (a
missing one is a :class:`~planners.errors.ProblemFileError` naming the file and the column).
Only cars (``class == "Car"``) are used.

**Coordinates.** A track row's ``(x, y, width, height)`` is its bounding box in image coordinates
(``y`` down), so the body centre is ``(x + width/2, y + height/2)``. A car of ``drivingDirection``
2 (toward +x) maps to ``(X, Y) = (x, −y)``, one of direction 1 (toward −x) to ``(−x, y)`` (a
rotation by π); velocities and accelerations map alike, so ``X`` points along the travel and ``Y``
to the driver's left in both. The direction's lane markings (``lowerLaneMarkings`` for 2,
``upperLaneMarkings`` for 1, ``;``-separated) map the same way; lane ``k`` (0 = the rightmost) lies
between the ``k``-th and ``k+1``-th markings in increasing ``Y``, its centre at their midpoint, and
a car's lane is the one holding its body centre. The state's point is the rear axle
``r = c − 1.35 (cos ψ, sin ψ)`` (1.35 m = the body centre's offset in :mod:`lsd_envs.worlds.lane_change`)
with ``ψ = atan2(Ẏ, Ẋ)``; its velocity is ``ċ − 1.35 ψ̇ (−sin ψ, cos ψ)`` with
``ψ̇ = (Ẋ Ÿ − Ẏ Ẍ) / (Ẋ² + Ẏ²)``; its acceleration is highD's ``c̈`` (the offset
``1.35 (ψ̈ u⊥ − ψ̇² u)`` is not applied). The 25 Hz frames are resampled to 10 Hz by linear
interpolation (the path), and the ``K`` stored states are linear interpolations of the frames at
the placed phases of the pair's duration (:func:`lsd.demonstrations.placed_phases`), as the drivers
source places its states.

**Pairs.** A lane change is a frame where a car's lane becomes an adjacent one. A *weave pair* is car
``i`` going lane ``a → b`` and car ``j`` going ``b → a`` with the two changes within 6 s and 60 m
(:data:`WEAVE_DT`, :data:`WEAVE_DX`) of each other. When the folder holds no weave pair, *cut-in
pairs* are used: car ``i`` changes into lane ``b`` and ``j`` is the nearest car then in ``b``, within
50 m (:data:`CUTIN_DX`), that does not change lanes within 6 s. The counts of both are recorded.

**Into our problem.** A pair's window runs from 4 s (:data:`PRE`) before its first lane change
(or the first frame both cars share) to the first frame after its last change where both cars are
settled in their final lanes (the goal tolerances of ``lsd/LaneChange-v0``), within 10 s
(:data:`POST`). The pair's lower lane ``a`` becomes our lane 0 and ``b`` our lane 1:
``y = 1.875 + s (Y − c_a)`` with ``s = 3.75 / (c_b − c_a)`` (``ẏ``, ``ÿ`` scaled by ``s`` too, so
the trajectory stays one of the triple integrator); ``x`` is shifted so the rear car's rear axle
starts at 5 m. Red is the car behind at the start, blue the other. Each car's exit is its ``x`` at the
window's end and its target lane the lane it ends in, so the last state is in the goal region. A pair
is *rejected*, with its reason (:data:`REASONS`), when a frame of its window leaves the env's state
bounds (the first coordinate named), fails the env's exact state check (our 4.5 × 1.8 m cars overlap,
leave the road, or exceed the lateral-acceleration limit), never settles, or a track has a gap:
nothing is clipped. Its cost is ``J = T + Σ w ∫ j² dt`` with the jerk the finite difference of the
frames' accelerations.

Example:
    >>> import tempfile
    >>> from pathlib import Path
    >>> from lsd.highd import COLUMNS, read_table
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = Path(d) / "01_recordingMeta.csv"
    ...     _ = path.write_text("id,frameRate,upperLaneMarkings,lowerLaneMarkings\\n1,25,1.0;4.5;8.0,12.0;15.5;19.0\\n")
    ...     table = read_table(path, COLUMNS["recordingMeta"])
    >>> table["frameRate"], table["lowerLaneMarkings"]
    (['25'], ['12.0;15.5;19.0'])
"""

from __future__ import annotations

import csv
import hashlib
import json
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsd_envs.worlds.lane_change import (
    CAR_LENGTH,
    GOAL_SAMPLES,
    GOAL_TOLERANCE,
    LANE_WIDTH,
    NAMES,
    REAR_OVERHANG,
    RESOLUTION,
    WEIGHTS,
    LaneChangeSpec,
    LaneChangeValidity,
    lane_centers,
    lane_change_bounds,
)
from planners.errors import InvalidInput, ProblemFileError

__all__ = ["COLUMNS", "LICENCE", "REASONS", "HighDPair", "check_out_of_package", "find_pairs", "generate_highd",
           "pair_record", "read_recording", "read_table"]

#: the columns read from each file
COLUMNS = {
    "tracks": ("frame", "id", "x", "y", "width", "height", "xVelocity", "yVelocity", "xAcceleration",
               "yAcceleration"),
    "tracksMeta": ("id", "class", "drivingDirection"),
    "recordingMeta": ("frameRate", "upperLaneMarkings", "lowerLaneMarkings"),
}
LICENCE = ("derived from the highD dataset (ika, RWTH Aachen University): non-commercial use only; highD's licence "
           "forbids redistributing the data or anything derived from it, so this dataset (and any model trained on "
           "it) must not be redistributed")
#: rejection reasons of a pair
REASONS = ("left the bounds", "invalid state", "never settled", "track gap", "no goal states")
REAR_OFFSET = CAR_LENGTH / 2 - REAR_OVERHANG      #: rear axle to body centre (m)
WEAVE_DT, WEAVE_DX = 6.0, 60.0                    #: a weave pair's changes are this close in time (s) and x (m)
CUTIN_DX = 50.0                                   #: a cut-in pair's cars are this close at the change (m)
PRE, POST = 4.0, 10.0                             #: the window before the first change, the most after the last (s)
START_X = 5.0                                     #: the rear car's rear axle starts here (m)
PATH_DT = 0.1                                     #: the path's step (10 Hz)
_RECORDING_RE = re.compile(r"^(\d+)_tracks\.csv$")


def read_table(path: Path, columns) -> dict[str, list[str]]:
    """The named columns of a CSV file with a header row, as lists of strings.

    Raises:
        ProblemFileError: the file is empty, or a column is missing (naming the file and the column).
    """
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = [h.strip() for h in next(reader, [])]
        if not header:
            raise ProblemFileError(path.name, "a CSV file with a header row", "an empty file", str(path))
        for column in columns:
            if column not in header:
                raise ProblemFileError(f"{path.name}: column {column}", f"a column of {path.name} (lsd.highd reads "
                                       f"{list(columns)})", f"the columns {header}", str(path))
        index = [header.index(c) for c in columns]
        rows = [[row[i].strip() for i in index] for row in reader if row]
    return {c: [r[k] for r in rows] for k, c in enumerate(columns)}


def _numbers(table: dict, column: str, path: Path) -> np.ndarray:
    try:
        return np.array(table[column], dtype=np.float64)
    except ValueError:
        bad = next(v for v in table[column] if not _is_number(v))
        raise ProblemFileError(f"{path.name}: column {column}", "numbers", bad, str(path)) from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _markings(text: str, column: str, path: Path) -> np.ndarray:
    try:
        m = np.array([float(v) for v in text.split(";") if v.strip()])
    except ValueError:
        raise ProblemFileError(f"{path.name}: column {column}", "';'-separated numbers", text, str(path)) from None
    if m.size < 2:
        raise ProblemFileError(f"{path.name}: column {column}", "at least 2 lane markings", text, str(path))
    return m


@dataclass
class Track:
    """One car of a recording in its direction's frame (module docstring): frames (n,), body centre, velocity and
    acceleration (n, 2) each, its lane (n,; −1 off the marked lanes)."""

    id: int
    direction: int
    frames: np.ndarray
    center: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    lane: np.ndarray


@dataclass
class Recording:
    """A recording's frame rate, its cars, and per direction the lane markings' ``Y`` (increasing)."""

    name: str
    frame_rate: float
    tracks: dict[int, Track]
    markings: dict[int, np.ndarray]


def _direction_map(direction: int) -> np.ndarray:
    """(X, Y) = image (x, y) times this (2,): direction 2 → (x, −y), direction 1 → (−x, y)."""
    return np.array([1.0, -1.0]) if direction == 2 else np.array([-1.0, 1.0])


def read_recording(folder: Path, name: str) -> Recording:
    """Recording ``name`` (``NN``) of a highD folder, its cars in their directions' frames.

    Raises:
        ProblemFileError: a file is missing, lacks a column, or holds a value of the wrong form.
    """
    paths = {kind: folder / f"{name}_{kind}.csv" for kind in COLUMNS}
    for path in paths.values():
        if not path.is_file():
            raise ProblemFileError(path.name, f"a file beside {name}_tracks.csv (highD's three files per recording)",
                                   "no such file", str(path))
    meta = read_table(paths["recordingMeta"], COLUMNS["recordingMeta"])
    if len(meta["frameRate"]) != 1:
        raise ProblemFileError(paths["recordingMeta"].name, "one row", f"{len(meta['frameRate'])} rows",
                               str(paths["recordingMeta"]))
    rate = float(_numbers(meta, "frameRate", paths["recordingMeta"])[0])
    if not rate > 0:
        raise ProblemFileError(f"{paths['recordingMeta'].name}: column frameRate", "a number > 0", rate,
                               str(paths["recordingMeta"]))
    markings = {1: _markings(meta["upperLaneMarkings"][0], "upperLaneMarkings", paths["recordingMeta"]),
                2: _markings(meta["lowerLaneMarkings"][0], "lowerLaneMarkings", paths["recordingMeta"])}
    markings = {d: np.sort(m * _direction_map(d)[1]) for d, m in markings.items()}
    tmeta = read_table(paths["tracksMeta"], COLUMNS["tracksMeta"])
    ids = _numbers(tmeta, "id", paths["tracksMeta"]).astype(np.int64)
    directions = _numbers(tmeta, "drivingDirection", paths["tracksMeta"]).astype(np.int64)
    cars = {int(i): int(d) for i, d, c in zip(ids, directions, tmeta["class"]) if c == "Car"}
    for i, d in cars.items():
        if d not in (1, 2):
            raise ProblemFileError(f"{paths['tracksMeta'].name}: column drivingDirection", "1 or 2",
                                   f"{d} (id {i})", str(paths["tracksMeta"]))
    raw = read_table(paths["tracks"], COLUMNS["tracks"])
    t = {c: _numbers(raw, c, paths["tracks"]) for c in COLUMNS["tracks"]}
    tracks = {}
    track_id = t["id"].astype(np.int64)
    order = np.lexsort((t["frame"], track_id))
    bounds = np.flatnonzero(np.diff(track_id[order])) + 1
    for rows in np.split(order, bounds):
        if not rows.size or int(track_id[rows[0]]) not in cars:
            continue
        i = int(track_id[rows[0]])
        d = cars[i]
        flip = _direction_map(d)
        center = np.stack([t["x"][rows] + t["width"][rows] / 2, t["y"][rows] + t["height"][rows] / 2], 1) * flip
        vel = np.stack([t["xVelocity"][rows], t["yVelocity"][rows]], 1) * flip
        acc = np.stack([t["xAcceleration"][rows], t["yAcceleration"][rows]], 1) * flip
        m = markings[d]
        lane = np.searchsorted(m, center[:, 1]) - 1
        lane[(lane < 0) | (lane >= m.size - 1)] = -1
        tracks[i] = Track(i, d, t["frame"][rows].astype(np.int64), center, vel, acc, lane)
    return Recording(name, rate, tracks, markings)


def recording_names(folder: Path) -> list[str]:
    """The recordings ``NN`` of a folder (its ``NN_tracks.csv`` files), sorted."""
    return sorted(m.group(1) for f in folder.iterdir() if (m := _RECORDING_RE.match(f.name)))


def _changes(track: Track) -> list[tuple[int, int, int, float]]:
    """The lane changes of a track: (frame, from lane, to lane, body-centre X there)."""
    lane = track.lane
    k = np.flatnonzero((lane[1:] != lane[:-1]) & (lane[1:] >= 0) & (lane[:-1] >= 0)
                       & (np.abs(lane[1:] - lane[:-1]) == 1)) + 1
    return [(int(track.frames[j]), int(lane[j - 1]), int(lane[j]), float(track.center[j, 0])) for j in k]


def _lane_at(track: Track, frame: int) -> int | None:
    j = np.searchsorted(track.frames, frame)
    return int(track.lane[j]) if j < track.frames.size and track.frames[j] == frame else None


def _x_at(track: Track, frame: int) -> float | None:
    j = np.searchsorted(track.frames, frame)
    return float(track.center[j, 0]) if j < track.frames.size and track.frames[j] == frame else None


@dataclass
class HighDPair:
    """Two cars of one recording: ``kind`` ``"weave"`` or ``"cut-in"``, their ids, the change frames and the two
    lanes ``a < b`` they use."""

    recording: str
    kind: str
    ids: tuple[int, int]
    change_frames: tuple[int, ...]
    lanes: tuple[int, int]

    def to_dict(self) -> dict:
        return {"recording": self.recording, "kind": self.kind, "ids": list(self.ids),
                "change_frames": list(self.change_frames), "lanes": list(self.lanes)}


def find_pairs(recording: Recording) -> dict[str, list[HighDPair]]:
    """A recording's weave pairs and cut-in pairs (module docstring), in frame order."""
    events = [(i, *c) for i, tr in recording.tracks.items() for c in _changes(tr)]
    events.sort(key=lambda e: (e[1], e[0]))
    f = recording.frame_rate
    weave, cutin = [], []
    for i, fi, a, b, xi in events:
        tr_i = recording.tracks[i]
        for j, fj, a2, b2, xj in events:
            if (j != i and a < b and (a2, b2) == (b, a) and recording.tracks[j].direction == tr_i.direction
                    and abs(fi - fj) <= WEAVE_DT * f and abs(xi - xj) <= WEAVE_DX):
                weave.append(HighDPair(recording.name, "weave", (i, j), (fi, fj), (a, b)))
        best = None
        for j, tr in recording.tracks.items():
            if j == i or tr.direction != tr_i.direction or _lane_at(tr, fi) != b:
                continue
            xj = _x_at(tr, fi)
            near = [c for c in _changes(tr) if abs(c[0] - fi) <= WEAVE_DT * f]
            if xj is not None and abs(xj - xi) <= CUTIN_DX and not near and (best is None or abs(xj - xi) < best[1]):
                best = (j, abs(xj - xi))
        if best is not None:
            cutin.append(HighDPair(recording.name, "cut-in", (i, best[0]), (fi,), (min(a, b), max(a, b))))
    return {"weave": weave, "cut-in": cutin}


def _rear_axle(track: Track, rows: np.ndarray) -> np.ndarray:
    """The rear axle's (x, y, ẋ, ẏ, ẍ, ÿ) (n, 6) at the track's ``rows`` (module docstring)."""
    c, v, a = track.center[rows], track.velocity[rows], track.acceleration[rows]
    psi = np.arctan2(v[:, 1], v[:, 0])
    u = np.stack([np.cos(psi), np.sin(psi)], 1)
    perp = np.stack([-u[:, 1], u[:, 0]], 1)
    speed2 = np.maximum((v**2).sum(1), 1e-12)
    psi_dot = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / speed2
    return np.concatenate([c - REAR_OFFSET * u, v - REAR_OFFSET * psi_dot[:, None] * perp, a], axis=1)


def _settled(states: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Whether both cars are settled in their target lanes (the env's goal tolerances), per state (n,)."""
    tol = GOAL_TOLERANCE
    ok = np.ones(states.shape[0], dtype=bool)
    for c in range(2):
        ok &= np.abs(states[:, 1 + 2 * c] - targets[c]) <= tol["y"]
        ok &= np.abs(states[:, 5 + 2 * c]) <= tol["vy"]
        ok &= np.abs(states[:, 9 + 2 * c]) <= tol["ay"]
        ok &= np.abs(states[:, 8 + 2 * c]) <= tol["ax"]
    return ok


def _joint(recording: Recording, pair: HighDPair) -> tuple[np.ndarray, np.ndarray] | str:
    """The pair's frames (n,) and joint states in our frame (n, 12), red first, over its window; or the
    rejection reason."""
    tr = [recording.tracks[i] for i in pair.ids]
    f = recording.frame_rate
    lo = max(t.frames[0] for t in tr)
    hi = min(t.frames[-1] for t in tr)
    first, last = min(pair.change_frames), max(pair.change_frames)
    frames = np.arange(max(lo, first - int(round(PRE * f))), min(hi, last + int(round(POST * f))) + 1)
    rows = [np.searchsorted(t.frames, frames) for t in tr]
    if any(np.any(r >= t.frames.size) or np.any(t.frames[np.minimum(r, t.frames.size - 1)] != frames)
           for r, t in zip(rows, tr)):
        return "track gap"
    m = recording.markings[tr[0].direction]
    centres = (m[:-1] + m[1:]) / 2
    c_a, c_b = centres[pair.lanes[0]], centres[pair.lanes[1]]
    scale = LANE_WIDTH / (c_b - c_a)
    cars = []
    for t, r in zip(tr, rows):
        s = _rear_axle(t, r)
        s[:, 1] = lane_centers()[0] + scale * (s[:, 1] - c_a)
        s[:, [3, 5]] *= scale
        cars.append(s)
    order = (0, 1) if cars[0][0, 0] <= cars[1][0, 0] else (1, 0)   # red: the car behind at the start
    cars = [cars[k] for k in order]
    shift = START_X - cars[0][0, 0]
    joint = np.empty((frames.size, 12))
    for c, s in enumerate(cars):
        joint[:, 2 * c], joint[:, 2 * c + 1] = s[:, 0] + shift, s[:, 1]
        joint[:, 4 + 2 * c], joint[:, 5 + 2 * c] = s[:, 2], s[:, 3]
        joint[:, 8 + 2 * c], joint[:, 9 + 2 * c] = s[:, 4], s[:, 5]
    return frames, joint


def _lane_of(y: np.ndarray) -> np.ndarray:
    return (np.asarray(y) >= LANE_WIDTH).astype(int)


def pair_record(recording: Recording, pair: HighDPair, seed: int, states_per_problem: int, phases: str = "even",
                dependent: int = 1, store_paths: bool = True, resolution: float = RESOLUTION,
                goal_samples: int = GOAL_SAMPLES) -> dict:
    """One pair as a record of :mod:`lsd.dataset_format` (problem ``seed``) plus ``highd`` (the pair, its outcome
    and, if rejected, the reason); ``solved`` is whether it was accepted."""
    from lsd.demonstrations import placed_phases
    from lsd_envs.nontrivial import direct_connection_free

    t0 = time.perf_counter()
    info = {**pair.to_dict(), "seed": int(seed), "accepted": False, "reason": None}
    out = {"seed": int(seed), "solved": False, "highd": info}
    got = _joint(recording, pair)
    if isinstance(got, str):
        info["reason"] = got
        return out
    frames, joint = got
    f = recording.frame_rate
    bounds = lane_change_bounds()
    outside = (joint < bounds[0]) | (joint > bounds[1])
    # the end: the first frame after the last change where both cars are settled in the lanes they end in
    after = frames >= max(pair.change_frames)
    targets = lane_centers()[_lane_of(joint[-1, [1, 3]])]
    settled = np.flatnonzero(after & _settled(joint, targets))
    if not settled.size:
        info["reason"] = "never settled"
        return out
    end = int(settled[0])
    frames, joint, outside = frames[:end + 1], joint[:end + 1], outside[:end + 1]
    if outside.any():
        info["reason"] = f"left the bounds ({NAMES[int(np.flatnonzero(outside.any(0))[0])]})"
        return out
    if not LaneChangeValidity()(joint).all():
        info["reason"] = "invalid state"
        return out
    spec = LaneChangeSpec(start=joint[0].copy(), exit_x=joint[-1, [0, 2]].copy(),
                          exit_lane=_lane_of(joint[-1, [1, 3]]), resolution=float(resolution))
    spec.goal_states = spec.draw_goal_states(goal_samples, np.random.default_rng([0x41D, int(seed)]))
    if spec.goal_states is None or not spec.goal_region(center=np.zeros(12)).contains(joint[-1:])[0]:
        info["reason"] = "no goal states"
        return out
    times = (frames - frames[0]) / f
    duration = float(times[-1])
    jerk = np.diff(joint[:, 8:], axis=0) * f
    w = np.tile(np.asarray(WEIGHTS, dtype=np.float64), 2)
    cost = duration + float(((jerk**2) @ w).sum() / f)
    path_t = np.append(np.arange(0.0, duration - 1e-9, PATH_DT), duration)
    phase = placed_phases(int(states_per_problem), phases, int(dependent))
    info.update(accepted=True, duration=round(duration, 6), cost=cost,
                red_leads=bool(joint[-1, 0] > joint[-1, 2]), frames=[int(frames[0]), int(frames[-1])])
    out.update(solved=True, run_costs=[cost], cost=cost, y=spec.conditioning_vector().astype(np.float32),
               problem_json=json.dumps(spec.to_dict(), separators=(",", ":")),
               path=interpolate(times, joint, path_t) if store_paths else None,
               x=interpolate(times, joint, phase * duration).astype(np.float32), phase=phase.astype(np.float32),
               spacing=None, n_invalid=0, rejected_draws=0, trivial=direct_connection_free(spec.to_problem()),
               time_s=time.perf_counter() - t0)
    return out


def interpolate(times: np.ndarray, states: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``states`` (n, d) at ``times`` (n,), linearly interpolated at ``at`` (k,): (k, d)."""
    return np.stack([np.interp(at, times, states[:, j]) for j in range(states.shape[1])], axis=1)


def check_out_of_package(out, field: str = "out") -> None:
    """Refuse an output folder inside an installed package of this project (``planners``, ``lsd_envs``,
    ``wrappers``, ``lsd``, so also ``lsd/models``): highD's licence forbids redistributing anything derived from it,
    and what lies in a package folder ships with it.

    Raises:
        InvalidInput: ``out`` lies inside one of them.
    """
    import lsd
    import lsd_envs
    import planners
    import wrappers

    path = Path(out).resolve()
    for module in (planners, lsd_envs, wrappers, lsd):
        root = Path(module.__file__).resolve().parent
        if path == root or root in path.parents:
            raise InvalidInput(field, "a folder outside the installed packages (highD's licence forbids "
                               "redistributing data derived from it, and a package folder ships)",
                               f"{out} (inside {root})")


def folder_digest(folder: Path, names: list[str]) -> str:
    """sha256 over the recordings' three files (names and bytes), in order."""
    h = hashlib.sha256()
    for name in names:
        for kind in COLUMNS:
            path = folder / f"{name}_{kind}.csv"
            h.update(path.name.encode() + b"\0")
            with open(path, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
    return h.hexdigest()


def generate_highd(config, *, progress: bool = True, on_shard=None) -> dict:
    """``lsd generate --source highd``: the accepted pairs of ``config.highd_dir`` as a dataset of
    :mod:`lsd.dataset_format` in ``config.out`` (problem ``first_seed + i`` is accepted pair ``i``, at most
    ``n_problems`` of them); the manifest's ``highd`` holds the licence, the pair counts, the rejections by reason
    and every pair. A complete dataset of the same settings and files is returned as it is.

    Raises:
        InvalidInput: no recordings in the folder, or no accepted pair.
        ProblemFileError: a file or column is missing or malformed.
        DatasetError: ``out`` holds a dataset of other settings (and not ``overwrite``).
    """
    import sys

    from lsd.dataset_format import new_manifest, write_manifest, write_shard
    from lsd.directory_lock import DirectoryLock
    from lsd.generate import _start
    from lsd_envs.registration import make_env

    check_out_of_package(config.out)
    folder = Path(config.highd_dir)
    if not folder.is_dir():
        raise InvalidInput("highd_dir", "a folder holding a highD copy", f"{folder} (not a folder)")
    names = recording_names(folder)
    if not names:
        raise InvalidInput("highd_dir", "a folder holding highD's NN_tracks.csv, NN_tracksMeta.csv and "
                           "NN_recordingMeta.csv", f"{folder} (no NN_tracks.csv)")
    env = make_env(config.env_id, **config.env_kwargs)
    unwrapped = env.unwrapped
    resolution = float(getattr(unwrapped, "resolution", RESOLUTION))
    goal_samples = int(getattr(unwrapped, "goal_samples", GOAL_SAMPLES))
    recordings = [read_recording(folder, n) for n in names]
    found = [find_pairs(r) for r in recordings]
    counts = {kind: sum(len(p[kind]) for p in found) for kind in ("weave", "cut-in")}
    kind = "weave" if counts["weave"] else "cut-in"
    records, pairs, rejected = [], [], {r: 0 for r in REASONS}
    for rec, p in zip(recordings, found):
        for pair in p[kind]:
            if config.n_problems is not None and len(records) == config.n_problems:
                break
            r = pair_record(rec, pair, config.first_seed + len(records), config.states_per_problem, config.phases,
                            config.dependent, config.store_paths, resolution, goal_samples)
            pairs.append(r["highd"])
            if r["solved"]:
                records.append(r)
            else:
                rejected[r["highd"]["reason"].split(" (")[0]] += 1
    summary = {"licence": LICENCE, "folder": str(folder), "recordings": names, "pairs_found": counts,
               "pairs_used": kind, "accepted": len(records), "rejected": rejected, "pairs": pairs}
    if progress:
        print(f"highD: {counts['weave']} weave pairs, {counts['cut-in']} cut-in pairs in {len(names)} recordings; "
              f"using {kind} pairs: {len(records)} accepted, {sum(rejected.values())} rejected {rejected}",
              file=sys.stderr)
    if not records:
        raise InvalidInput("highd_dir", "a highD copy with at least one accepted pair",
                           f"{folder}: {counts} found, none accepted (rejected: {rejected})")
    config.n_problems = len(records)
    settings = config.record(None)
    settings["highd_sha256"] = folder_digest(folder, names)
    directory = Path(config.out)
    directory.mkdir(parents=True, exist_ok=True)
    env.reset(options={"problem": json.loads(records[0]["problem_json"])})   # the env takes the problems
    with DirectoryLock(directory, "lsd generate"):
        manifest = _start(config, directory, settings)
        if manifest is not None and manifest.get("complete"):
            return manifest
        n_shards = -(-len(records) // config.shard_size)
        manifest = new_manifest(settings, unwrapped, n_shards)
        manifest["seeds"]["rule"] = ("problem first + i is accepted highD pair i (highd.pairs lists every pair "
                                     "examined, with its seed if accepted); its problem is in problems_json")
        manifest["recipe"] = (f"highD {kind} pairs of the user's copy (lsd.highd): rear-axle states of both cars in "
                              f"the env's frame, 25 Hz frames linearly resampled; {config.states_per_problem} "
                              "states of each accepted pair at fractions of its duration")
        manifest["licence"] = LICENCE
        manifest["highd"] = summary
        for i in range(n_shards):
            part = records[i * config.shard_size:(i + 1) * config.shard_size]
            entry = write_shard(directory, i, part, 12, 16, 1, config.store_paths)
            entry["highd"] = [r["highd"] for r in part]
            manifest["shards"].append(entry)
            write_manifest(directory, manifest)
            if on_shard is not None:
                on_shard(entry)
    return manifest
