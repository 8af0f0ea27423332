"""Helpers of the store tests: damage a store in ways its checksums cannot see."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from pushlog.io.store import MANIFEST, write_manifest


def restamped(out: Path, edit: Callable[[dict[str, object]], None] = lambda _: None) -> None:
    """Edit a store's manifest and sign it again: damage that checksums cannot see."""
    doc = json.loads((out / MANIFEST).read_text())
    doc.pop("manifest_sha256")
    doc.pop("files")
    edit(doc)
    (out / MANIFEST).unlink()
    write_manifest(out, doc)
