"""Damaged stores: every bit flip or truncation is an error, or the values read are unchanged.

Each case damages one file of a store (the trials dataset, the library, the plan file) — a
single-bit flip, a few random bytes, or a truncation — and loads it. A clean error passes; so
does a load whose values equal the original's exactly. Anything else (a changed value, a
traceback of another type) fails. ``PUSHLOG_FUZZ_CASES`` sets the cases per store (default 60).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pushlog import api
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.errors import PushlogError
from pushlog.io.store import MANIFEST
from pushlog.io.store.library import LibraryError, load_library, save_library
from pushlog.io.store.plan import read_plan
from pushlog.io.store.trials import load_trials, save_trials
from pushlog.io.topicmap import TopicMap
from pushlog.types.library import Library
from tests.conftest import reachable_goal
from tests.io.stores import restamped

N_CASES = int(os.environ.get("PUSHLOG_FUZZ_CASES", "60"))
ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "datasets" / "samples"


def _fingerprint(x: object) -> object:
    """A comparable image of a loaded store: arrays by shape, dtype and bytes."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return tuple(
            (f.name, _fingerprint(getattr(x, f.name)))
            for f in dataclasses.fields(x)
            if f.name not in {"source", "source_sha256"}  # where it was read from
        )
    if isinstance(x, np.ndarray):
        return (x.shape, x.dtype.str, x.tobytes())
    if isinstance(x, list | tuple):
        return tuple(_fingerprint(v) for v in x)
    if isinstance(x, dict):
        return tuple(sorted((str(k), _fingerprint(v)) for k, v in x.items()))
    return repr(x)


def _damage(original: bytes, rng: np.random.Generator, case: int) -> bytes:
    data = bytearray(original)
    if case % 3 == 0:
        pos = int(rng.integers(0, len(data)))
        data[pos] ^= 1 << int(rng.integers(0, 8))
    elif case % 3 == 1:
        for pos in rng.integers(0, len(data), size=int(rng.integers(2, 8))):
            data[int(pos)] ^= int(rng.integers(1, 256))
    else:
        data = data[: int(rng.integers(0, len(data)))]
    return bytes(data)


def _fuzz(files: list[Path], load: Callable[[], object], seed: int) -> dict[str, int]:
    truth = _fingerprint(load())
    originals = {f: f.read_bytes() for f in files}
    rng = np.random.default_rng(seed)
    outcomes = {"error": 0, "unchanged": 0}
    lines: list[str] = []
    for case in range(N_CASES):
        target = files[case % len(files)]
        target.write_bytes(_damage(originals[target], rng, case))
        try:
            got = load()
        except PushlogError as err:
            lines.append(str(err))
            outcomes["error"] += 1
        else:
            assert _fingerprint(got) == truth, f"case {case}: {target.name} damaged, values changed"
            outcomes["unchanged"] += 1
        finally:
            target.write_bytes(originals[target])
    assert not [e for e in lines if "\n" in e], "an error of more than one line"
    return outcomes


def test_a_damaged_library_is_detected(library: Library, tmp_path: Path) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    files = sorted(out.iterdir())
    outcomes = _fuzz(files, lambda: load_library(out), seed=1)
    assert outcomes["error"] >= N_CASES * 0.9, outcomes


def test_a_damaged_trials_dataset_is_detected(tmp_path: Path) -> None:
    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)
    files = sorted(out.iterdir())
    outcomes = _fuzz(files, lambda: load_trials(out), seed=2)
    assert outcomes["error"] >= N_CASES * 0.9, outcomes


def test_a_damaged_plan_is_detected(library: Library, tmp_path: Path) -> None:
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    start = np.array([7.5, 7.5, 0.0])
    out = tmp_path / "plan.mcap"
    api.plan_to_file(
        lib_dir,
        ROOT / "datasets" / "maps" / "empty_15x15.yaml",
        tuple(start),
        tuple(reachable_goal(library, start)),
        out=out,
    )
    outcomes = _fuzz([out], lambda: read_plan(out), seed=3)
    # flips in the summary section after the data section leave the values unchanged
    assert outcomes["error"] >= N_CASES * 0.5, outcomes


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(keyframe_every=1e300), "keyframe_every"),
        (lambda d: d.update(keyframe_every=0), "keyframe_every"),
        (lambda d: d.update(batch_size=True), "batch_size"),
        (lambda d: d.update(sources=5), "sources"),
        (lambda d: d["object"].update(footprint=[[0, 0], [1, 0]]), "footprint must be 3"),
        (
            lambda d: d["object"].update(footprint=[[0, 0], [1, 1], [1, 0], [0, 1]]),
            "not a simple polygon",
        ),
        (lambda d: d["robot"].update(footprint=[[0, 0], [1e6, 0], [0, 1]]), "m across"),
        (lambda d: d["object"].update(name=["chair"]), "wrong type"),
    ],
)
def test_signed_but_invalid_manifests_are_refused(
    library: Library, tmp_path: Path, edit: Callable[[dict[str, object]], None], message: str
) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    restamped(out, edit)
    with pytest.raises(LibraryError, match=message):
        load_library(out)


