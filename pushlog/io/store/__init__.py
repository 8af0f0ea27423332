"""pushlog's own stores: the trials dataset, the library and the plan file.

The two directory stores (:mod:`~pushlog.io.store.trials`, :mod:`~pushlog.io.store.library`)
share one layout rule: Parquet tables next to a ``manifest.json`` whose ``kind`` and
``format_version`` are checked by :func:`read_manifest` before anything else is read. The
manifest carries the sha256 of every other file (``files``) and of itself
(``manifest_sha256``, over its canonical JSON without that key); :func:`read_table` verifies a
table's digest before Parquet parses it, so a flipped bit anywhere in a store is an error, not a
changed value. Every store is written atomically (:mod:`pushlog.io.atomic`). A store's identity is
:func:`content_hash` of all its files; a plan file records its library's identity, and
``pushlog execute`` verifies it (:mod:`~pushlog.io.store.plan`). Formats: docs/formats.md.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

import numpy as np
import numpy.typing as npt

from pushlog.errors import PushlogError
from pushlog.io import tablecache
from pushlog.limits import TABLE_BYTES, TABLE_ROWS, open_regular
from pushlog.types import FloatArray

if TYPE_CHECKING:  # imported where a table is written or decoded: see pushlog.io.tablecache
    import pyarrow as pa
    import pyarrow.parquet as pq

MANIFEST: Final = "manifest.json"
SELF_DIGEST: Final = "manifest_sha256"
FILES: Final = "files"
# a manifest lists parameters, sources and checksums (a library's: 10 kB): far below this,
# and small enough that parsing the largest allowed takes a few hundred MB, not gigabytes
MAX_MANIFEST_BYTES: Final = 8 << 20


class StoreError(PushlogError):
    """A store is missing, damaged, of another kind, or of a newer format version."""


def content_hash(path: Path) -> str:
    """Return the sha256 of a file, or of a directory's files (names and bytes, sorted)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode())
        with open_regular(f, "it") as fh:  # /dev/zero would be hashed without end
            while block := fh.read(1 << 20):
                h.update(block)
    return h.hexdigest()


# What a column holds, from its name: unit and frame, written as Parquet field metadata
# (``unit``, ``frame``) and listed in the manifest's ``features``, so that a table read with
# pandas or pyarrow alone says what its numbers are.
_FRAMES = {
    "robot": "map (base_link's pose)",
    "object": "map (the object's pose)",
    "robot_in_object": "object (℘R: the robot in the object's frame)",
    "object_in_start": "S (℘O: the object in its start-rest frame)",
    "mean": "S (the outcome's mean, the object in its start-rest frame)",
    "std": "S",
    "final": "S (the trial's final rest pose)",
    "m2": "S (Welford's sum of squared deviations of x, y, theta)",
    "cmd": "base_link (the commanded body twist)",
}
_UNITS = {"x": "m", "y": "m", "theta": "rad", "vx": "m/s", "vy": "m/s", "omega": "rad/s"}
_M2_UNITS = {"xx": "m²", "yy": "m²", "tt": "rad²"}


def column_meta(name: str) -> dict[str, str]:
    """Return the unit and frame of a store column (empty for ids, flags and text)."""
    if name.endswith("_ns"):
        return {"unit": "ns"}
    if name.endswith("_s"):
        return {"unit": "s"}
    prefix, _, axis = name.rpartition("_")
    if prefix == "m2":
        return {
            "unit": _M2_UNITS.get(axis, "m·rad" if "t" in axis else "m²"),
            "frame": _FRAMES["m2"],
        }
    if prefix in _FRAMES and axis in _UNITS:
        return {"unit": _UNITS[axis], "frame": _FRAMES[prefix]}
    return {}


def described(table: pa.Table) -> pa.Table:
    """Return ``table`` with each column's unit and frame as Parquet field metadata."""
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above

    fields = [
        f.with_metadata({k: v.encode() for k, v in column_meta(f.name).items()})
        if column_meta(f.name)
        else f
        for f in table.schema
    ]
    return pa.Table.from_arrays(table.columns, schema=pa.schema(fields))


def features(tables: dict[str, pa.Table]) -> dict[str, dict[str, Any]]:
    """Return the manifest's ``features``: per table, per column its dtype, unit and frame."""
    return {
        name: {f.name: {"dtype": str(f.type), **column_meta(f.name)} for f in t.schema}
        for name, t in tables.items()
    }


