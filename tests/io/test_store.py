"""The stores: one manifest check, and a plan that finds and verifies its library."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from pushlog import api
from pushlog.errors import PushlogError
from pushlog.io.store import (
    MANIFEST,
    StoreError,
    StoreKind,
    content_hash,
    read_manifest,
    read_verified,
    write_manifest,
)
from pushlog.io.store.library import LibraryError, save_library
from pushlog.io.store.plan import plan_inputs, read_plan
from pushlog.types.library import Library
from tests.conftest import reachable_goal

MAPS = Path(__file__).resolve().parents[2] / "datasets" / "maps"


def _planned(library: Library, tmp_path: Path) -> tuple[Path, Path, Path]:
    lib_dir = tmp_path / "libs" / "scripted"
    save_library(library, lib_dir)
    scene = tmp_path / "scene.yaml"
    shutil.copy(MAPS / "empty_15x15.yaml", scene)
    start = np.array([7.5, 7.5, 0.0])
    goal = reachable_goal(library, start)
    out = tmp_path / "plans" / "plan.mcap"
    out.parent.mkdir()
    p = api.plan_to_file(lib_dir, scene, tuple(start), tuple(goal), out=out)
    assert p.steps
    return lib_dir, scene, out


def test_a_plan_records_its_librarys_whole_content(library: Library, tmp_path: Path) -> None:
    lib_dir, scene, out = _planned(library, tmp_path)
    meta = read_plan(out).metadata
    assert meta["library_sha256"] == content_hash(lib_dir)
    assert meta["library_sha256"] != content_hash(lib_dir / MANIFEST)
    assert meta["map_sha256"] == content_hash(scene)
    assert plan_inputs(out, read_plan(out), None, None) == (lib_dir, scene)


def test_a_plan_finds_its_library_next_to_it_from_another_directory(
    library: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lib_dir = tmp_path / "libs" / "chair"  # two levels: found by its path, not its name
    save_library(library, lib_dir)
    shutil.copy(MAPS / "empty_15x15.yaml", tmp_path / "scene.yaml")
    start = np.array([7.5, 7.5, 0.0])
    monkeypatch.chdir(tmp_path)  # plan with relative paths, as a user does
    api.plan_to_file(
        Path("libs/chair"),
        Path("scene.yaml"),
        tuple(start),
        tuple(reachable_goal(library, start)),
        out=Path("plan.mcap"),
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    plan = tmp_path / "plan.mcap"
    found = plan_inputs(plan, read_plan(plan), None, None)
    assert found == (tmp_path / "libs" / "chair", tmp_path / "scene.yaml")


def test_another_library_is_refused_with_the_one_it_needs(library: Library, tmp_path: Path) -> None:
    lib_dir, _, out = _planned(library, tmp_path)
    stored = read_plan(out)
    other = tmp_path / "other"
    changed = dataclasses.replace(library, sequences=library.sequences[:-1])
    save_library(changed, other)
    with pytest.raises(PushlogError, match=r"other: not the library .* was planned with"):
        plan_inputs(out, stored, other, None)
    # the recorded library changed in place: no library with that content is found
    save_library(changed, lib_dir, overwrite=True)
    sha = stored.metadata["library_sha256"][:12]
    with pytest.raises(PushlogError, match=rf"sha256 {sha}.*pass it with --library"):
        plan_inputs(out, stored, None, None)


def test_plans_that_recorded_the_manifest_hash_still_verify(
    library: Library, tmp_path: Path
) -> None:
    lib_dir, _, out = _planned(library, tmp_path)
    stored = read_plan(out)
    legacy = dataclasses.replace(
        stored, metadata={**stored.metadata, "library_sha256": content_hash(lib_dir / MANIFEST)}
    )
    assert plan_inputs(out, legacy, None, None)[0] == lib_dir


def test_one_manifest_check_for_every_store(tmp_path: Path) -> None:
    d = tmp_path / "s"
    d.mkdir()
    lib = StoreKind("pushlog library", 2, LibraryError, "library", "`pushlog build-library`")
    with pytest.raises(LibraryError, match=r"not a library \(no manifest.json\)"):
        read_manifest(d, lib, "rebuild it")
    (d / MANIFEST).write_text("{")
    with pytest.raises(LibraryError, match=r"damaged manifest\.json"):
        read_manifest(d, lib, "rebuild it")
    (d / MANIFEST).write_text(json.dumps({"kind": "pushlog trials", "format_version": 2}))
    with pytest.raises(StoreError, match="kind 'pushlog trials'"):
        read_manifest(d, lib, "rebuild it")
    (d / MANIFEST).write_text(json.dumps({"kind": "pushlog library", "format_version": 3}))
    with pytest.raises(StoreError, match="format version 3 is newer than this pushlog reads"):
        read_manifest(d, lib, "rebuild it")
    for version in (None, "2", 2.0, True, 0):
        (d / MANIFEST).write_text(
            json.dumps({"kind": "pushlog library", "format_version": version})
        )
        with pytest.raises(StoreError, match=r"damaged manifest\.json .format_version"):
            read_manifest(d, lib, "rebuild it")
    (d / MANIFEST).write_text(json.dumps({"kind": "pushlog library", "format_version": 1}))
    with pytest.raises(StoreError, match=r"format version 1 predates checksums.*rebuild it"):
        read_manifest(d, lib, "rebuild it")
    (d / "t.parquet").write_bytes(b"table")
    write_manifest(d, {"kind": "pushlog library", "format_version": 2, "x": 1.5})
    doc = read_manifest(d, lib, "rebuild it")
    assert doc["x"] == 1.5
    assert read_verified(d, "t.parquet", doc, lib, "rebuild it") == b"table"
    (d / "t.parquet").write_bytes(b"tablf")
    with pytest.raises(LibraryError, match=r"t\.parquet: fails its checksum.*rebuild it"):
        read_verified(d, "t.parquet", doc, lib, "rebuild it")
    text = (d / MANIFEST).read_text()
    (d / MANIFEST).write_text(text.replace("1.5", "2.5"))
    with pytest.raises(LibraryError, match=r"manifest\.json fails its checksum"):
        read_manifest(d, lib, "rebuild it")
    (d / MANIFEST).write_text(text.replace("1.5", "NaN"))
    with pytest.raises(
        LibraryError, match=r"damaged manifest\.json \(ValueError: NaN is not JSON\)"
    ):
        read_manifest(d, lib, "rebuild it")


def test_tables_say_their_units_and_frames(library: Library, tmp_path: Path) -> None:
    """Each numeric column carries unit and frame in Parquet and in the manifest's features."""
    import pyarrow.parquet as pq

    from pushlog.apps.ingest import IngestParams
    from pushlog.io.topicmap import TopicMap

    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    frames = pq.read_schema(lib_dir / "frames.parquet")
    assert frames.field("robot_in_object_x").metadata[b"unit"] == b"m"
    assert frames.field("robot_in_object_theta").metadata[b"unit"] == b"rad"
    assert frames.field("robot_in_object_x").metadata[b"frame"].startswith(b"object")
    assert frames.field("object_in_start_y").metadata[b"frame"].startswith(b"S")
    assert frames.field("cmd_omega").metadata == {
        b"unit": b"rad/s",
        b"frame": b"base_link (the commanded body twist)",
    }
    assert frames.field("t_rel_ns").metadata[b"unit"] == b"ns"
    assert frames.field("sequence_id").metadata is None
    sequences = pq.read_schema(lib_dir / "sequences.parquet")
    assert sequences.field("m2_xt").metadata[b"unit"] == "m·rad".encode()
    assert sequences.field("m2_tt").metadata[b"unit"] == "rad²".encode()
    doc = json.loads((lib_dir / MANIFEST).read_text())
    assert set(doc["features"]["frames.parquet"]) == set(frames.names)
    assert doc["features"]["frames.parquet"]["cmd_vx"] == {
        "dtype": "double",
        "unit": "m/s",
        "frame": "base_link (the commanded body twist)",
    }

    trials = tmp_path / "trials"
    sample = str(Path(__file__).parents[2] / "datasets/samples/chair_pushes.mcap")
    api.ingest_logs([sample], TopicMap(), trials, IngestParams())
    assert json.loads((trials / MANIFEST).read_text())["rate_hz"] == 30.0
    schema = pq.read_schema(trials / "frames.parquet")
    assert schema.field("robot_x").metadata[b"frame"].startswith(b"map")
    assert schema.field("t_ns").metadata[b"unit"] == b"ns"


