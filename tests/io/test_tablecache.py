"""The decoded-table cache (pushlog.io.tablecache) under the library store: a library read
from it is the library pyarrow reads, it is keyed by the tables' bytes, what it holds is
checked like a table, and a cache that is damaged, foreign or unwritable changes nothing."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from pushlog.errors import PushlogError
from pushlog.io import tablecache
from pushlog.io.store import library as store
from pushlog.io.store.library import LibraryError, load_library, save_library
from pushlog.types.library import Library
from tests.io.stores import restamped


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    where = tmp_path / "cache"
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(where))
    return where / "tables"


def _same(a: Library, b: Library) -> None:
    """Every value a planner or a report reads, compared exactly (NaN equal to NaN)."""
    assert store.describe(a) == store.describe(b)
    assert a.sources == b.sources
    assert len(a.sequences) == len(b.sequences)
    for x, y in zip(a.sequences, b.sequences, strict=True):
        assert (x.sequence_id, x.kept, x.reason, x.batch) == (
            y.sequence_id,
            y.kept,
            y.reason,
            y.batch,
        )
        assert (x.source_log, x.source_configuration, x.source_trial) == (
            y.source_log, y.source_configuration, y.source_trial)  # fmt: skip
        assert x.stats.n == y.stats.n
        for u, v in ((x.stats.mean, y.stats.mean), (x.stats.m2, y.stats.m2)):
            assert np.array_equal(u, v, equal_nan=True)
        for field in ("t_ns", "object_in_start", "robot_in_object", "command", "keyframes"):
            u, v = getattr(x.sequence, field), getattr(y.sequence, field)
            assert u.dtype == v.dtype and np.array_equal(u, v, equal_nan=True), field
        assert x.trials == y.trials


def test_a_library_read_back_from_the_cache_is_the_one_pyarrow_reads(
    library: Library, tmp_path: Path, cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Three tables cached by the first read, as pyarrow decoded them; the second read takes
    them from there, in a process that never imports pyarrow, and gives the same library."""
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", "")
    from_parquet = load_library(lib_dir)
    assert not cache.exists()  # the cache off: nothing written
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(cache.parent))
    first = load_library(lib_dir)
    files = sorted(p.name for p in cache.iterdir())
    digests = json.loads((lib_dir / "manifest.json").read_text())["files"]
    assert files == sorted(
        f"{digests[name]}-{orient}.json"
        for name, orient in ((store.SEQUENCES, "rows"), (store.FRAMES, "columns"),
                             (store.TRIALS, "rows"))
    )  # fmt: skip
    frames = json.loads((cache / f"{digests[store.FRAMES]}-columns.json").read_text())["table"]
    assert frames == pq.read_table(lib_dir / store.FRAMES).to_pydict()
    _same(first, from_parquet)
    code = (
        "import sys, pickle\nfrom pathlib import Path\n"
        "from pushlog.io.store.library import load_library\n"
        f"lib = load_library(Path({str(lib_dir)!r}))\n"
        "sys.stdout.buffer.write(pickle.dumps(('pyarrow' in sys.modules, lib)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True)
    imported, again = __import__("pickle").loads(out.stdout)
    assert imported is False
    _same(again, from_parquet)


def test_the_cache_is_keyed_by_the_bytes_and_checked_like_a_table(
    library: Library, tmp_path: Path, cache: Path
) -> None:
    """An edited table (its manifest signed again) is another key, read from Parquet; a
    cached table with a value the store refuses is refused as the table would be."""
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    load_library(lib_dir)
    table = pq.read_table(lib_dir / store.SEQUENCES)
    means = table.column("mean_x").to_pylist()
    edited = table.set_column(
        table.schema.get_field_index("mean_x"), "mean_x", [[m + 1.0 for m in means]]
    )
    pq.write_table(edited, lib_dir / store.SEQUENCES)
    restamped(lib_dir)
    shifted = load_library(lib_dir)
    assert [s.stats.mean[0] for s in shifted.sequences] == [m + 1.0 for m in means]
    assert len(list(cache.iterdir())) == 4  # the edited table under its own digest
    digest = json.loads((lib_dir / "manifest.json").read_text())["files"][store.SEQUENCES]
    held = cache / f"{digest}-rows.json"
    doc = json.loads(held.read_text())
    doc["table"][0]["mean_x"] = float("nan")
    held.write_text(json.dumps(doc))
    with pytest.raises(LibraryError, match=str(lib_dir)):
        load_library(lib_dir)


@pytest.mark.parametrize(
    "damage",
    [
        "not json {",
        "another table's rows",
        "another pushlog version",
        "rows that are not rows",
        "a table larger than the cache reads",
    ],
)
def test_a_damaged_or_foreign_cache_is_read_past(
    library: Library, tmp_path: Path, cache: Path, monkeypatch: pytest.MonkeyPatch, damage: str
) -> None:
    """Whatever is in a cache file that does not hold this table, the library is read from
    its Parquet table, the same library, and the cache file is written again."""
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", "")
    truth = load_library(lib_dir)
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(cache.parent))
    load_library(lib_dir)
    digests = json.loads((lib_dir / "manifest.json").read_text())["files"]
    held = cache / f"{digests[store.SEQUENCES]}-rows.json"
    other = json.loads((cache / f"{digests[store.TRIALS]}-rows.json").read_text())
    good = held.read_text()
    doc = json.loads(good)
    if damage == "not json {":
        held.write_text(damage)
    elif damage == "another table's rows":  # the trials' rows under the sequences' name
        held.write_text(json.dumps(other))
    elif damage == "another pushlog version":  # kept by another release, then read by this
        import pushlog

        version = pushlog.__version__
        monkeypatch.setattr(pushlog, "__version__", "0.0.1")
        held.unlink()
        load_library(lib_dir)
        made = json.loads(held.read_text())
        monkeypatch.setattr(pushlog, "__version__", version)
        made["table"] = made["table"][:1]  # what that release would have read
        held.write_text(json.dumps(made))
    elif damage == "rows that are not rows":
        doc["table"] = [list(row.values()) for row in doc["table"]]
        held.write_text(json.dumps(doc))
    else:
        doc["table"] = doc["table"][:1]  # would be read wrong, if it were read
        held.write_text(json.dumps(doc))
        monkeypatch.setattr(tablecache, "MAX_BYTES", len(held.read_bytes()) - 1)
    _same(load_library(lib_dir), truth)
    if damage != "a table larger than the cache reads":
        assert held.read_text() == good