def _canonical(doc: dict[str, Any]) -> bytes:
    body = {k: v for k, v in doc.items() if k != SELF_DIGEST}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def write_manifest(directory: Path, doc: dict[str, Any]) -> None:
    """Write ``doc`` as the store's manifest, with the digests of its files and of itself.

    Every other file in ``directory`` must be written first: their sha256 go into ``files``.
    Keys are sorted, so equal content is equal bytes.
    """
    files = {
        f.name: _sha256(f.read_bytes())
        for f in sorted(directory.iterdir())
        if f.is_file() and f.name != MANIFEST
    }
    full = {**doc, FILES: files}
    full[SELF_DIGEST] = _sha256(_canonical(full))
    (directory / MANIFEST).write_text(json.dumps(full, indent=2, sort_keys=True) + "\n")


@dataclass(frozen=True, slots=True)
class StoreKind:
    """What a directory store's manifest must say, and how its errors name it."""

    kind: str  # the manifest's "kind"
    format_version: int  # the newest format this pushlog reads
    error: type[StoreError]
    what: str  # the store in messages: "library", "trials dataset"
    made_by: str  # the command that makes one


def read_manifest(path: Path, store: StoreKind, fix: str) -> dict[str, Any]:
    """Read and check a store's manifest: present, parseable, of its kind, not newer.

    ``fix`` says what to do about a damaged one.

    Raises:
        StoreError: (as ``store.error``) naming the store, the problem and the way out.
    """
    error, what, made_by = store.error, store.what, store.made_by
    kind, format_version = store.kind, store.format_version
    if not path.is_dir():
        raise error(
            f"{path}: not a {what} ({'no such directory' if not path.exists() else 'a file'}); "
            f"pass a directory made by {made_by}"
        )
    try:
        size = (path / MANIFEST).stat().st_size
        if size > MAX_MANIFEST_BYTES:
            raise error(f"{path}: damaged {MANIFEST} ({size} bytes, not a pushlog manifest); {fix}")
        # parse_constant: NaN and Infinity are not JSON, and pushlog never writes them
        with open_regular(path / MANIFEST, MANIFEST) as f:
            raw = f.read(MAX_MANIFEST_BYTES + 1)
        if len(raw) > MAX_MANIFEST_BYTES:
            raise error(f"{path}: damaged {MANIFEST} (over {MAX_MANIFEST_BYTES} bytes); {fix}")
        doc = json.loads(raw, parse_constant=_no_constant, parse_float=_finite)
    except FileNotFoundError as err:
        raise error(
            f"{path}: not a {what} (no {MANIFEST}); pass a directory made by {made_by}"
        ) from err
    except (OSError, ValueError, RecursionError) as err:
        raise error(f"{path}: damaged {MANIFEST} ({_first_line(err)}); {fix}") from err
    if not isinstance(doc, dict) or doc.get("kind") != kind:
        found = doc.get("kind") if isinstance(doc, dict) else None
        raise error(
            f"{path}: {MANIFEST} is not a {what}'s (kind {found!r}); pass a directory made by "
            f"{made_by}"
        )
    version = doc.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise error(f"{path}: damaged {MANIFEST} (format_version {version!r}); {fix}")
    if version > format_version:
        raise error(
            f"{path}: {what} format version {version} is newer than this pushlog reads "
            f"({format_version}); upgrade pushlog"
        )
    if version < format_version:
        raise error(
            f"{path}: {what} format version {version} predates checksums (this pushlog reads "
            f"{format_version}); {fix}"
        )
    if doc.get(SELF_DIGEST) != _sha256(_canonical(doc)):
        raise error(f"{path}: {MANIFEST} fails its checksum (damaged or edited); {fix}")
    files = doc.get(FILES)
    if not isinstance(files, dict) or not all(isinstance(v, str) for v in files.values()):
        raise error(f"{path}: damaged {MANIFEST} (no file checksums); {fix}")
    return doc


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON")


def _finite(text: str) -> float:
    """Parse a JSON number; one beyond a double (1e400, read as inf) is damage."""
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text[:40]} is beyond a double")
    return value


def _first_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return f"{type(err).__name__}: {text[:200]}"


def read_verified(path: Path, name: str, doc: dict[str, Any], store: StoreKind, fix: str) -> bytes:
    """Return the bytes of a store's file ``name`` after checking them against the manifest.

    Raises:
        StoreError: (as ``store.error``) if the file is missing, unlisted or fails its checksum.
    """
    expected = doc[FILES].get(name)
    if expected is None:
        raise store.error(f"{path}: {MANIFEST} lists no {name}; {fix}")
    try:
        with open_regular(path / name, name) as f:
            data = f.read()
    except (OSError, PushlogError) as err:
        raise store.error(f"{path / name}: cannot read ({_first_line(err)}); {fix}") from err
    if _sha256(data) != expected:
        raise store.error(f"{path / name}: fails its checksum (damaged or edited); {fix}")
    return data


