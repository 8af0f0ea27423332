"""Atomic outputs: write under a temporary name next to the target, rename at the end."""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from pushlog.errors import OutputExistsError


def check_target(path: Path, *, overwrite: bool) -> None:
    """Refuse an existing ``path`` unless ``overwrite``.

    Raises:
        OutputExistsError: if ``path`` exists and ``overwrite`` is false.
    """
    if (path.exists() or path.is_symlink()) and not overwrite:
        raise OutputExistsError(path)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_path(path: Path, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` at; on success move it into place.

    The temporary path has the final name inside a hidden sibling directory, so that writers
    which derive inner names from it (rosbag2 directories) produce the final layout. On an
    error it is removed: a reader never sees a half-written output under the final name.
    """
    path = Path(path)
    check_target(path, overwrite=overwrite)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    tmp = tmpdir / path.name
    try:
        yield tmp
        if not (tmp.exists() or tmp.is_symlink()):
            raise FileNotFoundError(f"writer produced no output at {tmp}")
        if path.exists() or path.is_symlink():
            check_target(path, overwrite=overwrite)
            old = tmpdir / f"{path.name}.old"
            path.rename(old)
        tmp.rename(path)
    finally:
        _remove(tmpdir)
