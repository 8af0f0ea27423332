"""The library store's checks, value by value: each refusal's whole message (the file, the
value and the fix), each bound at its edge, and the types a loaded library holds."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pushlog.io.store import MANIFEST, write_manifest
from pushlog.io.store import library as store
from pushlog.io.store.library import LibraryError, load_library, require_kept, save_library
from pushlog.types.library import Library
from tests.io.stores import restamped


def _saved(library: Library, tmp_path: Path) -> Path:
    out = tmp_path / "lib"
    save_library(library, out)
    return out


def _set_column(out: Path, table: str, column: str, values: list[object], typ: pa.DataType) -> None:
    t = pq.read_table(out / table)
    t = t.set_column(t.schema.get_field_index(column), column, pa.array(values, typ))
    pq.write_table(t, out / table)
    restamped(out)


def _refusal(out: Path) -> str:
    with pytest.raises(LibraryError) as err:
        load_library(out)
    return str(err.value)


def _fix(out: Path) -> str:
    return f"rebuild it with `pushlog build-library TRIALS --out {out} --force`"


@pytest.mark.parametrize(
    ("table", "column", "value", "says"),
    [
        ("trials.parquet", "used", "no", "used is 'no', not true or false"),
        ("sequences.parquet", "kept", "yes", "kept is 'yes', not true or false"),
        ("trials.parquet", "origin", "simulated", "origin is 'simulated', not 'recorded' or 'executed'"),
    ],
)  # fmt: skip
def test_a_flag_or_origin_of_another_type_is_named_with_its_value(
    library: Library, tmp_path: Path, table: str, column: str, value: str, says: str
) -> None:
    """A boolean column written as text ("no" would read as true) and an origin that is
    neither: the whole message, the column and the value in it."""
    out = _saved(library, tmp_path)
    rows = pq.read_table(out / table).num_rows
    _set_column(out, table, column, [value] * rows, pa.string())
    assert _refusal(out) == f"{out}: damaged library (TypeError: {says}); {_fix(out)}"


def test_a_library_without_origins_holds_recordings(library: Library, tmp_path: Path) -> None:
    """Libraries written before executions were merged have no origin column: recorded."""
    out = _saved(library, tmp_path)
    t = pq.read_table(out / "trials.parquet")
    pq.write_table(t.drop_columns(["origin"]), out / "trials.parquet")
    restamped(out)
    lib = load_library(out)
    assert {o.origin for s in lib.sequences for o in s.trials} == {"recorded"}


@pytest.mark.parametrize("part", ["object", "robot"])
def test_a_bad_footprint_names_whose_it_is(library: Library, tmp_path: Path, part: str) -> None:
    out = _saved(library, tmp_path)
    restamped(out, lambda d: d[part].update(footprint=[[0, 0], [1, 0]]))  # type: ignore[attr-defined]
    assert _refusal(out) == (
        f"{out}: damaged library (DataError: the {part}: footprint must be 3 to 1000 [x, y] "
        f"points, got shape (2, 2)); {_fix(out)}"
    )


def test_an_object_name_of_the_wrong_type_is_said_whole(library: Library, tmp_path: Path) -> None:
    out = _saved(library, tmp_path)
    restamped(out, lambda d: d["object"].update(name=["chair"]))  # type: ignore[attr-defined]
    assert _refusal(out) == (
        f"{out}: damaged library (TypeError: object name or sources of the wrong type); {_fix(out)}"
    )


def test_a_nan_frame_names_the_file_the_column_and_the_fix(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    values = pq.read_table(out / "frames.parquet").column("cmd_vx").to_pylist()
    values[3] = float("nan")
    _set_column(out, "frames.parquet", "cmd_vx", values, pa.float64())
    message = _refusal(out)
    assert message.startswith(f"{out / 'frames.parquet'}: column cmd_vx")
    assert message.endswith(_fix(out))


@pytest.mark.parametrize(
    ("value", "ok"), [(0, False), (1, True), (1_000_000, True), (1_000_001, False)]
)
def test_a_manifest_count_is_an_integer_from_one_to_a_million(
    library: Library, tmp_path: Path, value: int, ok: bool
) -> None:
    out = _saved(library, tmp_path)
    restamped(out, lambda d: d.update(keyframe_every=value))
    if ok:
        assert load_library(out).keyframe_every == value
    else:
        assert _refusal(out) == (
            f"{out}: damaged library (ValueError: keyframe_every {value} is not an integer "
            f"from 1 to 1000000); {_fix(out)}"
        )


def _with_m2(library: Library, tmp_path: Path, m2: np.ndarray, n: int) -> Path:
    """The library with its first sequence's count and m2 replaced in the table."""
    out = _saved(library, tmp_path)
    t = pq.read_table(out / "sequences.parquet")
    names = [f"m2_{a}{b}" for a in "xyt" for b in "xyt"]
    assert all(c in t.column_names for c in names), t.column_names
    for c, v in zip(names, m2.ravel(), strict=True):
        col = t.column(c).to_pylist()
        col[0] = float(v)
        t = t.set_column(t.schema.get_field_index(c), c, pa.array(col, pa.float64()))
    col = t.column("n").to_pylist()
    col[0] = n
    t = t.set_column(t.schema.get_field_index("n"), "n", pa.array(col, t["n"].type))
    pq.write_table(t, out / "sequences.parquet")
    restamped(out)
    return out