def test_an_unwritable_cache_or_an_unkeepable_table_is_only_slower(
    library: Library, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A file where the cache directory would be: the library is read, nothing is left; a
    table JSON cannot hold is not kept; the oldest files beyond MAX_FILES are removed."""
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    blocked = tmp_path / "blocked"
    blocked.write_text("a file, not a directory")
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(blocked))
    assert len(load_library(lib_dir).sequences) == len(library.sequences)
    assert blocked.read_text() == "a file, not a directory"

    where = tmp_path / "cache"
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(where))
    tablecache.save("0" * 64, "rows", tablecache.Table([{"data": b"bytes"}], 1, 5))
    assert not (where / "tables").exists() or not list((where / "tables").iterdir())
    monkeypatch.setattr(tablecache, "MAX_FILES", 2)
    for k in range(4):
        tablecache.save(str(k) * 64, "rows", tablecache.Table([{"k": k}], 1, 8))
        os.utime(where / "tables" / f"{str(k) * 64}-rows.json", ns=(k, k))  # oldest first
    assert sorted(p.name[:1] for p in (where / "tables").iterdir()) == ["2", "3"]
    assert tablecache.load("3" * 64, "rows") == tablecache.Table([{"k": 3}], 1, 8)
    assert tablecache.load("3" * 64, "columns") is None
    assert not list((where / "tables").glob(".table-*"))  # no temporary file left


def test_the_cache_directory_follows_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", "/x/own")
    assert tablecache.cache_dir() == Path("/x/own/tables")
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", "")
    assert tablecache.cache_dir() is None
    monkeypatch.delenv("PUSHLOG_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", "/x/xdg")
    assert tablecache.cache_dir() == Path("/x/xdg/pushlog/tables")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", "/x/home")
    assert tablecache.cache_dir() == Path("/x/home/.cache/pushlog/tables")


@pytest.mark.parametrize(
    ("limit", "message"),
    [
        ("PUSHLOG_MAX_TABLE_ROWS", r"the table's rows is \d+, more than the limit"),
        ("PUSHLOG_MAX_TABLE_BYTES", r"the table decoded is \d+, more than the limit"),
    ],
)
def test_a_cached_table_meets_the_limits_of_now(
    library: Library,
    tmp_path: Path,
    cache: Path,
    monkeypatch: pytest.MonkeyPatch,
    limit: str,
    message: str,
) -> None:
    """The footer's row count and decoded size are kept with the rows: a limit lowered
    since the table was cached refuses it as it would refuse the Parquet table."""
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    load_library(lib_dir)
    assert len(list(cache.iterdir())) == 3
    monkeypatch.setenv(limit, "10")
    where = re.escape(str(lib_dir)) + r"/(frames|sequences)\.parquet: "
    with pytest.raises(PushlogError, match=where + message):
        load_library(lib_dir)
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", "")  # and as read from Parquet
    with pytest.raises(PushlogError, match=where + message):
        load_library(lib_dir)
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(cache.parent))
    monkeypatch.delenv(limit)
    assert len(load_library(lib_dir).sequences) == len(library.sequences)


def test_the_cache_s_size_cap_and_its_fields_at_their_edges(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A table of exactly MAX_BYTES is kept and read back, one byte more is neither; sizes
    that are not integers, or columns under a rows name, are not a cached table; the
    temporary is written next to the files, not in the system's temporary directory."""
    import tempfile

    where = tmp_path / "cache"
    monkeypatch.setenv("PUSHLOG_CACHE_DIR", str(where))
    kept = tablecache.Table([{"k": 1.5}], 1, 8)
    tablecache.save("a" * 64, "rows", kept)
    size = (where / "tables" / f"{'a' * 64}-rows.json").stat().st_size
    monkeypatch.setattr(tablecache, "MAX_BYTES", size)
    tablecache.save("b" * 64, "rows", kept)  # the same length: exactly the cap
    assert tablecache.load("b" * 64, "rows") == kept
    monkeypatch.setattr(tablecache, "MAX_BYTES", size - 1)
    assert tablecache.load("b" * 64, "rows") is None
    tablecache.save("c" * 64, "rows", kept)
    assert not (where / "tables" / f"{'c' * 64}-rows.json").exists()
    monkeypatch.setattr(tablecache, "MAX_BYTES", 64 << 20)

    held = where / "tables" / f"{'b' * 64}-rows.json"
    doc = json.loads(held.read_text())
    for field, value in (("rows", "1"), ("decoded_bytes", 8.0), ("rows", None)):
        held.write_text(json.dumps({**doc, field: value}))
        assert tablecache.load("b" * 64, "rows") is None, (field, value)
    held.write_text(json.dumps({**doc, "table": {"k": [1.5]}}))  # columns, not rows
    assert tablecache.load("b" * 64, "rows") is None
    held.write_text(json.dumps(doc))
    assert tablecache.load("b" * 64, "rows") == kept

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "no such directory"))
    tablecache.save("d" * 64, "columns", tablecache.Table({"k": [1]}, 1, 8))
    assert tablecache.load("d" * 64, "columns") == tablecache.Table({"k": [1]}, 1, 8)