@pytest.mark.parametrize(
    ("table", "column", "value", "message"),
    [
        ("frames.parquet", "robot_in_object_theta", float("nan"), "NaN or inf"),
        ("frames.parquet", "cmd_vx", float("inf"), "NaN or inf"),
        ("sequences.parquet", "m2_xx", -1.0, "not positive semi-definite"),
        ("sequences.parquet", "m2_xy", 5.0, "not positive semi-definite"),
        ("sequences.parquet", "n", 0, "count of 0"),
        ("trials.parquet", "sequence_id", None, "damaged library"),
    ],
)
def test_signed_but_invalid_tables_are_refused(
    library: Library, tmp_path: Path, table: str, column: str, value: object, message: str
) -> None:
    out = tmp_path / "lib"
    save_library(library, out)
    t = pq.read_table(out / table)
    values = t.column(column).to_pylist()
    values[0] = value
    t = t.set_column(t.schema.get_field_index(column), column, pa.array(values, t[column].type))
    pq.write_table(t, out / table)
    restamped(out, lambda _: None)
    with pytest.raises(LibraryError, match=message):
        load_library(out)


def test_a_renamed_store_still_loads(library: Library, tmp_path: Path) -> None:
    # the checksums cover content, not the directory's name or place
    out = tmp_path / "lib"
    save_library(library, out)
    moved = tmp_path / "elsewhere" / "renamed"
    moved.parent.mkdir()
    shutil.move(out, moved)
    assert _fingerprint(load_library(moved)) == _fingerprint(library)


def test_a_trials_dataset_reads_back_exactly_as_it_was_saved(tmp_path: Path) -> None:
    """Every field of every trial, the object, the logs and the parameters, compared with
    the dataset in memory before it was saved (not with another load): recorded trials from
    events and an executed trial attributed to a library's sequence."""
    from pushlog.types.library import EXECUTED

    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    assert len(ds.trials) >= 3 and all(t.from_events for t in ds.trials)
    from pushlog.io.store import content_hash
    from pushlog.types.trials import DroppedTrial

    ds.trials[1] = dataclasses.replace(
        ds.trials[1], origin=EXECUTED, sequence_id=4, library="abc123", from_events=False
    )
    ds.dropped = [
        DroppedTrial("a.mcap", 3, 5, "trial aborted: the robot lost the object", 10, 20),
        DroppedTrial("b.bag", 7, -1, "too short", 1_000, 2_000),
    ]
    ds.pushlog_version = "0.0.9"  # made by an older pushlog: it says so when read back
    ds.params = {**ds.params, "min_frames": 12}
    out = tmp_path / "trials"
    save_trials(ds, out)
    back = load_trials(out)
    assert _fingerprint(back) == _fingerprint(ds)
    assert back.dropped == ds.dropped and back.pushlog_version == "0.0.9"
    assert back.params["min_frames"] == 12
    assert back.source == str(out) and back.source_sha256 == content_hash(out)
    got = back.trials[1]
    assert (got.origin, got.sequence_id, got.library, got.from_events) == (
        EXECUTED, 4, "abc123", False,
    )  # fmt: skip
    assert back.trials[0].origin == "recorded" and back.trials[0].sequence_id == -1
    assert got.t_ns.dtype == np.int64 and got.robot_in_map.dtype == np.float64


