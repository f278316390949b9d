"""`lsd generate --source highd`: synthetic recordings in highD's CSV layout, made here (no real rows), read into
lane-change demonstrations; the coordinate transform checked against the constructed motion, and the refusals."""

import json
from pathlib import Path

import numpy as np
import pytest

import lsd
from lsd.cli import main
from lsd.dataset_format import MANIFEST, load_dataset, load_shard
from lsd.generate import GenerateConfig, generate_dataset
from lsd.highd import COLUMNS, LICENCE, REAR_OFFSET, find_pairs, read_recording
from lsd_envs.worlds.lane_change import LANE_WIDTH, LaneChangeSpec, lane_centers
from planners.errors import InvalidInput, ProblemFileError

ENV = "lsd/LaneChange-v0"
RATE = 25.0
#: the lower (direction 2) lanes' markings in image y (down): lanes of 3.6 m; Y = −y, so lane 0 is y in (23.6, 27.2)
LOWER = (20.0, 23.6, 27.2)
UPPER = (8.0, 11.6, 15.2)
LANE_C = (-(LOWER[1] + LOWER[2]) / 2, -(LOWER[0] + LOWER[1]) / 2)    #: lane centres in the direction's Y
T_END, T0, T_LC = 16.0, 3.0, 5.0                                     #: track length, change start, duration (s)


def quintic(t, y0, y1):
    """A minimum-jerk move y0 → y1 over [T0, T0 + T_LC] and its first three derivatives."""
    s = np.clip((t - T0) / T_LC, 0.0, 1.0)
    d, inside = y1 - y0, (t > T0) & (t < T0 + T_LC)
    y = y0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T_LC * inside
    a = d * (60 * s - 180 * s**2 + 120 * s**3) / T_LC**2 * inside
    j = d * (60 - 360 * s + 360 * s**2) / T_LC**3 * inside
    return y, v, a, j


def rear_axle_motion(t, x0, speed, lane_from, lane_to):
    """The constructed rear-axle motion in the direction's frame: constant speed along X, a quintic in Y.
    Returns (r, ṙ, r̈) (n, 2) each and ψ̇, ψ̈ (n,)."""
    y, vy, ay, jy = quintic(t, LANE_C[lane_from], LANE_C[lane_to])
    r = np.stack([x0 + speed * t, y], 1)
    v = np.stack([np.full_like(t, speed), vy], 1)
    a = np.stack([np.zeros_like(t), ay], 1)
    q = speed**2 + vy**2
    psi_dot = speed * ay / q
    psi_ddot = speed * jy / q - 2 * speed * ay**2 * vy / q**2
    return r, v, a, psi_dot, psi_ddot


def body_centre_rows(t, r, v, a, psi_dot, psi_ddot, length=4.6, width=1.9):
    """highD's columns for the motion: bounding box (image y down, direction 2) and the centre's derivatives."""
    psi = np.arctan2(v[:, 1], v[:, 0])
    u = np.stack([np.cos(psi), np.sin(psi)], 1)
    perp = np.stack([-u[:, 1], u[:, 0]], 1)
    c = r + REAR_OFFSET * u
    cv = v + REAR_OFFSET * psi_dot[:, None] * perp
    ca = a + REAR_OFFSET * (psi_ddot[:, None] * perp - psi_dot[:, None] ** 2 * u)
    flip = np.array([1.0, -1.0])
    c, cv, ca = c * flip, cv * flip, ca * flip
    return {"x": c[:, 0] - length / 2, "y": c[:, 1] - width / 2, "width": np.full_like(t, length),
            "height": np.full_like(t, width), "xVelocity": cv[:, 0], "yVelocity": cv[:, 1],
            "xAcceleration": ca[:, 0], "yAcceleration": ca[:, 1]}


#: the cars of a recording: (id, class, x0, speed, lane from, lane to)
CARS = ((1, "Car", 50.0, 30.0, 0, 1), (2, "Car", 95.0, 27.0, 1, 0), (3, "Truck", 60.0, 24.0, 1, 0))


