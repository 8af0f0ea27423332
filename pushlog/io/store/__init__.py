"""pushlog's own stores: the trials dataset, the library and the plan file.

The two directory stores (:mod:`~pushlog.io.store.trials`, :mod:`~pushlog.io.store.library`)
share one layout rule: Parquet tables next to a ``manifest.json`` whose ``kind`` and
``format_version`` are checked by :func:`read_manifest` before anything else is read. Every
store is written atomically (:mod:`pushlog.io.atomic`). A store's identity is
:func:`content_hash` of all its files; a plan file records its library's identity, and
``pushlog execute`` verifies it (:mod:`~pushlog.io.store.plan`). Formats: docs/formats.md.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

from pushlog.errors import PushlogError

MANIFEST: Final = "manifest.json"


class StoreError(PushlogError):
    """A store is missing, damaged, of another kind, or of a newer format version."""


def content_hash(path: Path) -> str:
    """Return the sha256 of a file, or of a directory's files (names and bytes, sorted)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode())
        with f.open("rb") as fh:
            while block := fh.read(1 << 20):
                h.update(block)
    return h.hexdigest()


def write_manifest(directory: Path, doc: dict[str, Any]) -> None:
    """Write ``doc`` as the store's manifest (sorted keys, so equal content is equal bytes)."""
    (directory / MANIFEST).write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")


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
    try:
        doc = json.loads((path / MANIFEST).read_text())
    except FileNotFoundError as err:
        raise error(
            f"{path}: not a {what} (no {MANIFEST}); pass a directory made by {made_by}"
        ) from err
    except (OSError, ValueError) as err:
        raise error(f"{path}: damaged {MANIFEST} ({err}); {fix}") from err
    if not isinstance(doc, dict) or doc.get("kind") != kind:
        found = doc.get("kind") if isinstance(doc, dict) else None
        raise error(
            f"{path}: {MANIFEST} is not a {what}'s (kind {found!r}); pass a directory made by "
            f"{made_by}"
        )
    version = doc.get("format_version")
    if not isinstance(version, int) or version > format_version:
        raise error(
            f"{path}: {what} format version {version!r} is newer than this pushlog reads "
            f"({format_version}); upgrade pushlog"
        )
    return doc
