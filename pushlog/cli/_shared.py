"""What the commands share: the ``pushlog`` group, common options, and how output is said."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

import pushlog
from pushlog.parallel import make_executor

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from rich.console import Console
    from rich.progress import Progress

    from pushlog.io.live import LiveLog


EXIT_USAGE_OR_INPUT = 2

# options shared by the planning commands
LIBRARY_OPTION = click.option(
    "--library",
    "library_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Sequence library directory.",
)
MAP_OPTION = click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Scene YAML or ROS map_server YAML.",
)

F = TypeVar("F", bound=Callable[..., Any])


def sensing_option(help_text: str) -> Callable[[F], F]:
    """Return the --sensing option (ideal | tags | depth) with its help for one command."""
    return click.option(
        "--sensing",
        default="ideal",
        show_default=True,
        type=click.Choice(["ideal", "tags", "depth"]),
        help=help_text,
    )


def seed_option(help_text: str) -> Callable[[F], F]:
    """Return the --seed option (a non-negative integer, default 0) with its help."""
    return click.option(
        "--seed", default=0, show_default=True, type=click.IntRange(min=0), help=help_text
    )


def executor_options(f: Callable[..., None]) -> Callable[..., None]:
    """Add --executor, --workers and --address; the command receives ``executor``."""

    @functools.wraps(f)
    def with_executor(
        *args: Any,  # noqa: ANN401 - click passes the command's own parameters through
        executor_name: str,
        workers: int,
        address: str | None,
        **kwargs: Any,  # noqa: ANN401
    ) -> None:
        f(*args, executor=make_executor(executor_name, workers, address), **kwargs)

    g = click.option(
        "--address",
        default=None,
        help="Ray cluster address (default: $RAY_ADDRESS, else a local Ray instance).",
    )(with_executor)
    g = click.option(
        "--workers",
        default=0,
        show_default=True,
        help="Worker processes: 0 = all cores, 1 = in this process.",
    )(g)
    return click.option(
        "--executor",
        "executor_name",
        type=click.Choice(["local", "ray"]),
        default="local",
        show_default=True,
        help="Where tasks run: a local process pool, or Ray (pip install 'pushlog[ray]').",
    )(g)


def live_options(f: Callable[..., None]) -> Callable[..., None]:
    """Add --live, --live-host, --live-port and --live-wait.

    The command receives ``live``: an unstarted :class:`pushlog.io.live.LiveLog`, or None.
    """

    @functools.wraps(f)
    def with_live(
        *args: Any,  # noqa: ANN401 - click passes the command's own parameters through
        live_flag: bool,
        live_host: str,
        live_port: int,
        live_wait: bool,
        **kwargs: Any,  # noqa: ANN401
    ) -> None:
        live = None
        if live_flag or live_wait:
            from pushlog.io.live import LiveLog  # noqa: PLC0415 - only with --live

            live = LiveLog(live_host, live_port, wait=live_wait)
        f(*args, live=live, **kwargs)

    g = click.option(
        "--live-wait",
        is_flag=True,
        help="With --live: start once a client has subscribed to every channel, and end once "
        "it has left (nothing published to nobody).",
    )(with_live)
    g = click.option(
        "--live-port",
        default=8765,
        show_default=True,
        type=click.IntRange(0, 65535),
        help="Port of the live view (0: any free one, printed).",
    )(g)
    g = click.option(
        "--live-host",
        default="127.0.0.1",
        show_default=True,
        help="Address the live view listens on (0.0.0.0: every interface).",
    )(g)
    return click.option(
        "--live",
        "live_flag",
        is_flag=True,
        help="Serve the run live over Foxglove's WebSocket protocol: in Foxglove, 'Open "
        "connection' to ws://HOST:PORT (pip install 'pushlog[live]').",
    )(g)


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


class FiniteRange(click.FloatRange):
    """A float range that also refuses NaN (click's comparisons let it through)."""

    name = "finite float range"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:  # noqa: ANN401
        """Convert, refusing NaN and infinities, then check the range."""
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{rv} is not a finite number", param, ctx)
        return rv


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


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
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


def defaults_from(*params: object, aliases: dict[str, str] | None = None) -> Callable[[F], F]:
    """Give each option of a command that sets a field of ``params`` that field's value.

    ``params`` are instances of the API's parameter dataclasses with the defaults a Python
    user gets (``PlanParams()``, ``ExecuteParams()``); ``aliases`` maps an option's name to
    its field's where they differ. Put it right under ``@cli.command``: the options are
    attached by then, and their defaults then exist in one place, the dataclass.
    """
    names = aliases or {}

    def bind(f: F) -> F:
        for option in getattr(f, "__click_params__", []):
            field = names.get(option.name, option.name)
            for p in params:
                if field in {x.name for x in dataclasses.fields(p)}:  # type: ignore[arg-type]
                    value = getattr(p, field)
                    option.default = value
                    option.show_default = True
                    break
        return f

    return bind