DATA = Path(__file__).resolve().parents[1] / "data"


def test_plan_steps_hold_plottable_pose2d_fields(library: Library, tmp_path: Path) -> None:
    """What Foxglove decodes from the file's own schema: Pose2D fields, one per keyframe."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from pushlog.io.store.plan import PLAN_TOPIC

    _, _, out = _planned(library, tmp_path)
    stored = read_plan(out)
    with out.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=[PLAN_TOPIC])]
    assert len(msgs) == len(stored.steps)
    for msg, step in zip(msgs, stored.steps, strict=True):
        assert [msg.expected.x, msg.expected.y, msg.expected.theta] == step.expected.tolist()
        assert [msg.start.x, msg.start.y, msg.start.theta] == step.start.tolist()
        kf = [[p.x, p.y, p.theta] for p in msg.object_keyframes]
        assert kf == step.object_keyframes.tolist()
        assert [[p.x, p.y, p.theta] for p in msg.robot_keyframes] == step.robot_keyframes.tolist()
        cmds = [[c.linear.x, c.linear.y, c.angular.z] for c in msg.commands]
        assert cmds == step.commands.tolist()
        times = list(msg.keyframe_times)
        assert len(times) == len(kf) and times == sorted(times) and times[0] == 0.0
        assert times[-1] <= len(cmds) / step.command_rate_hz
        assert list(msg.sigma) == pytest.approx(np.sqrt(np.diag(step.covariance)).tolist())


def test_plans_written_with_flat_step_arrays_still_read() -> None:
    """A plan from pushlog 0.1 before Pose2D steps reads as that pushlog read it."""
    old = json.loads((DATA / "plan-flat-0.1.json").read_text())
    stored = read_plan(DATA / "plan-flat-0.1.mcap")
    assert stored.metadata["map"] == old["metadata_map"]
    assert len(stored.steps) == len(old["steps"]) == 11
    for step, want in zip(stored.steps, old["steps"], strict=True):
        for field in dataclasses.fields(step):
            got = getattr(step, field.name)
            assert (got.tolist() if isinstance(got, np.ndarray) else got) == want[field.name]


def test_a_stored_plan_is_the_plan_the_planner_made(library: Library, tmp_path: Path) -> None:
    """read_plan(...).to_plan() gives back what plan_to_file returned: EXACT, every step's
    poses, covariance and approach, the start, goal, search counts and seed (compared field by
    field with the planner's own Plan, not through the store)."""
    from pushlog.types.plan import Status

    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    start = np.array([7.5, 7.5, 0.0])
    out = tmp_path / "plan.mcap"
    made = api.plan_to_file(
        lib_dir, MAPS / "empty_15x15.yaml", tuple(start), tuple(reachable_goal(library, start)),
        seed=7, out=out,
    )  # fmt: skip
    back = read_plan(out).to_plan(seed=99)  # the file's seed wins over the fallback
    assert back.status is Status.EXACT and len(back.steps) == len(made.steps) >= 1
    assert (back.nodes, back.iterations, back.seed) == (made.nodes, made.iterations, 7)
    assert back.nodes > 1 and back.iterations > 0
    assert back.planning_time_s == pytest.approx(made.planning_time_s, abs=1e-6)
    assert back.planning_time_s > 0
    np.testing.assert_allclose(back.start, made.start)
    np.testing.assert_allclose(back.goal, made.goal)
    for got, want in zip(back.steps, made.steps, strict=True):
        assert (got.index, got.sequence_id) == (want.index, want.sequence_id)
        for name in ("start", "expected", "covariance", "robot_start", "approach"):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), atol=1e-9)
    bare = dataclasses.replace(read_plan(out), metadata={"start": [1, 2, 3], "goal": [4, 5, 6]})
    legacy = bare.to_plan(seed=99)  # a file without counts or seed: zeros and the fallback
    assert (legacy.nodes, legacy.iterations, legacy.planning_time_s, legacy.seed) == (0, 0, 0, 99)
    np.testing.assert_array_equal(legacy.start, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(legacy.goal, [4.0, 5.0, 6.0])
    assert legacy.start.dtype == legacy.goal.dtype == np.float64  # from JSON integers too
    assert bare.to_plan().seed == 0


def test_an_mcap_that_is_not_a_plan_is_refused_by_name(tmp_path: Path) -> None:
    """A valid MCAP without the plan topic (a recorded log) gets the one-line error that names
    the file and the command whose output it wants."""
    from mcap.writer import Writer

    log = tmp_path / "log.mcap"
    with log.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("std_msgs/String", "ros2msg", b"string data")
        cid = w.register_channel("/chatter", "cdr", sid)
        w.add_message(
            cid, log_time=1, publish_time=1, data=b"\x00\x01\x00\x00\x01\x00\x00\x00a\x00"
        )
        w.finish()
    with pytest.raises(PushlogError) as err:
        read_plan(log)
    text = str(err.value)
    assert str(log) in text and "not a pushlog plan" in text and "`pushlog plan`" in text
    assert "/pushlog/plan" in text


def test_plan_inputs_return_what_was_given_and_name_what_is_missing(
    library: Library, tmp_path: Path
) -> None:
    """Each refusal names the path, what it is, the recorded identity and the option that
    fixes it (the whole line compared); inputs given and verified are returned as given."""
    lib_dir, scene, out = _planned(library, tmp_path)
    stored = read_plan(out)
    meta = stored.metadata
    map_sha = meta["map_sha256"][:12]
    assert plan_inputs(out, stored, lib_dir, scene) == (lib_dir, scene)
    gone = tmp_path / "nowhere.yaml"
    with pytest.raises(PushlogError) as err:
        plan_inputs(out, stored, lib_dir, gone)
    assert str(err.value) == f"{gone}: the map does not exist; pass --map"
    other = tmp_path / "other.yaml"
    shutil.copy(MAPS / "small_room.yaml", other)
    with pytest.raises(PushlogError) as err:
        plan_inputs(out, stored, lib_dir, other)
    assert str(err.value) == (
        f"{other}: not the map {out} was planned with (recorded {meta['map']!r}, sha256 "
        f"{map_sha}…); pass that map, or plan again with this one"
    )
    scene.rename(tmp_path / "moved.yaml")  # the recorded map is gone, and not next to the plan
    with pytest.raises(PushlogError) as err:
        plan_inputs(out, stored, None, None)
    assert str(err.value) == (
        f"{out}: the map it was planned with ({meta['map']!r}, sha256 {map_sha}…) is not "
        f"there, nor next to the plan; pass it with --map"
    )
    # a plan that recorded neither path nor checksum of its map: nothing to look for
    bare = dataclasses.replace(
        stored, metadata={k: v for k, v in meta.items() if not k.startswith("map")}
    )
    with pytest.raises(PushlogError) as err:
        plan_inputs(out, bare, None, None)
    assert str(err.value) == (
        f"{out}: the map it was planned with ('') is not there, nor next to the plan; "
        f"pass it with --map"
    )
    # and no checksum to verify: the map given is taken as it is
    assert plan_inputs(out, bare, None, other) == (lib_dir, other)


def test_a_plan_finds_an_absolutely_recorded_library_moved_next_to_it(
    library: Library, tmp_path: Path
) -> None:
    """Planned with absolute paths, then the plan and its inputs moved together: the
    library and the map are found next to the plan by name (their content checked)."""
    lib_dir, scene, out = _planned(library, tmp_path)
    assert Path(read_plan(out).metadata["library"]).is_absolute()
    moved = tmp_path / "moved"
    moved.mkdir()
    for p in (lib_dir, scene, out):
        p.rename(moved / p.name)
    plan = moved / out.name
    assert plan_inputs(plan, read_plan(plan), None, None) == (
        moved / lib_dir.name, moved / scene.name,
    )  # fmt: skip
