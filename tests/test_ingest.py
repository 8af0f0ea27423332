"""Segmentation, grouping and the trials dataset, on scripted logs with known pushes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.samples import SyntheticPush, default_pushes, write_session
from pushlog.cli import cli
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.store.trials import TrialsError, counts, load_trials, save_trials
from pushlog.io.topicmap import TopicMap
from pushlog.stages.params import ResampleParams
from pushlog.stages.segment import (
    LOG_ENDS,
    NEVER_RESTS,
    NO_CONTACT,
    POSE_GAP,
    SegmentParams,
    segment_data,
    segment_events,
)
from pushlog.stages.timeline import resample
from pushlog.types import EventKind, TrialEvent
from pushlog.types.log import Timeline
from tests.conftest import SAMPLES


def timeline_of(path: Path) -> tuple[Timeline, tuple[TrialEvent, ...]]:
    with open_log(path) as log:
        ex = extract(log, TopicMap())
    return resample(ex, ResampleParams()), ex.events


def test_data_segmentation_finds_the_known_pushes(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    track = write_session(path, events=False)
    tl, events = timeline_of(path)
    assert events == ()
    pushes, dropped = segment_data(tl, SegmentParams())
    assert dropped == []
    # approaches and backing off move only the robot: exactly the three pushes are found
    assert len(pushes) == 3
    for push, start, rest in zip(pushes, track.push_index, track.rest_index, strict=True):
        assert push.start == start  # after the stop, at the first push command
        # the object is at rest from here on (speeds are smoothed over 5 frames)
        assert rest - 2 <= push.end <= rest + 3
        assert np.allclose(tl.obj[push.end], track.obj[rest], atol=2e-3)


def test_driving_straight_into_contact_starts_on_entering_contact_range(tmp_path: Path) -> None:
    path = tmp_path / "straight.mcap"
    pushes_in = [SyntheticPush(0, (-1.4, 0.0, 0.0), 0.4, 1.5, stop_before_push=False)]
    track = write_session(path, pushes=pushes_in, events=False)
    tl, _ = timeline_of(path)
    (push,), _ = segment_data(tl, SegmentParams())
    contact = track.contact_index[0]
    # the approach began 0.85 m before contact (64 frames); the push starts 0.15 m out
    assert contact - 13 <= push.start <= contact - 10
    dist = np.hypot(*(tl.robot[push.start, :2] - tl.obj[push.start, :2]))
    assert 0.55 + 0.14 <= dist <= 0.55 + 0.15 + 0.02  # onset seen up to a frame early


def test_event_and_data_segmentation_agree_on_the_sample() -> None:
    tl, events = timeline_of(SAMPLES / "chair_pushes.mcap")
    by_events, _ = segment_events(tl, events, SegmentParams())
    by_data, _ = segment_data(tl, SegmentParams())
    assert [p.configuration for p in by_events] == [0, 1, 2]
    assert [p.start for p in by_events] == [p.start for p in by_data]


def test_dropped_reasons(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    track = write_session(path, events=False)
    tl, _ = timeline_of(path)
    # the log ends while the last push's object still coasts
    cut = track.rest_index[2] - 5
    short = Timeline(tl.t_ns[:cut], tl.robot[:cut], tl.obj[:cut], tl.command[:cut], tl.valid[:cut])
    pushes, dropped = segment_data(short, SegmentParams())
    assert len(pushes) == 2 and [d.reason for d in dropped] == [LOG_ENDS]
    # an object that does not rest within max_coast_s of the last command
    pushes, dropped = segment_data(tl, SegmentParams(max_coast_s=0.3))
    assert {d.reason for d in dropped} == {NEVER_RESTS}
    # a pose gap inside the second push
    valid = tl.valid.copy()
    valid[track.push_index[1] + 10 : track.push_index[1] + 20] = False
    gappy = dataclasses.replace(tl, valid=valid)
    pushes, dropped = segment_data(gappy, SegmentParams())
    assert len(pushes) == 2 and [d.reason for d in dropped] == [POSE_GAP]


def test_event_trial_without_motion_is_no_contact(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    track = write_session(path)
    tl, _ = timeline_of(path)
    # a trial whose push happens while the robot backs off: the object never moves
    back_off = int(tl.t_ns[track.rest_index[0] + 25])
    ev = (
        TrialEvent(back_off, EventKind.TRIAL_START, "chair", 9, 0),
        TrialEvent(back_off + 1, EventKind.PUSH_START, "chair", 9, 0),
        TrialEvent(back_off + 400_000_000, EventKind.AT_REST, "chair", 9, 0),
    )
    pushes, dropped = segment_events(tl, ev, SegmentParams())
    assert pushes == [] and [d.reason for d in dropped] == [NO_CONTACT]


def test_joystick_log_is_grouped_by_clustering(tmp_path: Path) -> None:
    repeat = default_pushes() + default_pushes()  # each configuration twice
    path = tmp_path / "joy.bag"
    write_session(
        path, pushes=[dataclasses.replace(p, configuration=-1) for p in repeat], events=False
    )
    ds = ingest([path], TopicMap(), IngestParams())
    assert ds.configurations == [0, 1, 2, 0, 1, 2]
    assert all(not t.from_events for t in ds.trials)
    # replays of one configuration end in the same relative pose
    assert np.allclose(ds.trials[0].final, ds.trials[3].final, atol=1e-6)


def test_relative_frames(tmp_path: Path) -> None:
    ds = ingest([SAMPLES / "chair_pushes.bag"], TopicMap(), IngestParams())
    t = ds.trials[0]
    assert np.allclose(t.object_in_start[0], 0.0)
    # straight push from behind: the robot stays behind the object, the object moves along +x
    assert np.allclose(t.robot_in_object[:, 1:], 0.0, atol=1e-9)
    assert t.final[0] > 0.5 and abs(t.final[1]) < 1e-9


def test_ingest_dataset_round_trip_and_determinism(tmp_path: Path) -> None:
    logs = [
        SAMPLES / "chair_pushes.mcap",
        SAMPLES / "chair_joystick.bag",
        SAMPLES / "chair_pushes_sqlite3",
    ]
    a, b = tmp_path / "a", tmp_path / "b"
    ds = ingest(logs, TopicMap(), IngestParams())
    save_trials(ds, a)
    save_trials(ingest(logs, TopicMap(), IngestParams()), b)
    for name in ("frames.parquet", "trials.parquet", "manifest.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    back = load_trials(a)
    assert back.configurations == ds.configurations
    assert all(
        np.array_equal(x.object_in_start, y.object_in_start)
        for x, y in zip(back.trials, ds.trials, strict=True)
    )
    assert counts(back)["kept"] == 9
    assert [r.grouping for r in back.logs] == ["events", "clustered", "events"]
    assert len(back.logs[0].sha256) == 64


def test_damaged_and_newer_datasets(tmp_path: Path) -> None:
    out = tmp_path / "t"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)
    manifest = (out / "manifest.json").read_text()
    (out / "manifest.json").write_text(
        manifest.replace('"format_version": 2', '"format_version": 99')
    )
    with pytest.raises(TrialsError, match="newer than this pushlog reads"):
        load_trials(out)
    (out / "manifest.json").write_text(manifest)
    (out / "frames.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(TrialsError, match=r"frames\.parquet: fails its checksum"):
        load_trials(out)
    with pytest.raises(TrialsError, match="not a trials dataset"):
        load_trials(tmp_path)


def test_the_object_comes_from_the_log_unless_named(tmp_path: Path) -> None:
    """A cart log ingests with no --object; an explicit name wins; objects do not mix."""
    cart, chair = tmp_path / "cart.mcap", tmp_path / "chair.mcap"
    write_session(cart, object_name="cart")
    write_session(chair)
    out = tmp_path / "t"
    run = CliRunner().invoke(cli, ["ingest", str(cart), "--out", str(out)])
    assert run.exit_code == 0, run.output
    ds = load_trials(out)
    assert ds.obj is not None and ds.obj.name == "cart"
    assert counts(ds)["kept"] == len(default_pushes())
    # an explicit name is not overridden by the log: the chain to 'chair' is missing,
    # and the error says which object the log is of
    run = CliRunner().invoke(
        cli, ["ingest", str(cart), "--object", "chair", "--out", str(tmp_path / "u")]
    )
    assert run.exit_code != 0
    assert "pass --object cart" in str(run.exception)
    assert not (tmp_path / "u").exists()
    # a chair log and a cart log are two datasets, not one
    run = CliRunner().invoke(cli, ["ingest", str(chair), str(cart), "--out", str(tmp_path / "v")])
    assert run.exit_code != 0
    assert "'cart' after logs of the 'chair'" in str(run.exception)
    assert not (tmp_path / "v").exists()