def test_a_trials_table_reads_in_pandas_as_the_trials_it_holds(tmp_path: Path) -> None:
    """What a pandas user sees: one row per frame with its trial, frame number, time since
    the trial began and log; the trials table one row per trial with its grouping."""
    from pushlog.types.trials import DroppedTrial

    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    ds.trials[0] = dataclasses.replace(ds.trials[0], from_events=False)
    ds.dropped = [DroppedTrial("b.bag", 7, 2, "too short", 1_000, 2_000)]
    out = tmp_path / "trials"
    save_trials(ds, out)
    frames = pq.read_table(out / "frames.parquet").to_pandas()
    table = pq.read_table(out / "trials.parquet").to_pandas()
    for i, t in enumerate(ds.trials):
        rows = frames[frames["trial"] == i]
        assert rows["frame"].tolist() == list(range(len(t)))
        assert rows["t_rel_ns"].tolist() == (t.t_ns - t.t_ns[0]).tolist()
        assert rows["t_ns"].tolist() == t.t_ns.tolist()
        assert set(rows["log"].astype(str)) == {t.log}
        assert rows["log_trial"].tolist() == [t.log_trial] * len(t)
    kept = table[table["status"] == "kept"].sort_values("trial")
    assert kept["grouping"].tolist() == [
        "events" if t.from_events else "clustered" for t in ds.trials
    ]
    assert kept["log"].tolist() == [t.log for t in ds.trials]
    assert kept["start_ns"].tolist() == [int(t.t_ns[0]) for t in ds.trials]
    assert kept["end_ns"].tolist() == [int(t.t_ns[-1]) for t in ds.trials]
    finals = np.array([t.final for t in ds.trials])
    np.testing.assert_array_equal(kept[["final_x", "final_y", "final_theta"]].to_numpy(), finals)
    assert set(kept["reason"]) == {""}
    (gone,) = table[table["status"] == "dropped"].to_dict("records")
    assert {k: gone[k] for k in ("log", "log_trial", "source_configuration", "reason")} == {
        "log": "b.bag", "log_trial": 7, "source_configuration": 2, "reason": "too short",
    }  # fmt: skip
    assert (gone["start_ns"], gone["end_ns"], gone["frames"]) == (1_000, 2_000, 0)
    assert (gone["trial"], gone["configuration"], gone["sequence_id"]) == (-1, -1, -1)
    raw = [r for r in pq.read_table(out / "trials.parquet").to_pylist() if r["status"] == "dropped"]
    assert all(
        math.isnan(raw[0][k]) for k in ("final_x", "final_y", "final_theta")
    )  # NaN, not null
    assert (gone["grouping"], gone["origin"], gone["library"]) == ("", "", "")


def test_an_empty_trials_dataset_reads_back_empty(tmp_path: Path) -> None:
    """A log with no usable push still makes a dataset (its manifest says why): it saves
    and loads with every table empty, not a row of zeros."""
    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    empty = dataclasses.replace(ds, trials=[], configurations=[])
    out = tmp_path / "trials"
    save_trials(empty, out)
    back = load_trials(out)
    assert back.trials == [] and back.configurations == []
    assert pq.read_table(out / "frames.parquet").num_rows == 0


def test_a_library_with_executed_trials_and_dropped_sequences_reads_back_exactly(
    library: Library, tmp_path: Path
) -> None:
    """The library as a run leaves it: one sequence with executed pushes merged (origin,
    used flags, the new statistics), another not kept with its reason; every field as it
    was in memory."""
    from pushlog.library.build import BuildParams, merge_executed_push

    q = library.kept[0]
    for dx in (0.01, -0.02, 0.5):  # the last one an outlier: recorded, not used
        q = merge_executed_push(q, q.stats.mean + np.array([dx, 0.0, 0.0]), BuildParams())
    assert [t.used for t in q.trials[-3:]] == [True, True, False]
    dropped = dataclasses.replace(library.kept[1], kept=False, reason="spread 0.3 m > 0.2 m")
    seqs = tuple(
        q if s.sequence_id == q.sequence_id else dropped if s.sequence_id == dropped.sequence_id
        else s
        for s in library.sequences
    )  # fmt: skip
    lib = dataclasses.replace(library, sequences=seqs)
    out = tmp_path / "lib"
    save_library(lib, out)
    back = load_library(out)
    assert _fingerprint(back) == _fingerprint(lib)
    got = {s.sequence_id: s for s in back.sequences}
    assert [t.origin for t in got[q.sequence_id].trials[-3:]] == ["executed"] * 3
    assert got[dropped.sequence_id].reason == "spread 0.3 m > 0.2 m"
    assert not got[dropped.sequence_id].kept


