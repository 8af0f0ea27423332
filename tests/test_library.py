"""Building, updating, storing and inspecting libraries; on scripted and recorded logs."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.samples import SyntheticPush, default_pushes, write_session
from pushlog.cli import cli
from pushlog.errors import PushlogError
from pushlog.io.store.library import LibraryError, load_library, require_kept, save_library
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import (
    BuildParams,
    KeyframeParams,
    build_library,
    keyframe_indices,
    update_library,
)
from pushlog.stages.params import ResampleParams
from pushlog.stages.segment import SegmentParams, segment_data, segment_events
from pushlog.stages.timeline import resample
from pushlog.types.library import EXECUTED, RECORDED, Library
from pushlog.types.trials import TrialFrames, TrialsDataset
from tests.conftest import SAMPLES


def test_keyframes_every_k_and_last() -> None:
    assert keyframe_indices(25, 10).tolist() == [0, 10, 20, 24]
    assert keyframe_indices(21, 10).tolist() == [0, 10, 20]
    assert keyframe_indices(1, 10).tolist() == [0]


def _repeated(tmp_path: Path, copies: int = 4) -> TrialsDataset:
    # the same configurations with a little spread in speed: a spread of outcomes
    pushes = [
        dataclasses.replace(p, configuration=-1, deceleration=p.deceleration * (1 + 0.02 * k))
        for k in range(copies)
        for p in default_pushes()
    ]
    path = tmp_path / "rep.bag"
    write_session(path, pushes=pushes, events=False)
    return ingest([path], TopicMap(), IngestParams())


def test_build_statistics_and_store_round_trip(tmp_path: Path) -> None:
    ds = _repeated(tmp_path)
    assert ds.configurations == [0, 1, 2] * 4
    lib = build_library(ds, BuildParams())
    assert [s.stats.n for s in lib.sequences] == [4, 4, 4]
    finals = np.array(
        [t.final for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 1]
    )
    assert np.allclose(lib.sequences[1].stats.mean, finals.mean(axis=0))
    assert np.allclose(lib.sequences[1].stats.covariance, np.cov(finals.T))
    assert all(s.kept for s in lib.sequences)
    assert lib.sequences[0].sequence.keyframes[-1] == len(lib.sequences[0].sequence) - 1
    save_library(lib, tmp_path / "lib")
    back = load_library(tmp_path / "lib")
    for a, b in zip(lib.sequences, back.sequences, strict=True):
        assert np.array_equal(a.stats.m2, b.stats.m2) and np.array_equal(a.stats.mean, b.stats.mean)
        assert np.array_equal(a.sequence.command, b.sequence.command)
        assert np.array_equal(a.sequence.keyframes, b.sequence.keyframes)
        assert a.kept == b.kept and a.batch == b.batch
    assert np.array_equal(back.object_footprint, lib.object_footprint)


def test_update_equals_building_from_everything(tmp_path: Path) -> None:
    ds = _repeated(tmp_path, copies=6)
    first = dataclasses.replace(ds, trials=ds.trials[:9], configurations=ds.configurations[:9])
    rest = dataclasses.replace(ds, trials=ds.trials[9:], configurations=ds.configurations[9:])
    whole = build_library(ds, BuildParams())
    merged = update_library(build_library(first, BuildParams()), rest, BuildParams())
    assert len(merged.sequences) == 3
    for a, b in zip(whole.sequences, merged.sequences, strict=True):
        assert a.stats.n == b.stats.n == 6
        assert np.allclose(a.stats.mean, b.stats.mean) and np.allclose(a.stats.m2, b.stats.m2)


def test_outlier_trial_is_excluded_and_counted(tmp_path: Path) -> None:
    ds = _repeated(tmp_path, copies=6)
    bad = ds.trials[4]  # configuration 1, second trial: the object "hit something"
    moved = bad.object_in_start.copy()
    moved[-1, 0] += 0.8
    ds.trials[4] = dataclasses.replace(bad, object_in_start=moved)
    lib = build_library(ds, BuildParams())
    seq = lib.sequences[1]
    assert seq.stats.n == 5 and seq.outliers == 1
    assert [t.used for t in seq.trials] == [True, False, True, True, True, True]
    assert "outlier" in seq.trials[1].reason


def test_reliability_filter_and_min_trials() -> None:
    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    lib = build_library(ds, BuildParams())
    assert [s.kept for s in lib.sequences] == [False] * 3
    assert "only 1 trial" in lib.sequences[0].reason
    with pytest.raises(
        LibraryError, match=r"none of the library.s 3 sequences passed the reliability"
    ):
        require_kept(lib, Path("libs/x"))


def test_damaged_and_newer_libraries(tmp_path: Path) -> None:
    lib = build_library(_repeated(tmp_path, 2), BuildParams())
    out = tmp_path / "lib"
    save_library(lib, out)
    with pytest.raises(Exception, match="--force"):
        save_library(lib, out)
    manifest = (out / "manifest.json").read_text()
    (out / "manifest.json").write_text(
        manifest.replace('"format_version": 2', '"format_version": 7')
    )
    with pytest.raises(LibraryError, match="format version 7 is newer"):
        load_library(out)
    (out / "manifest.json").write_text("{not json")
    with pytest.raises(LibraryError, match=r"damaged manifest\.json"):
        load_library(out)
    (out / "manifest.json").write_text(manifest)
    (out / "frames.parquet").unlink()
    with pytest.raises(LibraryError, match=r"frames\.parquet: cannot read"):
        load_library(out)
    with pytest.raises(LibraryError, match="not a library"):
        load_library(tmp_path)


def test_cli_ingest_build_show_export_plot(tmp_path: Path) -> None:
    log = tmp_path / "rep.mcap"
    pushes = [
        dataclasses.replace(p, deceleration=p.deceleration * (1 + 0.03 * k))
        for k in range(3)
        for p in default_pushes()
    ]
    write_session(log, pushes=pushes)
    runner = CliRunner()
    trials, lib = tmp_path / "trials", tmp_path / "lib"
    r = runner.invoke(
        cli,
        ["ingest", str(log), "--pipeline", "pipelines/sim.yaml", "--out", str(trials), "--json"],
    )
    assert r.exit_code == 0, r.output
    assert json.loads(r.output[r.output.index("{") :])["kept"] == 9
    r = runner.invoke(cli, ["build-library", str(trials), "--out", str(lib), "--json"])
    assert r.exit_code == 0, r.output
    built = json.loads(r.stdout)
    assert built.pop("trials")["recorded"] == {"trials": 9, "sequences": 3, "outliers": 0}
    assert built.pop("gaps")[0]["kind"] == "few trials"  # 3 trials each
    assert built == {"out": str(lib), "sequences": 3, "reliable": 3, "dropped": 0}
    merged = tmp_path / "merged"
    r = runner.invoke(cli, ["library", "merge", str(lib), str(lib), "--out", str(merged), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout) == {"out": str(merged), "merged": 2, "sequences": 3, "reliable": 3}
    pipe = tmp_path / "p.yaml"
    pipe.write_text(f"stages:\n  - {{name: show, run: [library, show, '{lib}']}}\n")
    r = runner.invoke(cli, ["run", str(pipe), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout[r.stdout.rindex('{\n  "ran"') :]) == {"ran": ["show"], "skipped": []}
    r = runner.invoke(cli, ["library", "show", str(lib), "--json"])
    rows = json.loads(r.output)
    assert [x["trials"] for x in rows] == [3, 3, 3] and all(x["kept"] for x in rows)
    r = runner.invoke(cli, ["library", "export", str(lib), "--json"])
    doc = json.loads(r.output)
    s0 = doc["sequences"][0]
    assert len(s0["keyframes"]["object_in_start"]) == len(s0["keyframes"]["index"])
    assert len(s0["covariance"]) == 3 and s0["n"] == 3
    assert doc["object"]["footprint"] and doc["robot"]["footprint"]
    png = tmp_path / "fig.png"
    r = runner.invoke(cli, ["library", "plot", str(lib), "--out", str(png)])
    assert r.exit_code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = runner.invoke(cli, ["build-library", str(trials), "--out", str(lib)])
    assert r.exit_code != 0  # refuses to overwrite
    r = runner.invoke(cli, ["build-library", "--update", str(lib), str(trials)])
    assert r.exit_code == 0, r.output
    assert [s.stats.n for s in load_library(lib).sequences] == [6, 6, 6]


@pytest.mark.sim
def test_recorded_log_segments_and_groups_like_its_events(tmp_path: Path) -> None:
    from pushlog.sim.params import RecordParams
    from pushlog.sim.recorder import record

    log = tmp_path / "rec.mcap"
    record(RecordParams(configs=3, trials=3, seed=5), log, LogFormat.MCAP)
    from pushlog.io.extract import extract
    from pushlog.io.reader import open_log

    with open_log(log) as reader:
        ex = extract(reader, TopicMap())
    tl = resample(ex, ResampleParams())
    by_events, dropped_e = segment_events(tl, ex.events, SegmentParams())
    by_data, dropped_d = segment_data(tl, SegmentParams())
    assert dropped_e == dropped_d == []
    assert len(by_events) == len(by_data) == 9
    for e, d in zip(by_events, by_data, strict=True):
        assert (
            abs(d.start - e.start) <= 2
        )  # PUSH_START is stamped one tick before the first command
        assert abs(d.end - e.end) <= 20  # AT_REST is stamped after the 0.5 s rest window
    # grouping by clustering (events ignored) equals the configurations of the events
    ds_events = ingest([log], TopicMap(), IngestParams())
    ds_data = ingest([log], dataclasses.replace(TopicMap(), events=None), IngestParams())
    assert ds_events.configurations == ds_data.configurations
    lib = build_library(ds_events, BuildParams())
    assert [s.stats.n for s in lib.sequences] == [3, 3, 3]
    for s in lib.sequences:
        assert s.stats.std[0] < 0.3 and s.stats.std[2] < math.radians(30)


def _executed_like(t: TrialFrames, lib_id: str, seq: int, dx: float) -> TrialFrames:
    """A copy of a recorded trial as an execution's push of ``seq``, its rest moved by dx."""
    obj = t.object_in_start.copy()
    obj[-1, 0] += dx
    return dataclasses.replace(
        t,
        object_in_start=obj,
        origin=EXECUTED,
        sequence_id=seq,
        library=lib_id,
        log="run.mcap",
    )


