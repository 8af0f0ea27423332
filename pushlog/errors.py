"""Errors of pushlog: one root and a few leaves.

Every message says what went wrong, where, the bad value, and the way out. The CLI turns a
:class:`PushlogError` into one line on stderr and exit code 2; anything else that escapes is
a bug in pushlog.
"""

from __future__ import annotations

from pathlib import Path

MAX_PROBLEM_CHARS = 400  # a bag's message definition or a parser's dump, cut to a line


def one_line(text: str) -> str:
    """Return ``text`` on one line (whitespace runs joined), cut at ``MAX_PROBLEM_CHARS``."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= MAX_PROBLEM_CHARS else flat[:MAX_PROBLEM_CHARS] + " …"


class PushlogError(Exception):
    """Root of every error pushlog raises on purpose.

    Errors cross process boundaries (a task's error on a pool or Ray worker is re-raised in
    the driver), so each is rebuilt from the arguments it was made with, not its message.
    """

    def __str__(self) -> str:
        """Return the message on one line (a wrapped library message joined)."""
        return " ".join(super().__str__().split())

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:
        """Pickle as the class and its constructor arguments."""
        return (type(self), getattr(self, "_init_args", self.args))


class LogFormatError(PushlogError):
    """A log file cannot be read: empty, not a log, truncated, corrupted."""

    def __init__(self, path: Path | str, problem: str, fix: str) -> None:
        """Build the message from the file, what is wrong and what to do."""
        self._init_args = (path, problem, fix)
        self.path = Path(path)
        self.problem = problem
        self.fix = fix
        super().__init__(f"{self.path}: {one_line(problem)}; {fix}")


class SchemaError(PushlogError):
    """A log holds data of the wrong kind: missing topic, unknown type, bad values."""

    def __init__(self, path: Path | str, problem: str, fix: str) -> None:
        """Build the message from the file, what is wrong and what to do."""
        self._init_args = (path, problem, fix)
        self.path = Path(path)
        self.problem = problem
        self.fix = fix
        super().__init__(f"{self.path}: {one_line(problem)}; {fix}")


class TransformError(SchemaError):
    """A transform chain does not connect, or a lookup falls outside the recorded span."""


class ConfigError(PushlogError):
    """A pipeline or topic-map file is malformed or names something that does not exist."""

    def __init__(self, path: Path | str, problem: str, fix: str) -> None:
        """Build the message from the file, what is wrong and what to do."""
        self._init_args = (path, problem, fix)
        self.path = Path(path)
        super().__init__(f"{self.path}: {one_line(problem)}; {fix}")


class OutputExistsError(PushlogError):
    """A writer was asked to write over an existing output."""

    def __init__(self, path: Path | str) -> None:
        """Name the output that exists."""
        self._init_args = (path,)
        self.path = Path(path)
        super().__init__(
            f"{self.path}: output exists already; choose another path or pass --force to "
            "overwrite it"
        )


class DataError(PushlogError):
    """In-memory data fails validation (shape, dtype, NaN, non-monotonic time)."""