def _edit_signed(out: Path, table: str, column: str, edit: Callable[[list[object]], None]) -> None:
    """Change one column of a store's table in place and re-sign the store."""
    t = pq.read_table(out / table)
    values = t.column(column).to_pylist()
    edit(values)
    t = t.set_column(t.schema.get_field_index(column), column, pa.array(values, t[column].type))
    pq.write_table(t, out / table)
    restamped(out, lambda _: None)


@pytest.mark.parametrize(
    "column", ["robot_x", "object_y", "robot_in_object_theta", "object_in_start_x", "cmd_omega"]
)
def test_a_signed_trials_dataset_with_a_nan_is_refused_naming_the_column(
    tmp_path: Path, column: str
) -> None:
    """Each pose and command column is checked: the whole line names the table, the
    column and the command that rebuilds the dataset."""
    from pushlog.io.store.trials import TrialsError

    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)

    def nan_at_3(values: list[object]) -> None:
        values[3] = float("nan")

    _edit_signed(out, "frames.parquet", column, nan_at_3)
    with pytest.raises(TrialsError) as err:
        load_trials(out)
    assert str(err.value) == (
        f"{out / 'frames.parquet'}: column {column} holds NaN or inf; "
        f"re-run `pushlog ingest ... --out {out}`"
    )


def test_a_trials_dataset_whose_tables_disagree_is_refused_with_its_fix(tmp_path: Path) -> None:
    """A trials table that says the second trial has one frame more than frames.parquet
    holds (signed anew): one line with the trial, both counts and the fix."""
    from pushlog.io.store.trials import TrialsError

    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)
    status = pq.read_table(out / "trials.parquet").column("status").to_pylist()
    second = [k for k, s in enumerate(status) if s == "kept"][1]  # its frames follow another's
    had = int(pq.read_table(out / "trials.parquet").column("frames").to_pylist()[second])

    def one_more(values: list[object]) -> None:
        values[second] = had + 1

    _edit_signed(out, "trials.parquet", "frames", one_more)
    with pytest.raises(TrialsError) as err:
        load_trials(out)
    assert str(err.value) == (
        f"{out}: trial 1 has {had} frames, the trials table says {had + 1}; "
        f"re-run `pushlog ingest ... --out {out}`"
    )


def test_the_trials_frames_table_has_the_documented_column_types(tmp_path: Path) -> None:
    """docs/formats.md's data dictionary: indices int32, times int64 ns, poses and
    commands double, the log name dictionary-encoded; the manifest declares the same."""
    out = tmp_path / "trials"
    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    for data in (ds, dataclasses.replace(ds, trials=[], configurations=[])):
        save_trials(data, out)
        schema = pq.read_schema(out / "frames.parquet")
        types = {f.name: str(f.type) for f in schema}
        for name in ("trial", "log_trial", "configuration", "frame"):
            assert types[name] == "int32", name
        assert types["t_ns"] == types["t_rel_ns"] == "int64"
        for name in [n for n in types if n.endswith(("_x", "_y", "_theta")) or "cmd_" in n]:
            assert types[name] == "double", name
        assert types["log"] == "dictionary<values=string, indices=int32, ordered=0>"
        declared = json.loads((out / MANIFEST).read_text())["features"]["frames.parquet"]
        assert {k: v["dtype"] for k, v in declared.items()} == types
        shutil.rmtree(out)


def test_the_trials_counts_on_a_hand_built_dataset() -> None:
    """What `pushlog ingest` reports and its manifest stores: kept, dropped by reason (an
    aborted trial's detail after the colon is not a reason of its own), configurations, and
    executed pushes per library, attributed to a sequence (id 0 included) or not."""
    from pushlog.io.store.trials import counts
    from pushlog.types.library import EXECUTED
    from pushlog.types.trials import DroppedTrial

    ds = ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams())
    t0 = ds.trials[0]
    trials = [
        dataclasses.replace(t0, origin=EXECUTED, library="L1", sequence_id=0),
        dataclasses.replace(t0, origin=EXECUTED, library="L1", sequence_id=5),
        dataclasses.replace(t0, origin=EXECUTED, library="L1", sequence_id=-1),
        dataclasses.replace(t0, origin=EXECUTED, library="L2", sequence_id=-1),
        t0,
    ]
    dropped = [
        DroppedTrial("a", 1, 0, "trial aborted: lost the object", 0, 1),
        DroppedTrial("a", 2, 0, "trial aborted: robot stuck", 0, 1),
        DroppedTrial("a", 3, 0, "too short", 0, 1),
    ]
    ds = dataclasses.replace(ds, trials=trials, configurations=[3, 3, 4, 5, 3], dropped=dropped)
    assert counts(ds) == {
        "kept": 5,
        "dropped": 3,
        "dropped_by_reason": {"too short": 1, "trial aborted": 2},
        "configurations": 3,
        "executed": {
            "L1": {"attributed": 2, "off_sequence": 1},
            "L2": {"attributed": 0, "off_sequence": 1},
        },
    }