def read_table(path: Path, name: str, doc: dict[str, Any], store: StoreKind, fix: str) -> pa.Table:
    """Read a store's Parquet table ``name``, verified against the manifest's digest.

    Raises:
        StoreError: (as ``store.error``) if the file fails its checksum, is not Parquet or
            is past the limits (``limits.TABLE_ROWS``, ``TABLE_BYTES``).
    """
    data = read_verified(path, name, doc, store, fix)
    parquet = _open_parquet(path, name, data, store, fix)
    return _decode(path, name, parquet, store, fix)


def read_rows(
    path: Path,
    name: str,
    doc: dict[str, Any],
    store: StoreKind,
    fix: str,
    orient: tablecache.Orient,
) -> Any:  # noqa: ANN401 - a list of rows or a dict of columns
    """Read a store's table ``name`` decoded, verified as :func:`read_table` does.

    As pyarrow's ``to_pylist()`` (``orient="rows"``) or ``to_pydict()`` (``"columns"``).
    The same bytes read before are taken from :mod:`pushlog.io.tablecache`, without pyarrow,
    and checked against the limits as they are now.

    Raises:
        StoreError: as :func:`read_table`.
    """
    data = read_verified(path, name, doc, store, fix)
    digest = doc[FILES][name]  # the bytes' sha256: checked just now
    kept = tablecache.load(digest, orient)
    if kept is None:
        parquet = _open_parquet(path, name, data, store, fix)
        meta = parquet.metadata
        table = _decode(path, name, parquet, store, fix)
        rows = table.to_pylist() if orient == "rows" else table.to_pydict()
        kept = tablecache.Table(rows, meta.num_rows, _decoded_bytes(meta))
        tablecache.save(digest, orient, kept)
    else:
        _check_limits(path / name, kept.rows, kept.decoded_bytes)
    return kept.table


def _decoded_bytes(meta: pq.FileMetaData) -> int:
    return int(sum(meta.row_group(k).total_byte_size for k in range(meta.num_row_groups)))


def _check_limits(where: Path, rows: int, decoded: int) -> None:
    TABLE_ROWS.check(where, rows, "the table's rows")
    TABLE_BYTES.check(where, decoded, "the table decoded")


def _open_parquet(path: Path, name: str, data: bytes, store: StoreKind, fix: str) -> pq.ParquetFile:
    """Open the verified Parquet bytes of table ``name``; check its footer's sizes."""
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above
    import pyarrow.parquet as pq  # noqa: PLC0415

    try:
        # the footer says what the table would take decoded: checked before decoding it
        parquet = pq.ParquetFile(pa.BufferReader(data))
        meta = parquet.metadata
        decoded = _decoded_bytes(meta)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise store.error(
            f"{path / name}: damaged Parquet table ({_first_line(err)}); {fix}"
        ) from err
    _check_limits(path / name, meta.num_rows, decoded)
    return parquet


def _decode(path: Path, name: str, parquet: pq.ParquetFile, store: StoreKind, fix: str) -> pa.Table:
    """Decode the opened Parquet table ``name``."""
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above

    try:
        # One thread: Arrow's CPU pool, once started, can abort the process at exit
        # ("terminate called without an active exception", apache/arrow#34314; seen once
        # here after a one-line error of `build-library --update` under load). Our tables
        # are small, and decoded from memory. ParquetFile rather than pq.read_table: the
        # latter goes through pyarrow.dataset, whose import loads pandas (0.5 s a command).
        return parquet.read(use_threads=False)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise store.error(
            f"{path / name}: damaged Parquet table ({_first_line(err)}); {fix}"
        ) from err


def check_finite(
    path: Path, what: str, values: npt.ArrayLike, error: type[StoreError], fix: str
) -> FloatArray:
    """Return ``values`` as float64, failing unless every one is finite.

    A store never holds NaN or inf; a hand-edited or damaged one that does must not reach a
    planner.

    Raises:
        StoreError: (as ``error``) naming the store, the column and the fix.
    """
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise error(f"{path}: {what} holds a non-number ({_first_line(err)}); {fix}") from err
    if not np.isfinite(arr).all():
        raise error(f"{path}: {what} holds NaN or inf; {fix}")
    return arr
