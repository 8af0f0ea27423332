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
* one writer per output at a time: a lock file next to it makes a second writer fail at once;
* nothing outside the output: the lock is opened without following a symbolic link, the
  temporary directory is made with ``mkdtemp`` (``O_EXCL`` semantics) and carries a marker
  naming its output and writer, and the clean-up of killed writers' temporaries removes
  only directories with that marker — never a name that merely looks like one;
* the lock's and the temporary's names never push a valid output name past the file
  system's limit (255 bytes): a long name is cut and completed by a hash;
* an operating-system error while writing (a full disk, a read-only file system, a
  permission, a name too long) becomes one :class:`OutputWriteError` naming the output and
  the cause; the old output is intact and no temporary is left.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import functools
import hashlib
import json
import os
import re
import secrets
import shutil
import stat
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


class OutputPathError(PushlogError):
    """An output path pushlog must not write: inside a pushlog store, or below a file."""

    def __init__(self, path: Path | str, problem: str) -> None:
        """Name the output and why it cannot be written there."""
        self._init_args = (path, problem)
        self.path = Path(path)
        super().__init__(f"{self.path}: {problem}; choose another output path")


class OutputWriteError(PushlogError):
    """The operating system refused a write of an output (full disk, permission, …)."""

    def __init__(self, path: Path | str, cause: str, fix: str) -> None:
        """Name the output, the system's cause and the way out."""
        self._init_args = (path, cause, fix)
        self.path = Path(path)
        super().__init__(f"{self.path}: cannot write it: {cause}; {fix}")


# the way out of each cause a user meets (errno → fix)
_FIXES = {
    errno.ENOSPC: "the disk is full: free space or choose --out on another disk",
    errno.EDQUOT: "the disk quota is used up: free space or choose --out on another disk",
    errno.EFBIG: "the file is larger than this system allows: choose --out on another disk",
    errno.EROFS: "the file system is read-only: choose --out on a writable disk",
    errno.EACCES: "permission denied: check the directory's permissions or choose another --out",
    errno.EPERM: "not permitted: check the directory's permissions or choose another --out",
    errno.ENAMETOOLONG: "the name is too long for this file system: choose a shorter --out",
    errno.ENOTDIR: "a part of the path is a file, not a directory: choose another --out",
    errno.EISDIR: "it is a directory: choose a file name for --out",
    errno.ELOOP: "a symbolic link is in the way: remove it or choose another --out",
    errno.EIO: "the disk reported an I/O error: check it or choose --out on another disk",
}
_ERRNO_IN_TEXT = re.compile(r"\[errno (\d+)\]", re.IGNORECASE)  # pyarrow's IOError text


def write_error(path: Path | str, err: OSError) -> OutputWriteError:
    """Return the one-line error of an operating-system error met while writing ``path``."""
    code = err.errno
    if code is None:  # pyarrow reports errno in its message only
        found = _ERRNO_IN_TEXT.search(str(err))
        code = int(found.group(1)) if found else None
    cause = os.strerror(code) if code is not None else " ".join(str(err).split())
    fix = _FIXES.get(code or -1, "check the disk and the directory, or choose another --out")
    return OutputWriteError(path, cause, fix)


def _store_around(path: Path) -> Path | None:
    """Return the pushlog store (a directory with a manifest) that would hold ``path``."""
    for parent in path.absolute().parents:
        kind = _manifest_kind(parent)
        if kind is not None and kind.startswith("pushlog "):
            return parent
    return None


def check_target(path: Path, *, overwrite: bool) -> None:
    """Refuse an existing ``path`` unless ``overwrite``, and any path inside a pushlog store.

    Raises:
        OutputExistsError: if ``path`` exists and ``overwrite`` is false.
        OutputPathError: if ``path`` lies inside a pushlog store, or below a file.
    """
    store = _store_around(path)
    if store is not None:
        raise OutputPathError(
            path, f"it is inside the pushlog store {store}, whose files pushlog writes itself"
        )
    for parent in path.absolute().parents:
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise OutputPathError(path, f"{parent} is a file, not a directory")
            break
    if (path.exists() or path.is_symlink()) and not overwrite:
        raise OutputExistsError(path)


NAME_MAX = 255  # bytes of one name on Linux's file systems (ext4, xfs, tmpfs, btrfs)


def fit_name(name: str, suffix: str, room: int = 0) -> str:
    """Return ``name + suffix``, the name cut and completed by a hash if it would not fit.

    ``room`` bytes are kept free for what a caller appends (mkdtemp's random part). Two
    long names that differ anywhere get different results (the hash is of the whole name).
    """
    if len(os.fsencode(name + suffix)) + room <= NAME_MAX:
        return name + suffix
    digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:12]
    keep = NAME_MAX - room - len(os.fsencode(f"~{digest}{suffix}"))
    head = os.fsencode(name)[: max(keep, 0)].decode("utf-8", "ignore")
    return f"{head}~{digest}{suffix}"


