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


def read_manifest(
    path: Path,
    *,
    kind: str,
    format_version: int,
    error: type[StoreError],
    what: str,
    made_by: str,
    fix: str,
) -> dict[str, Any]:
    """Read and check a store's manifest: present, parseable, of ``kind``, not newer.

    ``what`` names the store in messages ("library", "trials dataset"), ``made_by`` the
    command that makes one, ``fix`` what to do about a damaged one.

    Raises:
        StoreError: (as ``error``) naming the store, the problem and the way out.
    """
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
