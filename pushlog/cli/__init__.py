"""The ``pushlog`` command line.

Each command parses its arguments, loads its inputs, calls one stage, saves, and reports.
A :class:`~pushlog.errors.PushlogError` becomes one line on stderr and exit code 2; any other
exception escaping is a bug in pushlog.

One module per command group; each registers its commands on :data:`cli` when imported
(below). :func:`main` runs a command line in this process, :func:`entry` as a program.
"""

from __future__ import annotations

from pushlog.cli import (  # noqa: F401 - each registers its commands on the group
    bench,
    execute,
    ingest,
    library,
    logs,
    plan,
    record,
    scene,
    serve,
    workflow,
)
from pushlog.cli._main import entry, main
from pushlog.cli._shared import cli

__all__ = ["cli", "entry", "main"]
