"""Real pybullet runs, kept short."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from pushlog.errors import PushlogError
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.io.typestores import ros2_typestore
from pushlog.io.writer import LogFormat
from pushlog.models import OBJECTS
from pushlog.sim.configurations import PushConfiguration, initiation_pose
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.sim.session import load_session, new_session, partial_dir, record_session
from pushlog.sim.trial import run_trial
from pushlog.sim.world import World, WorldParams
from pushlog.stages.schedule import hash_probe_schedule

pytestmark = pytest.mark.sim


def _behind(name: str = "chair", gap: float = 0.03) -> PushConfiguration:
    pose = initiation_pose(OBJECTS[name], math.pi, 0.0, 0.0, gap)
    return PushConfiguration(0, (float(pose[0]), float(pose[1]), float(pose[2])), 1.5, 0.4)


@pytest.mark.parametrize("name", ["chair", "cart", "trolley"])
def test_object_coasts_and_comes_to_rest(name: str) -> None:
    world = World(WorldParams(object_name=name))
    try:
        world.settle(0.5)
        config = _behind(name)
        rec = run_trial(
            world,
            config,
            config.command_profile(),
            0,
            0,
            np.random.default_rng(0),
            RecordParams(object_name=name, noise_xy=0.0, noise_yaw_deg=0.0),
        )
        assert not rec.aborted
        kinds = {e.kind_name: e.t_ns for e in rec.events}
        t = np.array(rec.t_ns)
        obj = np.array(rec.obj)
        at_end = obj[np.searchsorted(t, kinds["push_end"])]
        at_rest = obj[np.searchsorted(t, kinds["at_rest"])]
        coast = float(np.hypot(*(at_rest[:2] - at_end[:2])))
        assert coast >= 0.1, f"{name} coasted only {coast:.3f} m"
        assert world.object_speed()[0] < 0.005
        assert world.object_tilt() < math.radians(5)
    finally:
        world.close()


def test_spread_zero_without_noise_nonzero_with_noise() -> None:
    params0 = RecordParams(noise_xy=0.0, noise_yaw_deg=0.0)
    params1 = RecordParams(noise_xy=0.01, noise_yaw_deg=1.0)
    session = new_session(RecordParams(configs=2 + 1, trials=1))
    snap = session.snapshot
    config = _behind()
    finals = []
    for params, seed in ((params0, 1), (params0, 2), (params1, 1), (params1, 2)):
        world = World(WorldParams())
        try:
            snap.restore(world)
            rec = run_trial(
                world, config, config.command_profile(), 0, 0, np.random.default_rng(seed), params
            )
            finals.append(np.array(rec.obj[-1]))
        finally:
            world.close()
    assert np.array_equal(finals[0], finals[1])  # same caster state, no noise: identical
    assert float(np.hypot(*(finals[2][:2] - finals[3][:2]))) > 1e-3  # noise spreads the outcome


def test_recording_schedule_events_and_readback(tmp_path: Path) -> None:
    out = tmp_path / "chair.bag"
    _, messages, _ = record(RecordParams(configs=3, trials=2, seed=4), out, LogFormat.ROS1)
    assert messages > 0
    with open_log(out) as log:
        ex = extract(log, TopicMap())
        meta = log.metadata["pushlog.record"]
    starts = [e for e in ex.events if e.kind_name == "trial_start"]
    assert [e.configuration for e in starts] == hash_probe_schedule(3, 2)
    assert [e.trial for e in starts] == list(range(6))
    assert '"seed": 4' in meta["params"] and "floor_crr" in meta["world"]
    # replayed trials use exactly the first trial's commands
    pushes: dict[int, list[np.ndarray]] = {}
    for e in ex.events:
        if e.kind_name == "push_start":
            end = next(x for x in ex.events if x.kind_name == "push_end" and x.trial == e.trial)
            sel = (ex.command.t_ns > e.t_ns) & (ex.command.t_ns <= end.t_ns)
            pushes.setdefault(e.configuration, []).append(ex.command.commands[sel])
    for cmds in pushes.values():
        assert len(cmds) == 2 and np.array_equal(cmds[0], cmds[1])
    with AnyReader([out], default_typestore=ros2_typestore()) as reader:
        assert {c.topic for c in reader.connections} >= {
            "/tf",
            "/cmd_vel",
            "/pushlog/events",
            "/chair/pose",
        }


def test_mcap_opens_with_mcap_reader_and_is_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    record(RecordParams(configs=2, trials=1, seed=1), a, LogFormat.MCAP)
    record(RecordParams(configs=2, trials=1, seed=1), b, LogFormat.MCAP)
    assert a.read_bytes() == b.read_bytes()
    with a.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        assert "pushlog.record" in {m.name for m in reader.iter_metadata()}


def test_resume_loses_and_duplicates_nothing(tmp_path: Path) -> None:
    params = RecordParams(configs=3, trials=2, seed=2)
    whole = tmp_path / "whole.mcap"
    record(params, whole, LogFormat.MCAP)
    out = tmp_path / "part.mcap"
    work = partial_dir(out)
    session = new_session(params)
    work.mkdir()
    record_session(session, work, stop_after=2)  # "interrupted" after two trials
    assert not out.exists()
    with pytest.raises(PushlogError, match="pass --resume"):
        record(params, out, LogFormat.MCAP)
    assert load_session(work).done == 2
    with pytest.raises(PushlogError, match="other parameters"):
        record(RecordParams(configs=3, trials=2, seed=3), out, LogFormat.MCAP, resume=True)
    record(params, out, LogFormat.MCAP, resume=True)
    assert out.read_bytes() == whole.read_bytes()
    assert not work.exists()


def test_push_into_a_wall_does_not_explode() -> None:
    world = World(WorldParams(obstacles=(((1.0, 0.0), (0.3, 3.0), 0.0),)))
    try:
        world.settle(0.5)
        pose = initiation_pose(OBJECTS["chair"], math.pi, 0.0, 0.0, 0.03)
        world.place_robot(pose)
        start = world.robot_pose()
        world.set_command((0.4, 0.0, 0.0))
        max_tilt = 0.0
        for _ in range(3 * 240):  # 4 s at 0.4 m/s would be 1.6 m; the wall is 0.5 m away
            world.step()
            max_tilt = max(max_tilt, world.object_tilt())
        before = world.robot_pose()
        world.step(240)
        robot, obj = world.robot_pose(), world.object_pose()
        assert np.all(np.isfinite(robot)) and np.all(np.isfinite(obj))
        assert abs(robot[0] - before[0]) < 0.01  # stalled at its force limit
        assert robot[0] - start[0] < 0.8
        assert obj[0] + 0.30 < 0.85 + 0.01  # the front leg (0.30 m) does not pass into the wall
        assert max_tilt < math.radians(15)
        assert world.object_speed()[0] < 0.05
    finally:
        world.close()


def test_demonstration_is_a_configuration(tmp_path: Path) -> None:
    demo = tmp_path / "demo.yaml"
    cmds = [[0.3, 0.0, 0.2]] * 45
    pose = initiation_pose(OBJECTS["chair"], math.pi, 0.0, 0.0, 0.03)
    demo.write_text(f"robot_in_object: {[float(v) for v in pose]}\ncommands: {cmds}\n")
    out = tmp_path / "demo.mcap"
    session, _, _ = record(
        RecordParams(configs=2, trials=1), out, LogFormat.MCAP, demonstrations=[demo]
    )
    assert session.configurations[2].demonstration
    with open_log(out) as log:
        ex = extract(log, TopicMap())
    e = next(x for x in ex.events if x.configuration == 2 and x.kind_name == "push_start")
    sel = ex.command.t_ns > e.t_ns
    assert np.allclose(ex.command.commands[sel][:45], cmds)


def test_shipped_models_are_in_sync() -> None:
    from datasets.make_objects import describe
    from pushlog.models import object_urdf

    root = Path(__file__).resolve().parents[2] / "datasets" / "objects"
    for name, model in OBJECTS.items():
        assert (root / f"{name}.urdf").read_text() == object_urdf(model), "run `make objects`"
        assert (root / f"{name}.yaml").read_text() == describe(name)


@pytest.mark.parametrize(
    ("changes", "option"),
    [
        ({"duration_range": (1e9, 1e9)}, "--duration-range"),
        ({"duration_range": (2.0, 1.0)}, "--duration-range"),
        ({"speed": 0.0}, "--speed"),
        ({"trials": 1_000_000}, "--trials"),
        ({"trials": 0}, "--trials"),
        ({"noise_xy": float("nan")}, "--noise"),
    ],
)
def test_record_parameters_out_of_range_are_one_line_errors(
    changes: dict[str, object], option: str
) -> None:

    from pushlog.errors import ConfigError

    params = dataclasses.replace(RecordParams(), **changes)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=option):
        params.validate()
    RecordParams().validate()  # the defaults pass


def test_record_json_reports_what_it_wrote(tmp_path: Path) -> None:
    import json

    from click.testing import CliRunner

    from pushlog.cli import cli

    out = tmp_path / "r.mcap"
    args = ["record", "--configs", "2", "--trials", "1", "--out", str(out), "--json"]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["out"] == str(out) and doc["format"] == "mcap"
    assert doc["trials"] == 2 and doc["configurations"] == 2 and doc["messages"] > 0


def test_mirrored_configurations_come_in_pairs() -> None:
    from pushlog.sim.configurations import random_configurations

    plain = random_configurations(RecordParams(configs=5), np.random.default_rng(3), 5)
    pairs = random_configurations(RecordParams(mirror=True), np.random.default_rng(3), 5)
    assert [c.config_id for c in pairs] == list(range(5))  # 2 pairs, then one of a third
    assert pairs[0] == plain[0] and pairs[2] == dataclasses.replace(plain[1], config_id=2)
    for a, b in (pairs[0:2], pairs[2:4]):
        x, y, th = a.robot_in_object
        assert b.robot_in_object == (x, -y, -th) and b.duration_s == a.duration_s
    assert pairs[4] == dataclasses.replace(plain[2], config_id=4)


def test_only_mirror_symmetric_objects_record_mirrored_pairs() -> None:
    from pushlog.models import Caster

    assert all(m.mirror_symmetric() for m in OBJECTS.values())
    trolley = OBJECTS["trolley"]
    moved = Caster(trolley.casters[0].x, trolley.casters[0].y + 0.05, 0.09)
    assert not dataclasses.replace(
        trolley, casters=(moved, *trolley.casters[1:])
    ).mirror_symmetric()
    skewed = ((0.42, 0.27), (-0.42, 0.3), (-0.42, -0.27), (0.42, -0.27))
    assert not dataclasses.replace(trolley, footprint=skewed).mirror_symmetric()


def test_a_mirrored_push_has_the_mirrored_outcome() -> None:
    """The trolley pushed by a configuration and by its mirror: outcomes mirror to 1 cm, 1°.

    Fails if the mirror flipped the robot's position but not its heading (the push would
    then not be mirrored), or the outcome were not really asymmetric (a drift under 5 cm).
    """
    params = RecordParams(
        object_name="trolley", configs=3, trials=1, noise_xy=0.0, noise_yaw_deg=0.0, mirror=True
    )
    session = new_session(params)
    moves = []
    for config in session.configurations[:2]:
        world = World(WorldParams(object_name="trolley"))
        try:
            session.snapshot.restore(world)
            rec = run_trial(
                world, config, config.command_profile(), 0, 0, np.random.default_rng(1), params
            )
            moves.append(np.array(rec.obj[-1]) - np.array(rec.obj[0]))
        finally:
            world.close()
    a, b = moves
    assert abs(a[1]) > 0.05 and abs(a[2]) > math.radians(3)  # it drifts and turns
    assert np.allclose(b[:2], [a[0], -a[1]], atol=0.01), (a, b)
    assert abs(b[2] + a[2]) < math.radians(1), (a, b)
