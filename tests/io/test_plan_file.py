"""The plan file as a reviewer replays it in Foxglove: its timeline, its metadata, and the
checks its reader makes on values that pass the checksums.

Every file is read back with Foxglove's own ``mcap`` / ``mcap_ros2`` readers; the expected
stamps and poses are worked out in the test from the recorded sequences (the replay rules of
docs/commands.md: the approach at 0.3 m/s, at least 50 ms a waypoint, then the commands at
the recording's rate, each step after the last one's final command).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import pushlog
from pushlog.errors import OutputExistsError, PushlogError
from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.io.store import content_hash
from pushlog.io.store.library import save_library
from pushlog.io.store.plan import (
    PLAN_TREE,
    T0_NS,
    plan_step_message,
    provenance,
    read_plan,
    write_plan,
)
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Plan, PlanStep, Status

MAPS = Path(__file__).resolve().parents[2] / "datasets" / "maps"


def _hand_plan(library: Library) -> Plan:
    """Two pushes composed by hand (no planner): each from the last one's expected pose,
    the robot's approach three waypoints on a line, 1.19 m and then 0.01 m apart."""
    q0, q1 = library.kept[0], library.kept[-1]
    start = np.array([4.0, 5.0, 0.3])
    steps = []
    at = start
    for k, q in enumerate((q0, q1)):
        robot = se2.compose(at, q.sequence.robot_in_object[0])
        back = np.array([[-1.2, 0.0, 0.0], [-0.01, 0.0, 0.0], [0.0, 0.0, 0.0]])
        approach = robot + back
        c, s = math.cos(at[2]), math.sin(at[2])
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        expected = se2.compose(at, q.stats.mean)
        cov = rot @ q.stats.covariance @ rot.T
        steps.append(PlanStep(k, q.sequence_id, at, expected, cov, robot, approach))
        at = expected
    return Plan(Status.EXACT, tuple(steps), start, at, 9, 4, 0.25, 3)


def _at_10_hz(library: Library) -> Library:
    """The library as if recorded at 10 Hz: every sequence's stamps stretched three times."""

    def slow(q: LibrarySequence) -> LibrarySequence:
        t = q.sequence.t_ns
        seq = dataclasses.replace(q.sequence, t_ns=t[0] + (t - t[0]) * 3)
        return dataclasses.replace(q, sequence=seq)

    return dataclasses.replace(library, sequences=tuple(slow(q) for q in library.sequences))


@pytest.fixture(params=[30.0, 10.0], ids=["30Hz", "10Hz"])
def recorded(request: pytest.FixtureRequest, library: Library) -> tuple[Library, float]:
    """The session's library at its recorded 30 Hz, and the same as if recorded at 10 Hz."""
    hz = float(request.param)
    return (library if hz == 30.0 else _at_10_hz(library)), hz


def _read(path: Path, topic: str) -> list[tuple[int, object]]:
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def _written(library: Library, tmp_path: Path, **kw: object) -> tuple[Path, Plan]:
    world = load_world(MAPS / "empty_15x15.yaml")
    hand = _hand_plan(library)
    out = tmp_path / "plan.mcap"
    write_plan(out, hand, library, world, {"map": "empty_15x15.yaml"}, **kw)  # type: ignore[arg-type]
    return out, hand


