"""What the commands share: the ``pushlog`` group, common options, and how output is said."""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import click

import pushlog

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from rich.console import Console
    from rich.progress import Progress

    from pushlog.io.live import LiveLog


EXIT_USAGE_OR_INPUT = 2


@contextlib.contextmanager
def _serving(live: LiveLog | None, what: str) -> Iterator[LiveLog | None]:
    """Run the live view's server around a command, saying where to connect."""
    if live is None:
        yield None
        return
    from pushlog.io.live import serve_note  # noqa: PLC0415

    live.announce = lambda url: _info(serve_note(url, what, wait=live.wait))
    with live:
        yield live


def _stamp(t_ns: int) -> str:
    return datetime.fromtimestamp(t_ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


def _console(*, stderr: bool = False, min_width: int = 0) -> Console:
    """Return a rich console that wraps only for a terminal.

    Piped or redirected, rich would wrap at 80 columns and split a timestamp or a JSON value
    mid-line; there each line is printed whole.
    """
    from rich.console import Console  # noqa: PLC0415

    quiet = stderr and _quiet()  # -q: nothing on stderr but errors
    probe = Console(stderr=stderr)
    if not probe.is_terminal:
        return Console(stderr=stderr, width=100_000, soft_wrap=True, quiet=quiet)
    return Console(stderr=stderr, width=max(probe.width, min_width), quiet=quiet)


def _s(value: object) -> str:
    """Return text from a log or a file safe to print.

    Rich markup in it is escaped, and control characters (terminal escape sequences) are
    shown as escapes instead of reaching the terminal.
    """
    from rich.markup import escape  # noqa: PLC0415

    text = "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in str(value))
    return escape(text)


_VERBOSITY = [0]  # -1: -q, 0: normal, 1: -v (one process runs one command line at a time)


def _quiet() -> bool:
    return _VERBOSITY[0] < 0


def _wrote(text: str) -> None:
    """Say what a command wrote: its result, on stdout (with -q too; --json prints JSON)."""
    click.echo(text)


def _info(text: str) -> None:
    """Say what a command did (on stderr; not with -q)."""
    if not _quiet():
        click.echo(text, err=True)


def _gap_notes(gaps: list[dict[str, str]], library: Path) -> None:
    """Say what the library lacks for the closed loop, and the command that fills it."""
    for gap in gaps:
        _info(f"note: the library {library} lacks what execution needs: {gap['message']}")
        _info(f"  to fill it: {gap['fix'].replace('LIBRARY', str(library))}")


# Each command's module (in pushlog.cli), imported when the command runs or is listed: a
# command line pays for its own command's imports, not for all of them (`pushlog plan`
# spent 40 ms importing the other commands' modules). A test checks the table is complete.
COMMANDS = {
    "bench": "bench",
    "build-library": "ingest",
    "data": "workflow",
    "demo": "workflow",
    "evaluate": "bench",
    "execute": "execute",
    "export": "logs",
    "info": "logs",
    "ingest": "ingest",
    "library": "library",
    "plan": "plan",
    "record": "record",
    "review": "workflow",
    "run": "workflow",
    "scene": "scene",
    "serve": "serve",
    "topicmap": "logs",
}


class _LazyGroup(click.Group):
    """The ``pushlog`` group: a command's module is imported at its first lookup.

    The module registers its commands on this group when imported (``@cli.command``).
    """

    def list_commands(self, ctx: click.Context) -> list[str]:  # noqa: ARG002 - click's API
        return sorted(set(COMMANDS) | set(self.commands))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            importlib.import_module(f"pushlog.cli.{COMMANDS[cmd_name]}")
        return super().get_command(ctx, cmd_name)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(pushlog.__version__, prog_name="pushlog")
@click.option(
    "-q",
    "--quiet",
    is_flag=True,
    help="No progress bars or notes on stderr; results and errors only.",
)
@click.option("-v", "--verbose", is_flag=True, help="On an error, print its traceback too.")
def cli(quiet: bool, verbose: bool) -> None:
    """pushlog: turn logged robot pushing trials into achievable push plans.

    Poses are X Y THETA in the map frame, in metres and radians (ROS REP 103); an option
    that takes an angle in degrees says so.

    \b
    Examples:
      pushlog info datasets/samples/chair_pushes.mcap
      pushlog info --json datasets/samples/chair_pushes.bag
      pushlog -q ingest chair.mcap --out trials/ --json     # only the JSON on stdout
      pushlog -v plan --library libs/chair --map room.yaml --start 1 1 0 --goal 5 5 0
    """
    _VERBOSITY[0] = -1 if quiet else (1 if verbose else 0)


def _progress(console: Console, what: str, unit: str | None = None) -> Progress:
    from rich.progress import (  # noqa: PLC0415
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn(f"[bold]{what}[/bold] {{task.description}}"),
        BarColumn(),
        MofNCompleteColumn(),
        *([TextColumn(unit)] if unit else []),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=_quiet(),
    )


def _one_line(text: str) -> str:
    """Collapse a message to one line (YAML, Parquet and click messages span several).

    Control characters left (terminal escapes in a file name) are shown as escapes.
    """
    flat = " ".join(text.split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in flat)