def test_m2_is_checked_to_a_relative_billionth(library: Library, tmp_path: Path) -> None:
    """A count of 1 (m2 zero) loads; asymmetry and a negative eigenvalue of exactly the
    tolerance load, a little more is refused; the tolerance is 1e-9 × max(1, |m2|max)."""
    small = np.diag([1e-4, 1e-4, 1e-4])
    big = np.diag([4.0, 4.0, 4.0])
    cases = [  # (m2, n, loads)
        (np.zeros((3, 3)), 1, True),
        (small + np.array([[0, 1e-9, 0], [0, 0, 0], [0, 0, 0]]), 8, True),
        (small + np.array([[0, 1.5e-9, 0], [0, 0, 0], [0, 0, 0]]), 8, False),
        (big + np.array([[0, 3.9e-9, 0], [0, 0, 0], [0, 0, 0]]), 8, True),
        (big + np.array([[0, 4.4e-9, 0], [0, 0, 0], [0, 0, 0]]), 8, False),
        (np.diag([-1e-9, 1.0, 1.0]), 8, True),
        (np.diag([-1.5e-9, 1.0, 1.0]), 8, False),
        (np.eye(3) * 1e-4, 0, False),
    ]
    for k, (m2, n, loads) in enumerate(cases):
        out = _with_m2(library, tmp_path / str(k), m2, n)
        if loads:
            got = load_library(out).sequences[0]
            assert got.stats.n == n and np.array_equal(got.stats.m2, m2), k
        else:
            first = pq.read_table(out / "sequences.parquet").column("sequence_id")[0].as_py()
            assert _refusal(out) == (
                f"{out}: sequence {first} has a count of {n} or an m2 that is not positive "
                f"semi-definite; {_fix(out)}"
            ), k