@pytest.mark.parametrize(
    ("key", "value", "ok"),
    [
        ("keyframe_every", 1, True),
        ("keyframe_every", 1_000_000, True),
        ("keyframe_every", 0, False),
        ("batch_size", 1_000_001, False),
        ("batch_size", True, False),
        ("batch_size", 2.0, False),
    ],
)
def test_a_signed_trials_manifest_with_a_bad_object_setting_is_refused(
    tmp_path: Path, key: str, value: object, ok: bool
) -> None:
    """keyframe_every and batch_size: integers from 1 to 1 000 000 (a bool is not one)."""
    from pushlog.io.store.trials import TrialsError

    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)

    def edit(doc: dict[str, object]) -> None:
        doc["object"][key] = value  # type: ignore[index]

    restamped(out, edit)
    if ok:
        assert getattr(load_trials(out).obj, key) == value
        return
    with pytest.raises(TrialsError) as err:
        load_trials(out)
    assert str(err.value) == (
        f"{out}: {key} {value!r} is not an integer from 1 to 1000000; "
        f"re-run `pushlog ingest ... --out {out}`"
    )


def test_trials_origin_columns_of_an_older_dataset_and_a_bad_origin(tmp_path: Path) -> None:
    """A dataset written before executions were attributed (sequence_id, library and origin
    null) reads as recordings; an origin that is neither recorded nor executed is damage."""
    from pushlog.io.store.trials import TrialsError

    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)
    for column in ("sequence_id", "library", "origin"):

        def nulls(values: list[object]) -> None:
            values[:] = [None] * len(values)

        _edit_signed(out, "trials.parquet", column, nulls)
    back = load_trials(out)
    assert {(t.origin, t.sequence_id, t.library) for t in back.trials} == {("recorded", -1, "")}

    def bogus(values: list[object]) -> None:
        values[0] = "borrowed"

    _edit_signed(out, "trials.parquet", "origin", bogus)
    with pytest.raises(TrialsError) as err:
        load_trials(out)
    assert "origin is 'borrowed', not 'recorded' or 'executed'" in str(err.value)


@pytest.mark.parametrize("damage", ["edited", "not parquet", "a damaged data page"])
def test_a_trials_table_s_refusal_names_the_file_and_the_fix(tmp_path: Path, damage: str) -> None:
    """Through read_table (the trials store): an edited table fails its checksum; bytes
    that are no Parquet (signed again), or a data page damaged behind an intact footer,
    are a damaged table; each message names the file and the command that rebuilds it."""
    from pushlog.io.store.trials import FRAMES, TrialsError

    out = tmp_path / "trials"
    save_trials(ingest([SAMPLES / "chair_pushes.mcap"], TopicMap(), IngestParams()), out)
    table = out / FRAMES
    data = bytearray(table.read_bytes())
    if damage == "edited":
        data[len(data) // 2] ^= 0xFF
        table.write_bytes(bytes(data))
        expected = "fails its checksum (damaged or edited)"
    else:
        if damage == "not parquet":
            data = bytearray(b"not a parquet table")
        else:  # the first page's bytes after the 4-byte magic: the footer still reads
            for k in range(8, min(len(data) // 3, 4000)):
                data[k] ^= 0x5A
        table.write_bytes(bytes(data))
        restamped(out)
        expected = "damaged Parquet table"
    with pytest.raises(TrialsError) as err:
        load_trials(out)
    message = str(err.value)
    assert message.startswith(f"{table}: {expected}"), message
    assert message.endswith(f"re-run `pushlog ingest ... --out {out}`"), message
