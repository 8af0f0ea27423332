"""The options the commands share, and defaults bound to the API's parameter dataclasses."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from enum import StrEnum
from pathlib import Path
from typing import Any, TypeVar

import click

from pushlog.modes import Sensing, choices

# options shared by the planning commands
LIBRARY_OPTION = click.option(
    "--library",
    "library_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Sequence library directory.",
)


MIRROR_TWINS_OPTION = click.option(
    "--mirror-twins/--no-mirror-twins",
)
MAP_OPTION = click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Scene YAML or ROS map_server YAML.",
)


F = TypeVar("F", bound=Callable[..., Any])


def sensing_option(help_text: str | None = None) -> Callable[[F], F]:
    """Return the --sensing option (ideal | tags | depth).

    Its default and help are those of the field the command binds (:func:`defaults_from`),
    unless ``help_text`` is given.
    """
    return click.option("--sensing", type=click.Choice(choices(Sensing)), help=help_text)


def seed_option(help_text: str | None = None) -> Callable[[F], F]:
    """Return the --seed option (a non-negative integer, default 0).

    Its help is ``help_text``, else the bound field's (:func:`defaults_from`).
    """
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
        # multiprocessing's pools: only for the commands that run one (a fast start for the rest)
        from pushlog.parallel import make_executor  # noqa: PLC0415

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


class FiniteRange(click.FloatRange):
    """A float range that also refuses NaN (click's comparisons let it through)."""

    name = "finite float range"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:  # noqa: ANN401
        """Convert, refusing NaN and infinities, then check the range."""
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{rv} is not a finite number", param, ctx)
        return rv


CHAIN_ZETA_OPTION = click.option(
    "--chain-zeta",
    type=FiniteRange(0.0, 10.0),
)


def defaults_from(*params: object, aliases: dict[str, str] | None = None) -> Callable[[F], F]:
    """Give each option of a command that sets a field of ``params`` that field's value.

    ``params`` are instances of the API's parameter dataclasses with the defaults a Python
    user gets (``PlanParams()``, ``ExecuteParams()``); ``aliases`` maps an option's name to
    its field's where they differ. Put it right under ``@cli.command``: the options are
    attached by then, and their defaults then exist in one place, the dataclass. An option
    without a help text of its own gets its field's (``metadata["help"]``), so the help too
    is written once, next to the default.
    """
    names = aliases or {}

    def bind(f: F) -> F:
        for option in getattr(f, "__click_params__", []):
            field = names.get(option.name, option.name)
            for p in params:
                by_name = {x.name: x for x in dataclasses.fields(p)}  # type: ignore[arg-type]
                if field in by_name:
                    value = getattr(p, field)
                    # a mode's word: click's Choice takes the words, not the enum's members
                    option.default = value.value if isinstance(value, StrEnum) else value
                    option.show_default = True
                    if isinstance(option, click.Option) and option.help is None:
                        # the help, like the default, is the field's
                        option.help = by_name[field].metadata.get("help")
                    break
        return f

    return bind