def test_the_replay_timeline_is_the_approach_then_the_commands_at_the_recorded_rate(
    recorded: tuple[Library, float], tmp_path: Path
) -> None:
    library, _ = recorded
    out, hand = _written(library, tmp_path)
    by_id = {q.sequence_id: q.sequence for q in library.sequences}
    want_cmd: list[tuple[int, tuple[float, float, float]]] = []
    want_tf: list[tuple[int, tuple[float, float], tuple[float, float]]] = []  # robot, object
    t = T0_NS
    for st in hand.steps:
        seq = by_id[st.sequence_id]
        for a, b in zip(st.approach[:-1], st.approach[1:], strict=True):
            t += int(max(math.dist(a[:2], b[:2]) / 0.3, 0.05) * 1e9)
            want_tf.append((t, (b[0], b[1]), (st.start[0], st.start[1])))
        rate = 1e9 / float(np.median(np.diff(seq.t_ns)))
        tick = int(1e9 / rate)
        want_cmd += [(t + i * tick, tuple(c)) for i, c in enumerate(seq.command)]
        for kf in seq.keyframes:
            obj = se2.compose(st.start, seq.object_in_start[kf])
            rob = se2.compose(obj, seq.robot_in_object[kf])
            want_tf.append((t + int(seq.t_ns[kf]), (rob[0], rob[1]), (obj[0], obj[1])))
        t += int(seq.t_ns[-1]) + tick
    cmds = _read(out, "/cmd_vel")
    assert [s for s, _ in cmds] == [s for s, _ in want_cmd]
    for (_, msg), (_, c) in zip(cmds, want_cmd, strict=True):
        assert (msg.linear.x, msg.linear.y, msg.angular.z) == pytest.approx(c, abs=1e-12)
    tfs = _read(out, "/tf")
    assert [s for s, _ in tfs] == [s for s, _, _ in want_tf]
    for (_, msg), (_, rob, obj) in zip(tfs, want_tf, strict=True):
        frames = {tr.child_frame_id: tr.transform.translation for tr in msg.transforms}
        assert (frames["base_link"].x, frames["base_link"].y) == pytest.approx(rob, abs=1e-9)
        assert (frames[library.object_name].x, frames[library.object_name].y) == pytest.approx(
            obj, abs=1e-9
        )
    # 1.19 m at 0.3 m/s, then the 1 cm waypoint at the 50 ms floor (not 33 ms)
    gaps = np.diff([T0_NS] + [s for s, _ in tfs[:2]])
    assert gaps.tolist() == [int(1.19 / 0.3 * 1e9), 50_000_000]


def test_a_plan_step_message_carries_the_recorded_rate_keyframes_and_sigma(
    recorded: tuple[Library, float], tmp_path: Path
) -> None:
    """Read by mcap's own ROS 2 decoder from the schema in the file: the rate the sequence
    was recorded at, and each command a whole Twist (linear.z, angular.x/y zero)."""
    library, hz = recorded
    out, hand = _written(library, tmp_path)
    by_id = {q.sequence_id: q.sequence for q in library.sequences}
    steps = _read(out, "/pushlog/plan")
    assert len(steps) == len(hand.steps)
    for (_, msg), st in zip(steps, hand.steps, strict=True):
        seq = by_id[st.sequence_id]
        assert msg.command_rate_hz == pytest.approx(1e9 / np.median(np.diff(seq.t_ns)))
        assert msg.command_rate_hz == pytest.approx(hz, rel=0.01)
        twists = [(c.linear.x, c.linear.y, c.linear.z, c.angular.x, c.angular.y, c.angular.z)
                  for c in msg.commands]  # fmt: skip
        want = [(c[0], c[1], 0.0, 0.0, 0.0, c[2]) for c in seq.command]
        np.testing.assert_allclose(twists, want, atol=1e-12)
        np.testing.assert_allclose(msg.keyframe_times, seq.t_ns[seq.keyframes] * 1e-9)
        np.testing.assert_allclose(msg.sigma, np.sqrt(np.diag(st.covariance)))
        got = [(p.x, p.y, p.theta) for p in msg.robot_keyframes]
        want = se2.compose(seq.object_in_start[seq.keyframes], seq.robot_in_object[seq.keyframes])
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_a_single_sample_sequence_is_written_at_30_hz(library: Library, tmp_path: Path) -> None:
    """No rate to measure from one sample: the recorder's 30 Hz."""
    from pushlog.io.writer import TrialLogWriter

    q = library.kept[0]
    one = dataclasses.replace(
        q.sequence,
        t_ns=q.sequence.t_ns[:1],
        command=q.sequence.command[:1],
        object_in_start=q.sequence.object_in_start[:1],
        robot_in_object=q.sequence.robot_in_object[:1],
        keyframes=np.array([0]),
    )
    step = _hand_plan(library).steps[0]
    with TrialLogWriter(tmp_path / "x.mcap") as log:
        msg = plan_step_message(log, step, one, T0_NS)
    assert msg.command_rate_hz == 30.0
    # two samples 0.1 s apart are a rate: 10 Hz
    two = dataclasses.replace(
        one,
        t_ns=np.array([0, 100_000_000], dtype=np.int64),
        command=q.sequence.command[:2],
        object_in_start=q.sequence.object_in_start[:2],
        robot_in_object=q.sequence.robot_in_object[:2],
        keyframes=np.array([0, 1]),
    )
    with TrialLogWriter(tmp_path / "y.mcap") as log:
        assert plan_step_message(log, step, two, T0_NS).command_rate_hz == pytest.approx(10.0)


