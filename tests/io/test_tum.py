"""TUM export: the robot's and the object's trajectories, as evo reads them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from pushlog import api
from pushlog.apps.ingest import IngestParams
from pushlog.cli import cli
from pushlog.geometry import se2
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.io.tum import tum_lines

SAMPLES = Path(__file__).resolve().parents[2] / "datasets" / "samples"


def _read(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = np.loadtxt(path, ndmin=2)
    assert rows.shape[1] == 8
    # the stamps as integer nanoseconds (a float64 of 1.7e9 s cannot hold them)
    stamps = [line.split()[0].split(".") for line in path.read_text().splitlines()]
    t = np.array([int(sec) * 1_000_000_000 + int(frac) for sec, frac in stamps])
    x, y, z, qx, qy, qz, qw = rows[:, 1:].T
    assert np.allclose(z, 0) and np.allclose(qx, 0) and np.allclose(qy, 0)
    assert np.allclose(qz**2 + qw**2, 1.0)
    return t, np.column_stack([x, y, 2 * np.arctan2(qz, qw)])


def test_a_log_exports_its_robot_and_object(tmp_path: Path) -> None:
    log = SAMPLES / "chair_pushes.mcap"
    result = CliRunner().invoke(cli, ["export", str(log), "--out", str(tmp_path / "t"), "--json"])
    assert result.exit_code == 0, result.output
    files = [Path(f).name for f in json.loads(result.output)["files"]]
    assert files == ["robot.tum", "chair.tum"]
    with open_log(log) as reader:
        ex = extract(reader, TopicMap())
    for name, track in (("robot.tum", ex.robot), ("chair.tum", ex.object)):
        t, poses = _read(tmp_path / "t" / name)
        assert np.array_equal(t, track.t_ns)
        assert np.array_equal(poses[:, :2], track.poses[:, :2])
        assert np.allclose(se2.wrap(poses[:, 2] - track.poses[:, 2]), 0, atol=1e-7)


def test_a_trials_dataset_exports_one_file_per_trial_and_body(tmp_path: Path) -> None:
    trials = tmp_path / "trials"
    ds = api.ingest_logs([str(SAMPLES / "chair_pushes.bag")], TopicMap(), trials, IngestParams())
    files = api.export_tum(trials, tmp_path / "t", TopicMap())
    assert len(files) == 2 * len(ds.trials) >= 2
    t, poses = _read(tmp_path / "t" / "trial_0001_chair.tum")
    assert np.allclose(poses[:, :2], ds.trials[1].object_in_map[:, :2], atol=1e-7)
    assert np.all(np.diff(t) > 0)


def test_stamps_keep_every_nanosecond() -> None:
    (line,) = tum_lines([1_700_000_000_123_456_789], [[1.0, -2.0, math.pi / 2]])
    stamp, *rest = line.split()
    assert stamp == "1700000000.123456789"
    assert [float(v) for v in rest] == [1.0, -2.0, 0.0, 0.0, 0.0, math.sin(math.pi / 4),
                                        math.cos(math.pi / 4)]  # fmt: skip


def test_a_log_with_resets_exports_one_file_per_stretch_of_motion(
    tmp_path: Path, chair_log: Path
) -> None:
    """The recorder resets the robot between trials (a second's gap, a jump): no file holds
    a reset, so no file has a speed no body makes (evo would read it as motion)."""
    with open_log(chair_log) as reader:
        ex = extract(reader, TopicMap())
    gaps = int(np.sum(np.diff(ex.robot.t_ns) > 0.5e9))  # the pauses between the 21 trials
    assert gaps >= 20
    files = api.export_tum(chair_log, tmp_path / "t", TopicMap())
    robot = sorted(f for f in files if f.name.startswith("robot_"))
    assert len(robot) == gaps + 1 and robot[0].name == "robot_000.tum"
    rows = 0
    for f in robot:
        t, poses = _read(f)
        rows += len(t)
        speed = np.hypot(*np.diff(poses[:, :2], axis=0).T) / (np.diff(t) / 1e9)
        assert speed.size == 0 or speed.max() < 1.0  # the robot drives at 0.3 m/s
        assert np.all(np.diff(t) < 0.5e9)
    assert rows == len(ex.robot.t_ns)  # every pose in one file or another
