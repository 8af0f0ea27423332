"""Decoded store tables, cached by the sha256 of their Parquet bytes.

``pushlog plan`` reads a library of three small Parquet tables; importing pyarrow to decode
them was about 45 ms of the command's 0.45 s. A table's rows, as pyarrow decodes them, are
a function of its bytes, and a store's manifest gives those bytes' sha256 (checked before
anything is decoded): the rows are kept under that digest, as JSON, and a later read of the
same bytes takes them from here, without pyarrow. JSON keeps exactly what the tables hold
(None, bools, ints, floats to the last bit, NaN, strings); a table with anything else is
not cached. Whatever the rows come from, the store's reader checks every value the same way.

The cache is a directory of the user's (``$PUSHLOG_CACHE_DIR``, else
``$XDG_CACHE_HOME/pushlog``, else ``~/.cache/pushlog``; ``PUSHLOG_CACHE_DIR=`` empty turns
it off), at most :data:`MAX_FILES` tables, written atomically. A cache that cannot be read
or written is only a slower command: nothing in it is needed and nothing is trusted that
does not name the digest asked for. Written by hand: no library we use keeps decoded
Parquet (pyarrow has no cache; joblib's would pickle, and a pickle read from a shared
directory runs code).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import pushlog

MAX_FILES: Final = 256  # a library is three tables; the oldest beyond this are removed
MAX_BYTES: Final = 64 << 20  # a cached table larger than this is not read (nor written)
Orient = Literal["rows", "columns"]  # pyarrow's to_pylist() or to_pydict()


@dataclass(frozen=True, slots=True)
class Table:
    """A decoded table and the two sizes a store's limits are checked on."""

    table: Any  # a list of rows (dicts) or a dict of columns (lists), as pyarrow gives them
    rows: int  # the Parquet footer's row count
    decoded_bytes: int  # what the footer says the table takes decoded


def cache_dir() -> Path | None:
    """Return the cache's directory, or None where ``PUSHLOG_CACHE_DIR`` is set empty."""
    own = os.environ.get("PUSHLOG_CACHE_DIR")
    if own is not None:
        return Path(own) / "tables" if own else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pushlog" / "tables"


def _file(where: Path, sha256: str, orient: Orient) -> Path:
    return where / f"{sha256}-{orient}.json"


def _stamp(sha256: str, orient: Orient) -> dict[str, str]:
    # the pushlog version too: another release may decode (or check) its tables otherwise
    return {"sha256": sha256, "orient": orient, "pushlog": pushlog.__version__}


def load(sha256: str, orient: Orient) -> Table | None:
    """Return the decoded table of the bytes with this ``sha256``, or None if not cached."""
    where = cache_dir()
    if where is None:
        return None
    path = _file(where, sha256, orient)
    try:
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
        doc = json.loads(data) if len(data) <= MAX_BYTES else None
    except (OSError, ValueError):  # missing, unreadable, not JSON: read the table instead
        return None
    if not isinstance(doc, dict) or doc.get("made_for") != _stamp(sha256, orient):
        return None
    table, rows, size = doc.get("table"), doc.get("rows"), doc.get("decoded_bytes")
    if not (type(rows) is int and type(size) is int):
        return None
    if orient == "rows" and isinstance(table, list) and all(isinstance(r, dict) for r in table):
        return Table(table, rows, size)
    columns = isinstance(table, dict) and all(isinstance(c, list) for c in table.values())
    if orient == "columns" and columns:
        return Table(table, rows, size)
    return None


def save(sha256: str, orient: Orient, kept: Table) -> None:
    """Keep the table decoded from the bytes with this ``sha256``, if it can be kept."""
    where = cache_dir()
    if where is None:
        return
    doc = {"made_for": _stamp(sha256, orient), "table": kept.table, "rows": kept.rows}
    doc["decoded_bytes"] = kept.decoded_bytes
    try:
        text = json.dumps(doc)
    except (TypeError, ValueError):  # bytes, dates, nested types: not JSON, not cached
        return
    if len(text) > MAX_BYTES:
        return
    tmp: Path | None = None
    try:
        where.mkdir(parents=True, exist_ok=True)
        # the temporary next to the files: the rename below stays on one filesystem
        fd, name = tempfile.mkstemp(dir=where, prefix=".table-", suffix=".tmp")
        tmp = Path(name)
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(text)
        tmp.replace(_file(where, sha256, orient))
    except OSError:  # read-only, full disk, a file in the way: no cache this time
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        return
    _prune(where)


def _prune(where: Path) -> None:
    """Remove the least recently written tables beyond :data:`MAX_FILES`.

    Another pushlog may prune at the same time: a file gone meanwhile is passed over.
    """
    files = []
    for path in where.glob("*.json"):
        try:
            files.append((path.stat().st_mtime_ns, path))
        except OSError:
            continue
    for _, path in sorted(files, reverse=True)[MAX_FILES:]:
        with contextlib.suppress(OSError):
            path.unlink(missing_ok=True)