def test_executed_pushes_widen_an_overconfident_sequence_and_botched_ones_are_rejected(
    tmp_path: Path,
) -> None:
    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    old = lib.sequences[1]
    t = next(t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 1)
    base = float(old.stats.mean[0] - t.final[0])  # shifts relative to the sequence's mean
    shifts = [0.08, -0.08, 0.08, -0.08, 0.08, -0.08, 0.60]  # the last one botched
    pushes = [_executed_like(t, lib.content_id(), 1, base + d) for d in shifts]
    new_ds = TrialsDataset(trials=pushes, configurations=[0] * len(pushes), obj=ds.obj)
    updated = update_library(lib, new_ds, BuildParams())
    seq = updated.sequences[1]
    added = seq.trials[len(old.trials) :]
    assert [a.origin for a in added] == [EXECUTED] * len(shifts)
    assert [a.used for a in added] == [True] * 6 + [False]
    assert seq.stats.n == old.stats.n + 6
    assert seq.stats.std[0] > 3 * old.stats.std[0]  # the spread it had not seen
    # the recorded trials keep their origin; the other sequences are untouched
    assert {a.origin for a in seq.trials[: len(old.trials)]} == {RECORDED}
    assert updated.sequences[0] == lib.sequences[0]
    save_library(updated, tmp_path / "updated")
    back = load_library(tmp_path / "updated")
    assert [a.origin for a in back.sequences[1].trials] == [a.origin for a in seq.trials]
    assert back.content_id() == updated.content_id() != lib.content_id()