def test_the_metadata_names_its_inputs_version_and_parameters(
    library: Library, tmp_path: Path
) -> None:
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    scene = MAPS / "empty_15x15.yaml"
    prov = provenance(lib_dir, scene, "chair", {"plan": {"zeta": 3.0}})
    assert prov["library_sha256"] == content_hash(lib_dir)
    assert prov["map_sha256"] == content_hash(scene)
    assert (prov["object"], prov["params"]) == ("chair", {"plan": {"zeta": 3.0}})
    given = provenance(lib_dir, scene, "chair", {}, library_sha256="abc")
    assert given["library_sha256"] == "abc"
    world = load_world(scene)
    hand = _hand_plan(library)
    out = tmp_path / "plan.mcap"
    write_plan(out, hand, library, world, prov)
    meta = read_plan(out).metadata
    assert meta["pushlog_version"] == pushlog.__version__
    assert meta["object"] == "chair" and meta["params"] == {"plan": {"zeta": 3.0}}
    assert meta["library_sha256"] == content_hash(lib_dir)
    assert meta["seed"] == 3 and meta["pushes"] == 2
    with out.open("rb") as f:
        raw = {r.name: r.metadata for r in make_reader(f).iter_metadata()}["pushlog.plan"]
    assert raw["object"] == "chair"  # strings as they are, everything else as JSON
    assert json.loads(raw["params"]) == {"plan": {"zeta": 3.0}} and raw["seed"] == "3"


def test_the_tree_is_written_only_when_asked_and_a_plan_file_is_not_overwritten(
    library: Library, tmp_path: Path
) -> None:
    world = load_world(MAPS / "small_room.yaml")
    made = plan(world, library, (1.2, 1.2, 0.0), (4.2, 2.2, 1.2), PlanParams(), seed=2)
    assert made.status is Status.EXACT and made.tree_poses.size
    out = tmp_path / "plan.mcap"
    write_plan(out, made, library, world, {})
    assert _read(out, PLAN_TREE) == []  # the default: no tree
    with pytest.raises(OutputExistsError):
        write_plan(out, made, library, world, {})
    write_plan(out, made, library, world, {}, tree=True, overwrite=True)
    assert len(_read(out, PLAN_TREE)) == 1
    bare = Plan(Status.EXACT, made.steps, made.start, made.goal, 0, 0, 0.0, 0)
    write_plan(out, bare, library, world, {}, tree=True, overwrite=True)
    assert _read(out, PLAN_TREE) == []  # asked, but the plan holds no tree


BAD_VALUES = {  # what a step is changed by, and the reader's words for it
    "negative variance": ({"covariance": -np.diag([0.0, 0.0, 1.0])}, "not positive semi-definite"),
    "asymmetric": ({"covariance": np.array([[0, 1e-3, 0], [0, 0, 0], [0, 0, 0]])}, "semi-definite"),
    "NaN pose": ({"expected": np.array([np.nan, 0.0, 0.0])}, "expected holds NaN or inf"),
}