def write_recording(folder: Path, name: str, speed_scale: float = 1.0, drop: str | None = None) -> None:
    """Recording ``name``: the cars of :data:`CARS` for 16 s at 25 Hz in highD's three CSV layouts (with the extra
    columns highD has), ``drop`` a column left out of the tracks file."""
    t = np.arange(int(T_END * RATE)) / RATE
    track_cols = [*COLUMNS["tracks"], "laneId", "dhw"]
    rows = []
    for i, _, x0, speed, lf, lt in CARS:
        cols = body_centre_rows(t, *rear_axle_motion(t, x0, speed * speed_scale, lf, lt))
        for k in range(t.size):
            values = {"frame": k + 1, "id": i, "laneId": 0, "dhw": 0.0, **{c: cols[c][k] for c in cols}}
            rows.append([repr(float(values[c])) if c not in ("frame", "id", "laneId") else str(values[c])
                         for c in track_cols if c != drop])
    header = ",".join(c for c in track_cols if c != drop)
    (folder / f"{name}_tracks.csv").write_text(header + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    meta = ["id,width,height,initialFrame,finalFrame,numFrames,class,drivingDirection,numLaneChanges"]
    meta += [f"{i},4.6,1.9,1,{t.size},{t.size},{cls},2,1" for i, cls, *_ in CARS]
    (folder / f"{name}_tracksMeta.csv").write_text("\n".join(meta) + "\n")
    (folder / f"{name}_recordingMeta.csv").write_text(
        "id,frameRate,locationId,speedLimit,upperLaneMarkings,lowerLaneMarkings\n"
        f"{int(name)},{RATE:g},1,-1.0,{';'.join(map(str, UPPER))},{';'.join(map(str, LOWER))}\n")


@pytest.fixture(scope="module")
def highd_dir(tmp_path_factory):
    """Recording 01 (a weave pair that fits) and 02 (the same at 1.3x the speed: red leaves the speed bounds)."""
    folder = tmp_path_factory.mktemp("highd")
    write_recording(folder, "01")
    write_recording(folder, "02", speed_scale=1.3)
    return folder


@pytest.fixture(scope="module")
def dataset(highd_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    return out, generate_dataset(out, ENV, None, source="highd", highd_dir=highd_dir, states_per_problem=6,
                                 shard_size=4, progress=False)


def test_the_weave_pair_is_found_among_the_cars_only(highd_dir):
    rec = read_recording(highd_dir, "01")
    assert sorted(rec.tracks) == [1, 2]                                  # the truck is left out
    pairs = find_pairs(rec)
    assert [(p.ids, p.lanes) for p in pairs["weave"]] == [((1, 2), (0, 1))] and pairs["cut-in"] == []
    # car 1's centre crosses the lane marking between lanes 0 and 1 where the constructed motion says
    t = np.arange(int(T_END * RATE)) / RATE
    r, v, *_ = rear_axle_motion(t, 50.0, 30.0, 0, 1)
    centre_y = r[:, 1] + REAR_OFFSET * np.sin(np.arctan2(v[:, 1], v[:, 0]))
    assert pairs["weave"][0].change_frames[0] == 1 + int(np.flatnonzero(centre_y > -LOWER[1])[0])


def test_the_pair_states_match_the_constructed_motion_in_our_frame(dataset):
    out, manifest = dataset
    x, y, _ = load_dataset(out)
    info = manifest["highd"]
    assert info["pairs_found"] == {"weave": 2, "cut-in": 0} and info["pairs_used"] == "weave"
    assert info["accepted"] == 1 and info["rejected"]["left the bounds"] == 1
    assert [p["reason"] for p in info["pairs"]] == [None, "left the bounds (vx_r)"]
    assert x.shape == (6, 12) and manifest["counts"]["solved"] == 1
    first, last = info["pairs"][0]["frames"]
    t0, t1 = (first - 1) / RATE, (last - 1) / RATE
    assert first == info["pairs"][0]["change_frames"][0] - 4 * RATE           # 4 s before the first change
    times = t0 + np.linspace(0.0, 1.0, 6) * (t1 - t0)
    scale = LANE_WIDTH / (LANE_C[1] - LANE_C[0])
    # the truth: red = car 1 (behind at the start), blue = car 2; y mapped lane 0 -> 1.875, lane 1 -> 5.625
    dense = np.linspace(t0, t1, 4001)
    want, tol = np.empty((6, 12)), np.empty(12)
    for c, (_, _, x0, speed, lf, lt) in enumerate(CARS[:2]):
        r, v, a, pd, pdd = rear_axle_motion(times, x0, speed, lf, lt)
        want[:, 2 * c] = r[:, 0] - (50.0 + 30.0 * t0) + 5.0
        want[:, 2 * c + 1] = lane_centers()[0] + scale * (r[:, 1] - LANE_C[0])
        want[:, [4 + 2 * c, 5 + 2 * c]] = v * [1, scale]
        want[:, [8 + 2 * c, 9 + 2 * c]] = a * [1, scale]
        # the derived tolerance: the rear axle is found from the centre's heading ψ_c, off ψ by at most
        # δψ = 1.35 max|ψ̇| / min speed, so positions are off by <= 1.35 δψ (x twice: red's start sets the shift);
        # velocities by <= 1.35 (max|ψ̇ − ψ̇_c| + max|ψ̇| δψ) with |ψ̇ − ψ̇_c| <= 1.35 max|ψ̈| / min speed;
        # accelerations by the unapplied 1.35 (|ψ̈| + ψ̇²); linear interpolation of 25 Hz frames adds
        # h²/8 max|f''| (h = 1/25 s): f'' is the acceleration, jerk and snap (≈ 12 jerk / T_LC) of each coordinate.
        _, _, ad, pd_d, pdd_d = rear_axle_motion(dense, x0, speed, lf, lt)
        jd = quintic(dense, LANE_C[lf], LANE_C[lt])[3]
        dpsi = REAR_OFFSET * np.abs(pd_d).max() / speed
        h2 = (1 / RATE) ** 2 / 8
        pos = REAR_OFFSET * dpsi
        vel = REAR_OFFSET * (REAR_OFFSET * np.abs(pdd_d).max() / speed + np.abs(pd_d).max() * dpsi)
        acc = REAR_OFFSET * (np.abs(pdd_d).max() + (pd_d**2).max())
        tol[[2 * c, 2 * c + 1]] = [2 * pos, scale * pos] + h2 * np.abs(ad[:, 1]).max()
        tol[[4 + 2 * c, 5 + 2 * c]] = scale * (vel + h2 * np.abs(jd).max())
        tol[[8 + 2 * c, 9 + 2 * c]] = scale * (acc + h2 * 12 * np.abs(jd).max() / T_LC)
    err = np.abs(x.astype(np.float64) - want)
    assert np.all(err <= tol + 1e-5), (err / (tol + 1e-5)).max(0)          # 1e-5: the rows are float32
    assert tol[:4].max() < 0.01 and tol[4:8].max() < 0.02                  # the tolerance is a tight one
    # the problem: start = the first row, exits at the last row's x, each car's target the other lane
    shard = load_shard(out / manifest["shards"][0]["file"])
    problem = LaneChangeSpec.from_dict(json.loads(str(shard["problems_json"][0])))
    assert problem.exit_lane.tolist() == [1, 0]
    assert np.allclose(problem.exit_x, x[-1, [0, 2]], atol=1e-3) and np.allclose(problem.start, x[0], atol=1e-5)
    end = x[-1].astype(np.float64)
    end[[0, 2]] = problem.exit_x
    assert problem.to_problem().goal.contains_state(end)
    assert np.allclose(y[0], problem.conditioning_vector(), atol=1e-4)
    assert manifest["licence"] == LICENCE and "must not be redistributed" in LICENCE


def test_a_missing_column_is_refused_by_name(tmp_path):
    write_recording(tmp_path, "01", drop="yAcceleration")
    with pytest.raises(ProblemFileError, match=r"01_tracks\.csv: column yAcceleration"):
        read_recording(tmp_path, "01")
    (tmp_path / "01_recordingMeta.csv").write_text("id,frameRate,upperLaneMarkings\n1,25,1;2;3\n")
    with pytest.raises(ProblemFileError, match=r"01_recordingMeta\.csv: column lowerLaneMarkings"):
        read_recording(tmp_path, "01")


def test_a_non_lane_change_env_and_a_missing_folder_are_refused(highd_dir, tmp_path):
    with pytest.raises(InvalidInput, match="env_id: expected a lane-change env for source 'highd'"):
        GenerateConfig(tmp_path / "o", "lsd/Geometric2D-v0", None, source="highd", highd_dir=highd_dir)
    with pytest.raises(InvalidInput, match="highd_dir"):
        GenerateConfig(tmp_path / "o", ENV, None, source="highd")
    with pytest.raises(InvalidInput, match="highd_dir"):
        generate_dataset(tmp_path / "o", ENV, None, source="highd", highd_dir=tmp_path / "nothing", progress=False)


def test_writing_into_the_package_is_refused(highd_dir, capsys):
    for inside in (Path(lsd.__file__).parent / "models" / "highd", Path(lsd.__file__).parent):
        with pytest.raises(InvalidInput, match="out: expected a folder outside the installed packages"):
            GenerateConfig(inside, ENV, None, source="highd", highd_dir=highd_dir)
        assert not (Path(lsd.__file__).parent / "models" / "highd").exists()
    code = main(["generate", "--env", ENV, "--source", "highd", "--highd-dir", str(highd_dir),
                 "--out", str(Path(lsd.__file__).parent / "models" / "highd")])
    assert code == 2 and "redistributing" in capsys.readouterr().err


def test_the_cli_spelling_end_to_end_and_a_rerun_keeps_the_dataset(highd_dir, tmp_path, capsys):
    out = tmp_path / "highd"
    argv = ["generate", "--env", ENV, "--source", "highd", "--highd-dir", str(highd_dir), "--out", str(out),
            "--states-per-problem", "4"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "2 weave pairs, 0 cut-in pairs in 2 recordings" in captured.err and "1 problems (1 solved" in captured.out
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] and manifest["settings"]["source"] == "highd" and manifest["highd"]["licence"]
    before = (out / manifest["shards"][0]["file"]).read_bytes()
    assert main(argv) == 0 and (out / manifest["shards"][0]["file"]).read_bytes() == before
    assert main(["generate", "--env", ENV, "--out", str(tmp_path / "p")]) == 2
    assert "--problems: expected a number of problems" in capsys.readouterr().err