def test_a_later_recording_far_from_the_stored_statistics_is_rejected(tmp_path: Path) -> None:
    """The merge rule on a hand-built pair: a sequence of 4 trials with a known spread, then a
    second recording session with one trial at d² = 4 and one at d² = 40 against it (computed
    here with numpy): the first joins the statistics, the second is excluded (χ²₃ at p = 0.001
    is 16.27)."""
    ds = _repeated(tmp_path, copies=6)
    ones = [k for k, c in enumerate(ds.configurations) if c == 1]
    base = ds.trials[ones[0]].final
    spread = np.array(
        [[0.05, 0.0, 0.0], [-0.05, 0.02, 0.01], [0.0, -0.04, 0.03], [0.02, 0.03, -0.04]]
    )

    def landing_at(k: int, final: np.ndarray) -> TrialFrames:
        t = ds.trials[k]
        frames = t.object_in_start.copy()
        frames[-1] = final
        return dataclasses.replace(t, object_in_start=frames)

    for k, off in zip(ones[:4], spread, strict=True):
        ds.trials[k] = landing_at(k, base + off)
    first = dataclasses.replace(ds, trials=ds.trials[:12], configurations=ds.configurations[:12])
    lib = build_library(first, BuildParams())
    finals = base + spread
    mean, cov = finals.mean(axis=0), np.cov(finals.T)
    inv = np.linalg.inv(cov)
    v = np.array([0.3, -0.2, 0.5])
    unit = v / math.sqrt(float(v @ inv @ v))  # d² = 1 along v
    near, far = mean + 2.0 * unit, mean + math.sqrt(40.0) * unit
    later = [landing_at(ones[4], near), landing_at(ones[5], far)]
    second = TrialsDataset(trials=later, configurations=[1, 1], obj=ds.obj)
    seq = update_library(lib, second, BuildParams()).sequences[1]
    assert [t.used for t in seq.trials[4:]] == [True, False]
    assert seq.stats.n == 5
    np.testing.assert_allclose(seq.stats.mean, np.vstack([finals, near]).mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(
        seq.stats.covariance, np.cov(np.vstack([finals, near]).T), atol=1e-12
    )


def test_merging_session_libraries_equals_building_from_all_their_trials(tmp_path: Path) -> None:
    """Two sessions of the same three configurations and one with a fourth that only it
    has: the merge equals one library built from every trial (Chan's merge, by hand-built
    sessions), the new configuration is appended with the next id in a new batch, and a
    library of another object is refused."""
    from pushlog.apps.samples import SyntheticPush
    from pushlog.library.build import merge_libraries

    ds = _repeated(tmp_path, copies=6)
    first = dataclasses.replace(ds, trials=ds.trials[:9], configurations=ds.configurations[:9])
    rest = dataclasses.replace(ds, trials=ds.trials[9:], configurations=ds.configurations[9:])
    a, b = build_library(first, BuildParams()), build_library(rest, BuildParams())
    whole = build_library(ds, BuildParams())
    merged = merge_libraries([a, b], BuildParams())
    assert len(merged.sequences) == 3
    for w, m in zip(whole.sequences, merged.sequences, strict=True):
        assert w.stats.n == m.stats.n == 6 and w.kept == m.kept
        np.testing.assert_allclose(m.stats.mean, w.stats.mean, atol=1e-12)
        np.testing.assert_allclose(m.stats.m2, w.stats.m2, atol=1e-12)
        assert len(m.trials) == 6
    assert merged.params["merge"]["libraries"] == 2
    assert len(merged.sources) == len(a.sources) + len(b.sources)
    # a configuration only the second session has: appended, next id, a new batch
    other = tmp_path / "other.bag"
    extra = SyntheticPush(-1, (-0.9, 0.3, 0.4), 0.45, 1.2, 0.5)
    write_session(
        other, pushes=[extra, dataclasses.replace(extra, deceleration=0.66)], events=False
    )
    c = build_library(ingest([other], TopicMap(), IngestParams()), BuildParams())
    assert len(c.sequences) == 1
    grown = merge_libraries([a, c], BuildParams())
    assert [s.sequence_id for s in grown.sequences] == [0, 1, 2, 3]
    assert grown.sequences[3].batch == max(s.batch for s in a.sequences) + 1
    assert grown.sequences[3].stats.n == c.sequences[0].stats.n
    np.testing.assert_array_equal(grown.sequences[3].stats.mean, c.sequences[0].stats.mean)
    chair_as_cart = dataclasses.replace(b, object_name="cart")
    with pytest.raises(PushlogError, match="cannot merge a library of 'cart'"):
        merge_libraries([a, chair_as_cart], BuildParams())
    with pytest.raises(PushlogError, match="no library to merge"):
        merge_libraries([], BuildParams())


def test_a_manifest_number_beyond_a_double_is_damage(tmp_path: Path) -> None:
    lib = build_library(_repeated(tmp_path, 2), BuildParams())
    out = tmp_path / "lib"
    save_library(lib, out)
    manifest = (out / "manifest.json").read_text()
    assert '"keyframe_every": 10' in manifest
    (out / "manifest.json").write_text(
        manifest.replace('"keyframe_every": 10', '"keyframe_every": 1e400')
    )
    with pytest.raises(LibraryError, match=r"damaged manifest\.json .*1e400 is beyond a double"):
        load_library(out)


def test_an_update_with_new_configurations_appends_them_in_new_batches(tmp_path: Path) -> None:
    """Nine configurations the library does not have (and trials of one it has): each new
    one becomes a sequence with the next id, seven to a batch after the library's last,
    with the statistics a library built from the new trials alone gives it; the matched
    trials merge into their sequence; the update's source and version are recorded."""
    import pushlog
    from pushlog.apps.samples import SyntheticPush

    base = build_library(_repeated(tmp_path, copies=4), BuildParams())
    assert [s.sequence_id for s in base.sequences] == [0, 1, 2]
    fresh = [
        SyntheticPush(-1, (-0.9, -0.6 + 0.15 * k, 0.3 * (k % 3 - 1)), 0.3 + 0.02 * k, 1.0, 0.1)
        for k in range(9)
    ]
    old = dataclasses.replace(default_pushes()[1], configuration=-1)
    pushes = [
        dataclasses.replace(p, deceleration=p.deceleration * (1 + 0.03 * r))
        for r in range(2)
        for p in [*fresh, old]
    ]
    log = tmp_path / "new.bag"
    write_session(log, pushes=pushes, events=False)
    new = ingest([log], TopicMap(), IngestParams())
    alone = build_library(new, BuildParams())
    assert len(alone.sequences) == 10  # the construction: ten distinct configurations
    grown = update_library(base, new, BuildParams())
    ids = [s.sequence_id for s in grown.sequences]
    assert ids == list(range(12))  # 0-2 kept, 3-11 new, in the order of first appearance
    last = max(s.batch for s in base.sequences)
    assert base.batch_size == 7
    assert [s.batch for s in grown.sequences[3:]] == [last + 1] * 7 + [last + 2] * 2
    by_start = {tuple(np.round(s.sequence.robot_in_object[0], 6)): s for s in alone.sequences}
    for s in grown.sequences[3:]:
        twin = by_start[tuple(np.round(s.sequence.robot_in_object[0], 6))]
        assert s.stats.n == twin.stats.n == 2
        np.testing.assert_allclose(s.stats.mean, twin.stats.mean, atol=1e-12)
        np.testing.assert_allclose(s.stats.m2, twin.stats.m2, atol=1e-12)
        assert np.array_equal(s.sequence.keyframes, twin.sequence.keyframes)
        assert np.array_equal(s.sequence.command, twin.sequence.command)
    # the two trials of configuration 1 merged into sequence 1, the others untouched
    assert [s.stats.n for s in grown.sequences[:3]] == [4, 6, 4]
    assert grown.sequences[0] == base.sequences[0] and grown.sequences[2] == base.sequences[2]
    assert grown.sources == (*base.sources, *alone.sources)
    assert grown.pushlog_version == pushlog.__version__


def test_executions_merge_by_their_sequence_id_recordings_by_their_start(tmp_path: Path) -> None:
    """An execution's push carries the id of the sequence it replayed: it merges there even
    when the robot started it away from the recorded start (by id, not by matching). A
    recorded push with an id of its own merges where its start and commands match."""
    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    t = next(t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 1)
    executed = []
    for r in [t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 0][:3]:
        moved = r.robot_in_object.copy()  # outcomes the sequence has seen: no outliers
        moved[:, 1] += 0.5  # beyond the clustering tolerance: matches no sequence by its start
        executed.append(
            dataclasses.replace(_executed_like(r, lib.content_id(), 0, 0.0), robot_in_object=moved)
        )
    grown = update_library(
        lib, TrialsDataset(trials=executed, configurations=[0] * 3, obj=ds.obj), BuildParams()
    )
    assert len(grown.sequences) == 3, "an execution of sequence 0 became a new sequence"
    assert [s.stats.n for s in grown.sequences] == [4 + 3, 4, 4]
    # recorded trials of configuration 1 that happen to carry id 0: merged by their start
    recorded = [dataclasses.replace(t, sequence_id=0, origin=RECORDED) for _ in range(2)]
    again = update_library(
        lib, TrialsDataset(trials=recorded, configurations=[0, 0], obj=ds.obj), BuildParams()
    )
    assert [s.stats.n for s in again.sequences] == [4, 6, 4]


def _one_trial_library(tmp_path: Path, name: str, pushes: list[SyntheticPush]) -> Library:
    log = tmp_path / f"{name}.bag"
    write_session(log, pushes=pushes, events=False)
    return build_library(ingest([log], TopicMap(), IngestParams()), BuildParams())


def test_merging_many_new_sequences_numbers_and_batches_them_and_decides_reliability_again(
    tmp_path: Path,
) -> None:
    """A later session with nine configurations the first lacks and one it has once: ids
    follow on, seven to a batch; the shared one, unreliable with one trial, becomes
    reliable with the second session's trials (kept and reason decided again)."""
    import pushlog
    from pushlog.library.build import merge_libraries

    shared = dataclasses.replace(default_pushes()[1], configuration=-1)
    first = _one_trial_library(tmp_path, "a", [shared])
    assert [(s.stats.n, s.kept) for s in first.sequences] == [(1, False)]
    assert first.sequences[0].reason.startswith("only 1 trial")
    fresh = [
        SyntheticPush(-1, (-0.9, -0.6 + 0.15 * k, 0.3 * (k % 3 - 1)), 0.3 + 0.02 * k, 1.0, 0.1)
        for k in range(9)
    ]
    pushes = [
        dataclasses.replace(p, deceleration=p.deceleration * (1 + 0.03 * r))
        for r in range(2)
        for p in [*fresh, shared]
    ]
    second = _one_trial_library(tmp_path, "b", pushes)
    merged = merge_libraries([first, second], BuildParams())
    assert [s.sequence_id for s in merged.sequences] == list(range(10))
    assert [s.batch for s in merged.sequences[1:]] == [1] * 7 + [2] * 2
    s0 = merged.sequences[0]
    assert (s0.stats.n, s0.kept, s0.reason) == (3, True, "reliable")
    assert merged.pushlog_version == pushlog.__version__
    assert merged.params["merge"] == {"libraries": 2, "build": dataclasses.asdict(BuildParams())}


def test_updates_are_refused_for_another_object_or_another_librarys_executions(
    tmp_path: Path,
) -> None:
    import re

    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    assert ds.obj is not None
    cart = dataclasses.replace(ds, obj=dataclasses.replace(ds.obj, name="cart"))
    with pytest.raises(
        PushlogError,
        match=re.escape(
            "the trials are of 'cart', the library of 'chair'; update a library with trials "
            "of its own object"
        ),
    ):
        update_library(lib, cart, BuildParams())
    t = ds.trials[0]
    foreign = TrialsDataset(
        trials=[_executed_like(t, "lib-elsewhere", 0, 0.0)], configurations=[0], obj=ds.obj
    )
    with pytest.raises(
        PushlogError,
        match=re.escape(
            f"the trials hold executions made with library lib-elsewhere, not this one "
            f"({lib.content_id()}); update the library those executions used (`pushlog info` "
            "on the execution log names it), once"
        ),
    ):
        update_library(lib, foreign, BuildParams())
    from pushlog.library.build import merge_libraries

    with pytest.raises(
        PushlogError, match=r"^no library to merge; pass at least one library directory$"
    ):
        merge_libraries([], BuildParams())


def test_an_empty_library_numbers_from_zero_and_origins_are_counted(tmp_path: Path) -> None:
    from pushlog.library.build import trial_origins

    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    empty = dataclasses.replace(lib, sequences=())
    grown = update_library(empty, ds, BuildParams())
    assert [(s.sequence_id, s.batch) for s in grown.sequences] == [(0, 0), (1, 0), (2, 0)]
    # one outlier among five trials of a sequence: counted as one
    t = next(t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 1)
    far = _executed_like(t, lib.content_id(), 1, 5.0)
    near = [_executed_like(t, lib.content_id(), 1, 0.0) for _ in range(3)]
    used = update_library(
        lib, TrialsDataset(trials=[*near, far], configurations=[0] * 4, obj=ds.obj), BuildParams()
    )
    counts = trial_origins(used)
    assert counts[EXECUTED] == {"trials": 4, "sequences": 1, "outliers": 1}
    assert counts[RECORDED] == {"trials": 12, "sequences": 3, "outliers": 0}


def test_a_sequence_matches_by_its_first_frame_not_its_second() -> None:
    """The robot's start of a stored sequence is its first frame: a sequence whose robot
    moved 0.4 m by its second frame still matches a push from that first frame."""
    from pushlog.library.build import _matching

    lib_seq = build_library(_repeated_in_memory(), BuildParams()).sequences[0]
    start = lib_seq.sequence.robot_in_object.copy()
    start[1:, 0] += 0.4  # the robot far from its start from the second frame on
    moved = dataclasses.replace(
        lib_seq, sequence=dataclasses.replace(lib_seq.sequence, robot_in_object=start)
    )
    assert _matching([moved], start[0], lib_seq.sequence.command, BuildParams()) == 0
    assert _matching([moved], start[1], lib_seq.sequence.command, BuildParams()) is None


def _repeated_in_memory() -> TrialsDataset:
    import tempfile

    return _repeated(Path(tempfile.mkdtemp()))


def test_an_update_decides_reliability_again(tmp_path: Path) -> None:
    """One trial: unreliable (its spread unknown); two more of the same configuration in a
    later recording make it reliable — kept and its reason both follow."""
    shared = dataclasses.replace(default_pushes()[1], configuration=-1)
    one = _one_trial_library(tmp_path, "one", [shared])
    assert (one.sequences[0].kept, one.sequences[0].reason[:12]) == (False, "only 1 trial")
    log = tmp_path / "more.bag"
    more = [dataclasses.replace(shared, deceleration=shared.deceleration * f) for f in (1.02, 0.98)]
    write_session(log, pushes=more, events=False)
    grown = update_library(one, ingest([log], TopicMap(), IngestParams()), BuildParams())
    s = grown.sequences[0]
    assert (s.stats.n, s.kept, s.reason) == (3, True, "reliable")


def test_a_built_library_records_its_trials_and_their_sources(tmp_path: Path) -> None:
    """Each sequence: its first trial's frames with times from 0, keyframes every k and the
    last, the log it came from; each trial: its log, index, final pose, used or why not; the
    library: where its trials came from."""
    ds = _repeated(tmp_path)
    ds = dataclasses.replace(ds, source="trials/", source_sha256="ab" * 32)
    lib = build_library(ds, BuildParams(keyframes=KeyframeParams(every=7)))
    for s in lib.sequences:
        first = next(
            t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == s.sequence_id
        )
        assert s.sequence.t_ns[0] == 0
        assert np.array_equal(s.sequence.t_ns, first.t_ns - first.t_ns[0])
        assert s.sequence.keyframes.tolist() == keyframe_indices(len(first), 7).tolist()
        assert s.source_log == first.log
        mine = [t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == s.sequence_id]
        for outcome, t in zip(s.trials, mine, strict=True):
            assert (outcome.log, outcome.log_trial) == (t.log, t.log_trial)
            assert outcome.final == tuple(float(v) for v in t.final)
            assert (outcome.used, outcome.reason) == (True, "")
    assert lib.sources[-1]["kind"] == "trials"
    assert lib.sources[-1]["path"] == "trials/"
    assert lib.sources[-1]["sha256"] == "ab" * 32


def test_an_outlier_trial_says_why(tmp_path: Path) -> None:
    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    t = next(t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 1)
    far = _executed_like(t, lib.content_id(), 1, 5.0)
    near = [_executed_like(t, lib.content_id(), 1, 0.0) for _ in range(3)]
    used = update_library(
        lib, TrialsDataset(trials=[*near, far], configurations=[0] * 4, obj=ds.obj), BuildParams()
    )
    added = used.sequences[1].trials[-4:]
    assert [(a.used, a.reason) for a in added] == [(True, "")] * 3 + [
        (False, "outlier: far from the other trials of its configuration")
    ]
    assert added[-1].final[0] == pytest.approx(float(far.final[0]))
    assert added[-1].final[1] == pytest.approx(float(far.final[1]))


def test_updates_and_merges_stamp_this_version_and_match_by_the_first_frame(
    tmp_path: Path,
) -> None:
    """A library made by an older pushlog, updated or merged, says this version made it;
    an execution of a sequence id the library lacks falls back to matching, and pushes match
    by their first frame even when the robot is far by their second."""
    import pushlog
    from pushlog.library.build import merge_libraries

    ds = _repeated(tmp_path)
    old = dataclasses.replace(build_library(ds, BuildParams()), pushlog_version="0.0.1")
    t = next(t for t, c in zip(ds.trials, ds.configurations, strict=True) if c == 0)
    walked = t.robot_in_object.copy()
    walked[1:, 0] -= 0.4  # far from the start from the second frame on
    # an execution of a sequence id the library lacks, the robot far by its second frame:
    # it falls back to matching, by the first frame
    unknown = dataclasses.replace(
        _executed_like(t, old.content_id(), 99, 0.0), robot_in_object=walked
    )
    grown = update_library(
        old, TrialsDataset(trials=[unknown], configurations=[0], obj=ds.obj), BuildParams()
    )
    assert grown.pushlog_version == pushlog.__version__
    assert [s.stats.n for s in grown.sequences] == [5, 4, 4]
    other = dataclasses.replace(
        old,
        sequences=(
            dataclasses.replace(
                old.sequences[0],
                sequence=dataclasses.replace(old.sequences[0].sequence, robot_in_object=walked),
            ),
        ),
    )
    merged = merge_libraries([old, other], BuildParams())
    assert merged.pushlog_version == pushlog.__version__
    assert [s.stats.n for s in merged.sequences] == [8, 4, 4]


def test_a_dataset_whose_trials_and_configurations_differ_in_length_is_refused(
    tmp_path: Path,
) -> None:
    ds = _repeated(tmp_path)
    lib = build_library(ds, BuildParams())
    short = dataclasses.replace(ds, configurations=ds.configurations[:-1])
    with pytest.raises(ValueError, match="zip"):
        update_library(lib, short, BuildParams())