@pytest.mark.parametrize("case", sorted(BAD_VALUES))
def test_a_plan_with_bad_values_behind_valid_checksums_is_refused(
    library: Library, tmp_path: Path, case: str
) -> None:
    """A plan file whose CRCs are right but whose values are not (written so by a buggy or
    hostile writer): one line naming the file and the value."""
    world = load_world(MAPS / "empty_15x15.yaml")
    hand = _hand_plan(library)
    change, message = BAD_VALUES[case]
    st = hand.steps[1]
    edited = dataclasses.replace(
        st,
        covariance=st.covariance + change.get("covariance", 0.0),
        expected=change.get("expected", st.expected),
    )
    bad = Plan(hand.status, (hand.steps[0], edited), hand.start, hand.goal, 1, 1, 0.0, 0)
    out = tmp_path / "plan.mcap"
    write_plan(out, bad, library, world, {})
    with pytest.raises(PushlogError) as err:
        read_plan(out)
    assert str(out) in str(err.value) and message in str(err.value)
    if "covariance" in change:
        assert "step 1: covariance" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_covariance_asymmetric_by_rounding_only_is_accepted(
    library: Library, tmp_path: Path
) -> None:
    """The symmetry and PSD checks allow 1e-9 relative: a covariance as the planner writes
    it, off by a few ulps, must read back (a threshold turned absolute or tightened to zero
    refuses the demo's own plans)."""
    world = load_world(MAPS / "empty_15x15.yaml")
    hand = _hand_plan(library)
    st = hand.steps[1]
    big = st.covariance * (100.0 / np.abs(st.covariance).max())  # the tolerance scales with it
    skew = big + np.array([[0, 1e-8, 0], [0, 0, 0], [0, 0, 0]])  # 1e-10 relative
    tilted = PlanStep(st.index, st.sequence_id, st.start, st.expected, skew, st.robot_start,
                      st.approach)  # fmt: skip
    ok = Plan(hand.status, (hand.steps[0], tilted), hand.start, hand.goal, 1, 1, 0.0, 0)
    out = tmp_path / "plan.mcap"
    write_plan(out, ok, library, world, {})
    np.testing.assert_allclose(read_plan(out).steps[1].covariance, skew)


def _copy(
    src: Path,
    dst: Path,
    *,
    data_crc: bool,
    skip_topic: str = "",
    step: Callable[[Any], Any] | None = None,
) -> None:
    """Rewrite a plan file record by record with Foxglove's writer (its data-section CRC on
    or off; with ``skip_topic``, that topic and the plan metadata left out; ``step`` edits
    each PlanStep message, as a buggy or hostile writer would)."""
    from pushlog.io.typestores import ros2_typestore

    store = ros2_typestore()
    from mcap.writer import Writer

    with src.open("rb") as f, dst.open("wb") as g:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        w = Writer(g, enable_data_crcs=data_crc)
        w.start()
        schema_ids = {
            s.id: w.register_schema(s.name, s.encoding, s.data) for s in summary.schemas.values()
        }
        channel_ids = {
            c.id: w.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id])
            for c in summary.channels.values()
            if c.topic != skip_topic
        }
        for _, channel, msg in reader.iter_messages():
            if channel.id not in channel_ids:
                continue
            data = msg.data
            if step is not None and channel.topic == "/pushlog/plan":
                name = "pushlog_msgs/msg/PlanStep"
                data = bytes(store.serialize_cdr(step(store.deserialize_cdr(data, name)), name))
            w.add_message(channel_ids[channel.id], msg.log_time, data, msg.publish_time)
        for meta in reader.iter_metadata():
            if not skip_topic:  # a log without the plan topic has no plan metadata either
                w.add_metadata(meta.name, meta.metadata)
        w.finish()


def test_a_plan_without_a_data_checksum_or_without_steps_is_refused_by_name(
    library: Library, tmp_path: Path
) -> None:
    """Foxglove's writer rewrites a plan: with the data-section CRC it reads back the same;
    without it (as pushlog < 0.2 wrote) it is refused with the fix; without its plan topic
    it is not a plan."""
    out, hand = _written(library, tmp_path)
    same = tmp_path / "same.mcap"
    _copy(out, same, data_crc=True)
    assert len(read_plan(same).steps) == len(hand.steps)
    old = tmp_path / "old.mcap"
    _copy(out, old, data_crc=False)
    with pytest.raises(PushlogError) as err:
        read_plan(old)
    assert str(err.value) == (
        f"{old}: the plan has no data checksum (written by an older pushlog); re-run `pushlog plan`"
    )
    bare = tmp_path / "bare.mcap"
    _copy(out, bare, data_crc=True, skip_topic="/pushlog/plan")
    with pytest.raises(PushlogError, match="not a pushlog plan"):
        read_plan(bare)