def test_a_loaded_library_holds_the_types_it_was_saved_with(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    lib = load_library(out)
    for s in lib.sequences:
        assert s.sequence.t_ns.dtype == np.int64
        assert s.sequence.keyframes.dtype == np.int64
        assert s.sequence.object_in_start.dtype == np.float64
    assert [s.sequence.t_ns.tolist() for s in lib.sequences] == [
        s.sequence.t_ns.tolist() for s in library.sequences
    ]


def test_empty_and_unreliable_libraries_are_said_whole(library: Library) -> None:
    with pytest.raises(LibraryError) as err:
        require_kept(dataclasses.replace(library, sequences=()), "libs/x")
    assert str(err.value) == (
        "libs/x: the library is empty; build it from trials with `pushlog build-library`"
    )
    dropped = tuple(dataclasses.replace(s, kept=False) for s in library.sequences)
    with pytest.raises(LibraryError) as err:
        require_kept(dataclasses.replace(library, sequences=dropped), "libs/x")
    assert str(err.value) == (
        "libs/x: none of the library's 10 sequences passed the reliability filter; record "
        "more trials or rebuild with larger --max-std-xy/--max-std-theta"
    )


def test_a_library_replaced_on_every_read_is_said_so(
    library: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A writer that replaces the library during each of the reads (its content hash
    differs before and after each): the read is tried SNAPSHOT_TRIES times, then refused
    with what is going on and what to do."""
    out = _saved(library, tmp_path)
    hashes = iter(range(1000))
    reads: list[Path] = []
    real_load = store.load_library

    def counting_load(path: Path) -> Library:
        reads.append(path)
        return real_load(path)

    monkeypatch.setattr(store, "content_hash", lambda _: str(next(hashes)))
    monkeypatch.setattr(store, "load_library", counting_load)
    with pytest.raises(LibraryError) as err:
        store.load_library_snapshot(out)
    assert len(reads) == store.SNAPSHOT_TRIES == 5
    assert str(err.value) == (
        f"{out}: the library changed on each of 5 reads (another pushlog is replacing it "
        "again and again); wait for that writer to finish and run this again"
    )


@pytest.mark.parametrize("name", ["sequences.parquet", "frames.parquet", "trials.parquet"])
def test_an_edited_table_fails_its_checksum_and_says_how_to_rebuild(
    library: Library, tmp_path: Path, name: str
) -> None:
    out = _saved(library, tmp_path)
    with (out / name).open("ab") as f:
        f.write(b"\0")
    assert _refusal(out) == (f"{out / name}: fails its checksum (damaged or edited); {_fix(out)}")


def test_an_edited_manifest_fails_its_checksum_and_says_how_to_rebuild(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    doc = json.loads((out / MANIFEST).read_text())
    doc["batch_size"] = doc["batch_size"] + 1
    (out / MANIFEST).write_text(json.dumps(doc))
    assert _refusal(out) == (
        f"{out}: {MANIFEST} fails its checksum (damaged or edited); {_fix(out)}"
    )


def test_a_sequence_whose_frames_do_not_add_up_is_named(library: Library, tmp_path: Path) -> None:
    out = _saved(library, tmp_path)
    t = pq.read_table(out / "sequences.parquet")
    frames = [int(v) for v in t.column("frames").to_pylist()]
    first = t.column("sequence_id")[0].as_py()
    _set_column(out, "sequences.parquet", "frames", [frames[0] + 1, *frames[1:]], t["frames"].type)
    assert _refusal(out) == (
        f"{out}: sequence {first} has {frames[0]} frames, sequences.parquet says "
        f"{frames[0] + 1}; {_fix(out)}"
    )


def test_a_sequence_with_no_trial_rows_loads_with_none(library: Library, tmp_path: Path) -> None:
    """The trials table need not hold a row for every sequence (an old library)."""
    out = _saved(library, tmp_path)
    first = library.sequences[0].sequence_id
    t = pq.read_table(out / "trials.parquet")
    keep = [k for k, s in enumerate(t.column("sequence_id").to_pylist()) if s != first]
    pq.write_table(t.take(keep), out / "trials.parquet")
    restamped(out)
    lib = load_library(out)
    assert lib.sequences[0].trials == ()
    assert [len(s.trials) for s in lib.sequences[1:]] == [
        len(s.trials) for s in library.sequences[1:]
    ]


# ---- the store helpers every store reads through (pushlog.io.store) ----


def test_a_signed_file_that_is_no_parquet_says_so_with_arrows_reason(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    (out / "frames.parquet").write_bytes(b"not parquet at all")
    restamped(out)
    message = _refusal(out)
    head = f"{out / 'frames.parquet'}: damaged Parquet table (ArrowInvalid: "
    assert message.startswith(head), message
    assert message.endswith(f"); {_fix(out)}")


def test_a_table_too_large_decoded_names_the_file_and_the_limit(
    library: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from pushlog.errors import ConfigError

    out = _saved(library, tmp_path)
    monkeypatch.setenv("PUSHLOG_MAX_TABLE_BYTES", "10")
    with pytest.raises(ConfigError) as err:
        load_library(out)
    message = str(err.value)
    assert message.startswith(f"{out / 'sequences.parquet'}: the table decoded is "), message
    assert ", more than the limit of 10 bytes of a store's table, decoded; " in message


def test_first_lines_are_one_line_of_at_most_200_characters() -> None:
    from pushlog.io.store import _first_line

    assert _first_line(ValueError("a\n  b\tc")) == "ValueError: a b c"
    assert _first_line(OSError("x" * 300)) == "OSError: " + "x" * 200


def test_finite_columns_come_back_as_float64_and_a_word_is_named(tmp_path: Path) -> None:
    from pushlog.io.store import check_finite

    got = check_finite(tmp_path, "column n", [1, 2, 3], LibraryError, "the fix")
    assert got.dtype == np.float64 and got.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(LibraryError) as err:
        check_finite(
            tmp_path, "column n", np.array([1, "two"], dtype=object), LibraryError, "the fix"
        )
    assert str(err.value) == (
        f"{tmp_path}: column n holds a non-number (ValueError: could not convert string to "
        "float: 'two'); the fix"
    )
    with pytest.raises(LibraryError, match=r": column n holds NaN or inf; the fix$"):
        check_finite(tmp_path, "column n", [1.0, float("inf")], LibraryError, "the fix")


def _signed(out: Path, edit: Callable[[dict[str, object]], None]) -> None:
    """Edit the manifest as written, ``files`` included, and sign it again by hand."""
    from pushlog.io.store import _canonical, _sha256

    doc = json.loads((out / MANIFEST).read_text())
    edit(doc)
    doc["manifest_sha256"] = _sha256(_canonical(doc))
    (out / MANIFEST).write_text(json.dumps(doc))


def test_no_directory_or_a_file_is_no_library(tmp_path: Path) -> None:
    (tmp_path / "a-file").write_text("x")
    for path, why in ((tmp_path / "nothing", "no such directory"), (tmp_path / "a-file", "a file")):
        assert _refusal(path) == (
            f"{path}: not a library ({why}); pass a directory made by `pushlog build-library`"
        )


def test_a_manifest_of_exactly_the_limit_loads_and_one_byte_more_is_refused(
    library: Library, tmp_path: Path
) -> None:
    """8 MiB of manifest (padded with JSON whitespace, which its signature ignores) is
    read whole; a byte more is refused by its size before it is read."""
    from pushlog.io.store import MAX_MANIFEST_BYTES

    out = _saved(library, tmp_path)
    body = (out / MANIFEST).read_bytes().rstrip()
    assert body.endswith(b"}")

    def padded(size: int) -> bytes:  # the closing brace last: a byte short is no JSON
        return body[:-1] + b" " * (size - len(body)) + b"}"

    (out / MANIFEST).write_bytes(padded(MAX_MANIFEST_BYTES))
    assert len(load_library(out).sequences) == len(library.sequences)
    (out / MANIFEST).write_bytes(padded(MAX_MANIFEST_BYTES + 1))
    assert _refusal(out) == (
        f"{out}: damaged {MANIFEST} ({MAX_MANIFEST_BYTES + 1} bytes, not a pushlog manifest); "
        f"{_fix(out)}"
    )


def test_a_manifest_that_is_no_object_or_lists_no_checksums_is_named(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    good = (out / MANIFEST).read_bytes()
    (out / MANIFEST).write_text("[1, 2]")
    assert _refusal(out) == (
        f"{out}: {MANIFEST} is not a library's (kind None); pass a directory made by "
        "`pushlog build-library`"
    )
    (out / MANIFEST).write_bytes(good)
    _signed(out, lambda d: d.update(files={"frames.parquet": 5}))
    assert _refusal(out) == f"{out}: damaged {MANIFEST} (no file checksums); {_fix(out)}"
    (out / MANIFEST).write_bytes(good)
    _signed(out, lambda d: d["files"].pop("trials.parquet"))  # type: ignore[attr-defined]
    assert _refusal(out) == f"{out}: {MANIFEST} lists no trials.parquet; {_fix(out)}"


def test_a_number_beyond_a_double_is_quoted_to_40_characters(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    text = (out / MANIFEST).read_text()
    huge = "1" + "0" * 400 + ".5"
    (out / MANIFEST).write_text(
        text.replace('"keyframe_every": ', f'"x": {huge}, "keyframe_every": ')
    )
    assert _refusal(out) == (
        f"{out}: damaged {MANIFEST} (ValueError: {huge[:40]} is beyond a double); {_fix(out)}"
    )


def test_a_fifo_in_a_library_is_refused_without_waiting(library: Library, tmp_path: Path) -> None:
    """A FIFO where a file should be (nobody writes it: a read would wait forever)."""
    import os

    from pushlog.errors import ConfigError

    out = _saved(library, tmp_path)
    (out / "trials.parquet").unlink()
    os.mkfifo(out / "trials.parquet")
    assert _refusal(out) == (
        f"{out / 'trials.parquet'}: cannot read (ConfigError: {out / 'trials.parquet'}: "
        f"trials.parquet is a pipe (FIFO), not a file; give the path of a file); {_fix(out)}"
    )
    (out / MANIFEST).unlink()
    os.mkfifo(out / MANIFEST)
    with pytest.raises(ConfigError) as err:
        load_library(out)
    assert str(err.value) == (
        f"{out / MANIFEST}: {MANIFEST} is a pipe (FIFO), not a file; give the path of a file"
    )


def test_a_parquet_table_damaged_past_its_footer_says_so(library: Library, tmp_path: Path) -> None:
    """Its footer reads (rows and size are checked from it), its pages do not decode."""
    out = _saved(library, tmp_path)
    good = (out / "frames.parquet").read_bytes()
    said = []
    for at in range(8, min(len(good) // 2, 4000), 97):
        bad = bytearray(good)
        bad[at : at + 24] = b"\xff" * 24
        (out / "frames.parquet").write_bytes(bytes(bad))
        restamped(out)
        try:
            load_library(out)
        except LibraryError as err:
            said.append(str(err))
    damaged = [m for m in said if ": damaged Parquet table (" in m]
    assert damaged, said[:3]
    for message in damaged:
        assert message.startswith(f"{out / 'frames.parquet'}: damaged Parquet table ("), message
        assert message.endswith(f"); {_fix(out)}") and "NoneType" not in message


def test_a_directory_s_content_hash_is_its_sorted_names_and_bytes(tmp_path: Path) -> None:
    """The oracle: sha256 over each file's path and bytes, in sorted order, by hashlib;
    a renamed file changes it; a FIFO given is refused, not waited on."""
    import hashlib
    import os

    from pushlog.errors import ConfigError
    from pushlog.io.store import content_hash

    d = tmp_path / "d"
    (d / "sub").mkdir(parents=True)
    (d / "a.txt").write_bytes(b"alpha" * 300_000)  # over one read block
    (d / "sub" / "b.bin").write_bytes(b"beta")
    expected = hashlib.sha256(b"a.txt" + b"alpha" * 300_000 + b"sub/b.bin" + b"beta")
    assert content_hash(d) == expected.hexdigest()
    assert content_hash(d / "sub" / "b.bin") == hashlib.sha256(b"beta").hexdigest()
    (d / "a.txt").rename(d / "c.txt")
    assert content_hash(d) != expected.hexdigest()
    os.mkfifo(d / "pipe")
    assert content_hash(d) == content_hash(d)  # only files count in a directory
    with pytest.raises(ConfigError) as err:
        content_hash(d / "pipe")
    assert str(err.value) == (
        f"{d / 'pipe'}: it is a pipe (FIFO), not a file; give the path of a file"
    )


def test_the_sequences_table_reads_in_pandas_as_the_library_s_statistics(
    library: Library, tmp_path: Path
) -> None:
    """What a pandas user sees per sequence: the sample standard deviations (from m2 and
    n, computed here; NaN for a single trial, finite from two), the means, the frame count
    and the duration."""
    from pushlog.types import OutcomeStats

    seqs = list(library.sequences)
    one, two = seqs[0].stats, seqs[1].stats
    seqs[0] = dataclasses.replace(seqs[0], stats=OutcomeStats(1, one.mean, np.zeros((3, 3))))
    m2 = np.diag([0.04, 0.09, 0.01])
    seqs[1] = dataclasses.replace(seqs[1], stats=OutcomeStats(2, two.mean, m2))
    lib = dataclasses.replace(library, sequences=tuple(seqs))
    out = tmp_path / "lib"
    save_library(lib, out)
    table = pq.read_table(out / "sequences.parquet").to_pandas()
    assert table["std_x"].isna().tolist()[0] and table["std_theta"].isna().tolist()[0]
    row = table.iloc[1]
    assert (row["std_x"], row["std_y"], row["std_theta"]) == pytest.approx((0.2, 0.3, 0.1))
    for k, s in enumerate(lib.sequences[2:], start=2):
        r = table.iloc[k]
        expected = np.sqrt(np.diag(s.stats.m2) / (s.stats.n - 1))
        got = [r["std_x"], r["std_y"], r["std_theta"]]
        assert got == pytest.approx(expected.tolist(), rel=1e-12)
        assert [r["mean_x"], r["mean_y"], r["mean_theta"]] == s.stats.mean.tolist()
        assert r["frames"] == len(s.sequence.t_ns)
        assert r["duration_s"] == s.sequence.t_ns[-1] / 1e9
        assert r["outliers"] == s.outliers and r["sequence_id"] == s.sequence_id
    frames = pq.read_table(out / "frames.parquet").to_pandas()
    for s in lib.sequences:
        rows = frames[frames["sequence_id"] == s.sequence_id]
        assert rows["frame"].tolist() == list(range(len(s.sequence.t_ns)))
        assert np.flatnonzero(rows["keyframe"].to_numpy()).tolist() == s.sequence.keyframes.tolist()


def test_the_tables_columns_have_the_types_a_reader_expects(
    library: Library, tmp_path: Path
) -> None:
    """Flags as booleans, ids and frame numbers as integers, times as int64 nanoseconds."""
    out = _saved(library, tmp_path)
    frames = pq.read_schema(out / "frames.parquet")
    assert str(frames.field("keyframe").type) == "bool"
    assert str(frames.field("sequence_id").type) == "int32"
    assert str(frames.field("frame").type) == "int32"
    assert str(frames.field("t_rel_ns").type) == "int64"
    assert str(frames.field("cmd_vx").type) == "double"
    seqs = pq.read_schema(out / "sequences.parquet")
    assert str(seqs.field("kept").type) == "bool"
    assert str(seqs.field("n").type) == "int64"
    assert str(seqs.field("m2_xy").type) == "double"


def test_the_manifest_counts_and_the_tables_are_zstd_compressed(
    library: Library, tmp_path: Path
) -> None:
    out = _saved(library, tmp_path)
    doc = json.loads((out / MANIFEST).read_text())
    assert doc["counts"] == {"sequences": len(library.sequences), "kept": len(library.kept)}
    for name in ("sequences.parquet", "frames.parquet", "trials.parquet"):
        meta = pq.ParquetFile(out / name).metadata
        assert meta.row_group(0).column(0).compression == "ZSTD", name


def test_an_empty_library_is_not_written_and_one_without_trials_keeps_its_columns(
    library: Library, tmp_path: Path
) -> None:
    with pytest.raises(LibraryError) as err:
        save_library(dataclasses.replace(library, sequences=()), tmp_path / "empty")
    assert str(err.value) == (
        f"{tmp_path / 'empty'}: refusing to write an empty library; ingest some trials first"
    )
    assert not (tmp_path / "empty").exists()
    bare = tuple(dataclasses.replace(s, trials=()) for s in library.sequences)
    out = tmp_path / "bare"
    save_library(dataclasses.replace(library, sequences=bare), out)
    schema = pq.read_schema(out / "trials.parquet")
    assert [(f.name, str(f.type)) for f in schema] == [
        ("sequence_id", "int64"), ("log", "string"), ("log_trial", "int64"),
        ("final_x", "double"), ("final_y", "double"), ("final_theta", "double"),
        ("used", "bool"), ("reason", "string"), ("origin", "string"),
    ]  # fmt: skip
    assert all(s.trials == () for s in load_library(out).sequences)


def test_each_column_says_its_unit_and_frame() -> None:
    """The table of units and frames a pandas or pyarrow reader finds on each column."""
    from pushlog.io.store import column_meta

    sq = "S (Welford's sum of squared deviations of x, y, theta)"
    expected = {
        "t_rel_ns": {"unit": "ns"},
        "duration_s": {"unit": "s"},
        "m2_xx": {"unit": "m²", "frame": sq},
        "m2_xy": {"unit": "m²", "frame": sq},
        "m2_yy": {"unit": "m²", "frame": sq},
        "m2_tt": {"unit": "rad²", "frame": sq},
        "m2_xt": {"unit": "m·rad", "frame": sq},
        "m2_ty": {"unit": "m·rad", "frame": sq},
        "mean_theta": {"unit": "rad", "frame": "S (the outcome's mean, the object in its start-rest frame)"},
        "cmd_vy": {"unit": "m/s", "frame": "base_link (the commanded body twist)"},
        "cmd_omega": {"unit": "rad/s", "frame": "base_link (the commanded body twist)"},
        "robot_in_object_x": {"unit": "m", "frame": "object (℘R: the robot in the object's frame)"},
        "final_y": {"unit": "m", "frame": "S (the trial's final rest pose)"},
        "sequence_id": {},
        "kept": {},
        "mean_q": {},
        "cmd_x2": {},
    }  # fmt: skip
    assert {name: column_meta(name) for name in expected} == expected


def test_a_manifest_is_sorted_indented_json_over_the_files_beside_it(tmp_path: Path) -> None:
    """What a reviewer diffs: two-space indented JSON with sorted keys; the files listed
    are the regular files beside it (a subdirectory is no file of the store)."""
    import hashlib

    d = tmp_path / "store"
    (d / "sub").mkdir(parents=True)
    (d / "b.parquet").write_bytes(b"bee")
    (d / "a.parquet").write_bytes(b"ay")
    write_manifest(d, {"kind": "test", "z": 1, "a": {"y": 2, "b": 3}})
    text = (d / MANIFEST).read_text()
    doc = json.loads(text)
    assert text == json.dumps(doc, indent=2, sort_keys=True) + "\n"
    assert doc["files"] == {
        "a.parquet": hashlib.sha256(b"ay").hexdigest(),
        "b.parquet": hashlib.sha256(b"bee").hexdigest(),
    }


def test_a_nan_never_reaches_a_manifest(tmp_path: Path) -> None:
    """JSON has no NaN: a store whose parameters hold one is refused before a byte of its
    manifest is written (pushlog reads NaN in a manifest as damage)."""
    d = tmp_path / "store"
    d.mkdir()
    with pytest.raises(ValueError, match="not JSON compliant"):
        write_manifest(d, {"kind": "test", "params": {"zeta": float("nan")}})
    assert not (d / MANIFEST).exists()
