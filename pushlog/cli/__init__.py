"""The ``pushlog`` command line.

Each command parses its arguments, loads its inputs, calls one stage, saves, and reports.
A :class:`~pushlog.errors.PushlogError` becomes one line on stderr and exit code 2; any other
exception escaping is a bug in pushlog.

One module per command group; each registers its commands on :data:`cli` when imported,
which the group does when the command is first looked up (``_shared.COMMANDS``).
:func:`main` runs a command line in this process, :func:`entry` as a program.
"""

from __future__ import annotations

import os

# numpy's OpenBLAS starts a thread per core when numpy is imported, and they spin: about
# 0.09 s of CPU time a command, for linear algebra that is all 3 x 3 and 4 x 4 matrices in
# pushlog. One thread unless the user says otherwise; a worker pool's processes inherit it,
# so they do not oversubscribe the cores either. Set before anything imports numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pushlog.cli._main import entry, main
from pushlog.cli._shared import cli

__all__ = ["cli", "entry", "main"]