def test_a_plan_of_no_push_reads_back(library: Library, tmp_path: Path) -> None:
    """The start already inside the goal: an EXACT plan of no push is a plan file too (it
    was refused as "not a pushlog plan" before, so `pushlog execute` could not run it)."""
    from pushlog import api

    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    out = tmp_path / "plan.mcap"
    pose = (7.5, 7.5, 0.0)
    made = api.plan_to_file(lib_dir, MAPS / "empty_15x15.yaml", pose, pose, out=out)
    assert made.status is Status.EXACT and made.steps == ()
    back = read_plan(out)
    assert back.steps == () and back.metadata["pushes"] == 0
    assert back.metadata["status"] == "EXACT"
    np.testing.assert_array_equal(back.to_plan().start, pose)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("command_rate_hz", 0.0, "step 1: command rate 0.0 Hz"),
        ("command_rate_hz", -30.0, "step 1: command rate -30.0 Hz"),
        ("command_rate_hz", math.nan, "step 1: command rate nan Hz"),
        ("covariance", np.full(9, np.inf), "covariance holds NaN or inf"),
    ],
)
def test_a_plan_step_with_a_bad_value_behind_valid_checksums_is_refused(
    library: Library, tmp_path: Path, field: str, value: object, message: str
) -> None:
    """The second step's message rewritten with one bad value (its CRCs recomputed by
    Foxglove's writer): one line naming the file and the value."""
    out, _ = _written(library, tmp_path)
    bad = tmp_path / "bad.mcap"

    def edit(msg: Any) -> Any:  # a rosbags message
        return dataclasses.replace(msg, **{field: value}) if msg.index == 1 else msg

    _copy(out, bad, data_crc=True, step=edit)
    with pytest.raises(PushlogError) as err:
        read_plan(bad)
    assert str(bad) in str(err.value) and message in str(err.value)
    assert "\n" not in str(err.value)


def test_an_execution_log_s_plan_steps_and_route_read_back_by_mcap(
    library: Library, tmp_path: Path
) -> None:
    """``write_plan_steps`` (each plan and replan in an execution log): every step as a
    ``PlanStep`` stamped at the plan's instant, and the object's route as a ``nav_msgs/Path``
    in the map frame through each step's start to the last expected pose, as mcap's ROS 2
    decoder reads them from the file's own schemas."""
    from pushlog.io.store.plan import write_plan_steps
    from pushlog.io.writer import TrialLogWriter

    hand = _hand_plan(library)
    at = T0_NS + 5_000_000_000
    with TrialLogWriter(tmp_path / "run.mcap") as log:
        write_plan_steps(log, hand, library, at, "/plan", "/plan_path")
    steps = _read(tmp_path / "run.mcap", "/plan")
    assert [t for t, _ in steps] == [at] * len(hand.steps)
    for (_, msg), st in zip(steps, hand.steps, strict=True):
        assert (msg.index, msg.sequence_id) == (st.index, st.sequence_id)
        assert msg.header.frame_id == "map" and msg.header.stamp.sec == at // 1_000_000_000
        for got, want in ((msg.start, st.start), (msg.expected, st.expected)):
            assert (got.x, got.y, got.theta) == pytest.approx(tuple(want), abs=1e-12)
        np.testing.assert_allclose(np.reshape(msg.covariance, (3, 3)), st.covariance, atol=1e-12)
        assert len(msg.approach) == len(st.approach)
    ((t, path),) = _read(tmp_path / "run.mcap", "/plan_path")
    assert t == at and path.header.frame_id == "map"
    route = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
    want = [tuple(st.start[:2]) for st in hand.steps] + [tuple(hand.steps[-1].expected[:2])]
    np.testing.assert_allclose(route, want, atol=1e-12)
    for p, pose in zip(
        path.poses, [*(st.start for st in hand.steps), hand.steps[-1].expected], strict=True
    ):
        yaw = 2.0 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)
        assert abs(float(se2.wrap(yaw - pose[2]))) < 1e-9