def sibling_name(path: Path, tag: str, room: int = 0) -> str:
    """Return the hidden name ``.NAME.TAG`` next to ``path``, cut so that it fits NAME_MAX."""
    return fit_name(f".{path.name}", f".{tag}", room)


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
        if path.is_symlink() and new.is_dir():
            # a link is replaced, never what it points to; rename() cannot put a directory
            # over a link (ENOTDIR), so the link goes first (a moment without the name)
            path.unlink()
            new.rename(path)
        elif new.is_dir() and path.is_dir() and not path.is_symlink():
            if not _exchange(new, path):
                # no exchange here: fall back to two renames (a window where path is absent)
                old = new.with_name(sibling_name(new, "old"))
                path.rename(old)
                new.rename(path)
        else:
            new.replace(path)
    else:
        new.rename(path)
    _fsync_dir(path.parent)


@contextlib.contextmanager
def output_lock(path: Path) -> Iterator[None]:
    """Hold ``.NAME.lock`` next to ``path`` for the whole write; a second writer fails."""
    lock = path.parent / sibling_name(path, "lock")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # never follow a link planted at the lock's name: it would create a file elsewhere
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as err:
        planted = {errno.ELOOP: "a symbolic link", errno.EISDIR: "a directory"}.get(err.errno or 0)
        if planted is not None:
            raise PushlogError(
                f"{lock}: the lock of {path} is {planted} pushlog did not make; remove "
                "it, or choose another output path"
            ) from err
        raise write_error(path, err) from err
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise PushlogError(
                f"{lock}: the lock of {path} is not a regular file; remove it, or choose "
                "another output path"
            )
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
            with contextlib.suppress(OSError):
                lock.unlink(missing_ok=True)
    finally:
        os.close(fd)


MARKER = ".pushlog-temporary"  # in every temporary directory pushlog makes: its owner


def _is_own_temporary(entry: Path, output: Path) -> bool:
    """Return whether ``entry`` is a temporary directory a pushlog writer of ``output`` made."""
    try:
        if not stat.S_ISDIR(entry.lstat().st_mode):
            return False  # a link or a file: never ours
        marker = entry / MARKER
        if not stat.S_ISREG(marker.lstat().st_mode):
            return False
        with marker.open("rb") as f:
            doc = json.loads(f.read(4096))
    except (OSError, ValueError, RecursionError):
        return False
    return (
        isinstance(doc, dict)
        and doc.get("output") == output.name
        and doc.get("directory") == entry.name
        and isinstance(doc.get("token"), str)
    )


def _remove_stale(path: Path, prefix: str) -> None:
    """Remove the temporaries that killed writers of ``path`` left (the lock is held)."""
    try:
        names = [e for e in path.parent.iterdir() if e.name.startswith(prefix)]
    except OSError:
        return
    for entry in names:
        if entry.name.endswith(".tmp") and _is_own_temporary(entry, path):
            shutil.rmtree(entry, ignore_errors=True)


def _make_temporary(path: Path, prefix: str) -> Path:
    """Make the temporary directory of a write of ``path``, marked as pushlog's."""
    tmpdir = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=path.parent))
    doc = {
        "output": path.name,
        "directory": tmpdir.name,
        "pid": os.getpid(),
        "token": secrets.token_hex(8),
    }
    try:
        (tmpdir / MARKER).write_text(json.dumps(doc))
    except OSError:
        shutil.rmtree(tmpdir, ignore_errors=True)
        raise
    return tmpdir


def _mine(err: OSError, *places: Path) -> bool:
    """Return whether ``err`` is about the output being written (not about an input)."""
    names = [n for n in (err.filename, err.filename2) if n is not None]
    if not names:
        return True  # a write to an open file (a full disk) names no file
    return any(str(n) == str(p) or str(n).startswith(f"{p}{os.sep}") for n in names for p in places)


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
        OutputWriteError: if the system refuses the write (full disk, permission, …).
        PushlogError: if another process is writing ``path``.
    """
    path = Path(path)
    check_target(path, overwrite=overwrite)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise write_error(path, err) from err
    prefix = sibling_name(path, "", room=12)  # mkdtemp adds 8 random characters and ".tmp"
    with output_lock(path):
        _remove_stale(path, prefix)
        try:
            tmpdir = _make_temporary(path, prefix)
        except OSError as err:
            raise write_error(path, err) from err
        tmp = tmpdir / path.name
        try:
            yield tmp
            if not (tmp.exists() or tmp.is_symlink()):
                raise FileNotFoundError(f"writer produced no output at {tmp}")
            replace(tmp, path, overwrite=overwrite)
        except OSError as err:
            if isinstance(err, FileNotFoundError) and err.filename is None:
                raise
            if _mine(err, tmpdir, path, path.parent):
                raise write_error(path, err) from err
            raise
        finally:
            _remove(tmpdir)
