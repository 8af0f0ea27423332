"""``python -m pushlog.cli``: the ``pushlog`` program."""

from pushlog.cli import entry

entry()
