"""Atomic outputs: write under a temporary name next to the target, switch it in at the end.

The rules every pushlog output follows:

* the new output is written completely (and fsynced) before the old one is touched;
* it replaces the old one in one step: ``rename`` for a new name, ``os.replace`` for a file,
  and for a directory an exchange of the two names (Linux ``renameat2(RENAME_EXCHANGE)``),
  so that at every instant the final name holds the old output or the new one, never none;
* ``--force`` (``overwrite``) replaces only an output of the same kind: a store with the same
  manifest ``kind``, a ROS 2 bag with a bag, a file with a file of the same format, a
  directory whose every entry the new output also has — never a directory of the user's
  files;
* one writer per output at a time: a lock file next to it makes a second writer fail at once.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import functools
import json
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pushlog.errors import OutputExistsError, PushlogError


class OutputKindError(PushlogError):
    """``--force`` was asked to replace something that is not an output of the same kind."""

    def __init__(self, path: Path | str, problem: str) -> None:
        """Name the output, what it is, and the way out."""
        self._init_args = (path, problem)
        self.path = Path(path)
        super().__init__(
            f"{self.path}: {problem}, so --force will not replace it; remove it yourself or "
            "choose another output path"
        )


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


_MAGIC = {
    b"\x89MCAP": "an MCAP file",
    b"#ROSBAG": "a ROS 1 bag",
    b"\x89PNG": "a PNG image",
    b"PAR1": "a Parquet file",
    b"SQLite format 3": "an SQLite file",
}


def _file_format(path: Path) -> str:
    """Name a file's format from its first bytes (text formats by their suffix)."""
    with path.open("rb") as f:
        head = f.read(4096)
    for magic, name in _MAGIC.items():
        if head.startswith(magic):
            return name
    nature = "binary" if b"\0" in head else "text"
    return f"a {nature} {path.suffix or 'file'} file"


def _manifest_kind(directory: Path) -> str | None:
    try:
        with (directory / "manifest.json").open("rb") as f:
            doc = json.loads(f.read(1 << 20))
    except (OSError, ValueError, RecursionError):
        return None
    kind = doc.get("kind") if isinstance(doc, dict) else None
    return kind if isinstance(kind, str) else None


def same_kind_problem(old: Path, new: Path) -> str | None:
    """Return why ``old`` is not an output of ``new``'s kind, or None if it may be replaced."""
    if old.is_symlink() or not old.exists():
        return None  # replacing a link removes the link, never what it points to
    if old.is_dir() != new.is_dir():
        return f"it is a {'directory' if old.is_dir() else 'file'}, the new output is not"
    if not old.is_dir():
        if old.stat().st_size == 0:
            return None
        was, now = _file_format(old), _file_format(new)
        return None if was == now else f"it is {was}, the new output {now}"
    entries = {p.name for p in old.iterdir()}
    if not entries:
        return None
    if (new / "manifest.json").is_file():
        kind, old_kind = _manifest_kind(new), _manifest_kind(old)
        if old_kind == kind:
            return None
        found = f"its kind: {old_kind!r}" if old_kind else "no readable manifest.json"
        return f"it is not a {kind!r} store ({found})"
    if (new / "metadata.yaml").is_file():
        return None if "metadata.yaml" in entries else "it is not a ROS 2 bag (no metadata.yaml)"
    foreign = sorted(entries - {p.name for p in new.iterdir()})
    if foreign:
        more = " …" if len(foreign) > 3 else ""
        return f"it holds {', '.join(foreign[:3])}{more} that pushlog would not write"
    return None


# Hand-written: the standard library cannot exchange two names (os.replace refuses a non-empty
# directory), and no maintained library in our dependencies wraps renameat2.
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


@functools.cache
def _renameat2() -> Any:  # noqa: ANN401 - a ctypes function, or None
    """Return libc's renameat2 (loaded once), or None off Linux or on an old libc."""
    if not sys.platform.startswith("linux"):
        return None
    return getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)


def _exchange(a: Path, b: Path) -> bool:
    """Swap the names ``a`` and ``b`` in one step; False where the system cannot."""
    fn = _renameat2()
    if fn is None:
        return False
    res = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in {errno.ENOSYS, errno.EINVAL, errno.ENOTSUP}:
        return False  # an old kernel or a file system without the flag
    raise OSError(err, os.strerror(err), str(a), None, str(b))


def _fsync_tree(path: Path) -> None:
    """Flush a file, or a directory's files and the directories themselves, to disk."""
    paths = [path] if not path.is_dir() else [path, *path.rglob("*")]
    for p in paths:
        if p.is_symlink():
            continue
        fd = os.open(p, os.O_RDONLY | (os.O_DIRECTORY if p.is_dir() else 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def replace(new: Path, path: Path, *, overwrite: bool) -> None:
    """Move the complete output ``new`` to ``path`` in one step (see the module's rules).

    ``new`` must be on the same file system as ``path`` (a sibling). An old output displaced
    by an exchange ends up at ``new`` and is removed by the caller's clean-up.

    Raises:
        OutputExistsError: if ``path`` exists and not ``overwrite``.
        OutputKindError: if ``path`` is not an output of ``new``'s kind.
    """
    _fsync_tree(new)
    if path.exists() or path.is_symlink():
        check_target(path, overwrite=overwrite)
        problem = same_kind_problem(path, new)
        if problem is not None:
            raise OutputKindError(path, problem)
        if new.is_dir() and path.is_dir() and not path.is_symlink():
            if not _exchange(new, path):
                # no exchange here: fall back to two renames (a window where path is absent)
                old = new.with_name(f"{new.name}.old")
                path.rename(old)
                new.rename(path)
        else:
            new.replace(path)
    else:
        new.rename(path)
    _fsync_dir(path.parent)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Hold ``.NAME.lock`` next to ``path`` for the whole write; a second writer fails."""
    lock = path.parent / f".{path.name}.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as err:
            raise PushlogError(
                f"{path}: another pushlog is writing this output now; wait for it to finish or "
                "choose another output path"
            ) from err
        try:
            yield
        finally:
            lock.unlink(missing_ok=True)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: Path, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` at; on success switch it into place.

    The temporary path has the final name inside a hidden sibling directory, so that writers
    which derive inner names from it (rosbag2 directories) produce the final layout. On an
    error it is removed: a reader never sees a half-written output under the final name, and
    the old output stays until the new one is complete and of the same kind.

    Raises:
        OutputExistsError: if ``path`` exists and not ``overwrite`` (checked first and last).
        OutputKindError: if ``path`` is not an output of the new one's kind.
        PushlogError: if another process is writing ``path``.
    """
    path = Path(path)
    check_target(path, overwrite=overwrite)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _locked(path):
        # a writer killed earlier left its temporary directory; none is in use (the lock)
        own = re.compile(rf"\.{re.escape(path.name)}\.[a-z0-9_]{{8}}\.tmp")  # mkdtemp's names
        for stale in path.parent.iterdir():
            if own.fullmatch(stale.name):
                _remove(stale)
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
        tmp = tmpdir / path.name
        try:
            yield tmp
            if not (tmp.exists() or tmp.is_symlink()):
                raise FileNotFoundError(f"writer produced no output at {tmp}")
            replace(tmp, path, overwrite=overwrite)
        finally:
            _remove(tmpdir)