def test_the_map_in_a_log_is_the_planning_raster_as_a_ros_occupancy_grid(
    tmp_path: Path,
) -> None:
    """``/map`` as a ROS client reads it (mcap's decoder): map frame, the raster's size,
    cell and origin, 100 where the planner sees an obstacle and 0 where it sees free floor,
    row-major from the origin's corner."""
    from PIL import Image

    from pushlog.io.store.plan import write_occupancy_grid
    from pushlog.io.writer import TrialLogWriter

    img = np.full((40, 60), 254, dtype=np.uint8)  # 3 m wide × 2 m high at 5 cm
    img[:8, 50:] = 0  # an obstacle in the top-right corner of the image
    Image.fromarray(img).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [-1.5, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    world = load_world(tmp_path / "m.yaml")
    g = world.grid
    with TrialLogWriter(tmp_path / "map.mcap") as log:
        write_occupancy_grid(log, world, T0_NS)
    ((t, msg),) = _read(tmp_path / "map.mcap", "/map")
    assert t == T0_NS and msg.header.frame_id == "map"
    info = msg.info
    assert (info.width, info.height) == (g.occupied.shape[1], g.occupied.shape[0])
    assert info.resolution == pytest.approx(g.resolution)
    pos = info.origin.position
    assert (pos.x, pos.y, pos.z) == pytest.approx((-1.5, 2.0, 0.0))
    q = info.origin.orientation  # not rotated: map_server's yaw 0
    assert (q.x, q.y, q.z, q.w) == pytest.approx((0.0, 0.0, 0.0, 1.0))
    assert info.map_load_time.sec == T0_NS // 1_000_000_000
    data = np.frombuffer(bytes(msg.data), dtype=np.int8).reshape(info.height, info.width)
    assert set(np.unique(data).tolist()) == {0, 100}
    np.testing.assert_array_equal(data == 100, g.occupied)
    # the obstacle is at the top right of the image: the last rows of the grid (y up)
    row, col = int((3.8 - 2.0) / 0.05), int((1.3 + 1.5) / 0.05)  # a point inside it
    assert data[row, col] == 100 and data[2, 2] == 0


def test_a_file_that_is_no_plan_is_refused_naming_it(
    library: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A log that is not an MCAP: one line naming the file and the fix. An MCAP past the
    size a plan can have is refused by its size before it is read (a sparse file: nothing
    to read); a plan of exactly that size is read."""
    from pushlog.io.store.plan import MAX_PLAN_BYTES

    text = tmp_path / "plan.bag"  # a log, but a ROS 1 bag
    text.write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    with pytest.raises(PushlogError) as err:
        read_plan(text)
    assert str(err.value) == (f"{text}: a plan is an MCAP file; pass the output of `pushlog plan`")
    huge = tmp_path / "huge.mcap"
    with huge.open("wb") as f:  # sparse: the MCAP magic, then nothing on disk
        f.write(b"\x89MCAP0\r\n")
        f.truncate(MAX_PLAN_BYTES + 1)
    with pytest.raises(PushlogError) as err:
        read_plan(huge)
    assert str(err.value) == (
        f"{huge}: {MAX_PLAN_BYTES + 1} bytes is more than a plan holds ({MAX_PLAN_BYTES}); "
        "pass a plan file"
    )
    # the size a plan may have, all zeros after the magic: refused at once by its end, not
    # read through (that took minutes)
    with huge.open("r+b") as f:
        f.truncate(MAX_PLAN_BYTES)
    with pytest.raises(PushlogError) as err:
        read_plan(huge)
    assert "does not end with MCAP's closing magic" in str(err.value)
    import pushlog.io.store.plan as plan_file

    out, hand = _written(library, tmp_path)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(out.read_bytes()[:-100])
    with pytest.raises(PushlogError, match=r"cut\.mcap: damaged plan: it does not end"):
        read_plan(cut)
    size = out.stat().st_size
    monkeypatch.setattr(plan_file, "MAX_PLAN_BYTES", size)
    assert len(read_plan(out).steps) == len(hand.steps)
    monkeypatch.setattr(plan_file, "MAX_PLAN_BYTES", size - 1)
    with pytest.raises(PushlogError, match=f"{size} bytes is more than a plan holds"):
        read_plan(out)
