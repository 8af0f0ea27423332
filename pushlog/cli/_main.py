"""Running the command line: errors as one line and an exit code, stdout that may close."""

from __future__ import annotations

import contextlib
import errno
import sys
from typing import Any

import click

from pushlog.cli._shared import (
    _VERBOSITY,
    EXIT_USAGE_OR_INPUT,
    _one_line,
    cli,
)
from pushlog.errors import PushlogError


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; turn pushlog's errors into one line on stderr and exit code 2."""
    try:
        cli.main(args=argv, prog_name="pushlog", standalone_mode=False)
    except PushlogError as err:
        if _VERBOSITY[0] > 0:  # -v: the traceback too, for a bug report
            import traceback  # noqa: PLC0415

            traceback.print_exc()
        click.echo(f"pushlog: error: {_one_line(str(err))}", err=True)
        sys.exit(EXIT_USAGE_OR_INPUT)
    except click.exceptions.Abort:
        click.echo("pushlog: aborted", err=True)
        sys.exit(130)
    except click.UsageError as err:
        ctx = err.ctx
        where = f"`{ctx.command_path} --help`" if ctx is not None else "`pushlog --help`"
        message = _one_line(err.format_message()).rstrip(".")
        click.echo(f"pushlog: error: {message}; see {where}", err=True)
        sys.exit(err.exit_code)
    except click.ClickException as err:
        click.echo(f"pushlog: error: {_one_line(err.format_message())}", err=True)
        sys.exit(err.exit_code)
    except click.exceptions.Exit as err:
        sys.exit(err.exit_code)


def entry() -> None:
    """Run :func:`main` as a program (the ``pushlog`` script, ``python -m pushlog.cli``).

    Once the command is done and the exit handlers have run, the process ends with
    ``os._exit``: Arrow's native thread pools can abort the interpreter's own shutdown
    (SIGABRT, "terminate called without an active exception", apache/arrow#34314), which
    turned a finished command's exit code into -6 (seen under load, after `library show`).
    """
    import atexit  # noqa: PLC0415
    import os  # noqa: PLC0415

    if sys.stdout is None:  # started with stdout closed (`pushlog info LOG >&-`)
        sys.stdout = open(os.devnull, "w")  # noqa: PTH123, SIM115 - lives until os._exit
    for stream in (sys.stdout, sys.stderr):
        # a terminal or pipe whose encoding cannot carry μ, σ or ² (an ASCII locale):
        # replace those characters rather than fail
        if stream is not None and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
    sys.stdout = _PipeGuard(sys.stdout)
    try:
        main()
        code = 0
    except _PipeClosed:
        code = _os_error(BrokenPipeError(errno.EPIPE, "the reader closed the pipe"))
    except _StdoutFailed as failed:
        code = _os_error(failed.err, stdout=True)
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
        if stop.code is not None and not isinstance(stop.code, int):
            _say(str(stop.code))
    except OSError as err:
        code = _os_error(err)
    atexit._run_exitfuncs()  # noqa: SLF001 - what finalization would run first
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except _PipeClosed:
            code = _os_error(BrokenPipeError(errno.EPIPE, "the reader closed the pipe"))
        except _StdoutFailed as failed:
            code = _os_error(failed.err, stdout=True)
        except OSError as err:
            code = _os_error(err, stdout=True) if stream is sys.stdout else code
    os._exit(code)


class _PipeClosed(Exception):  # noqa: N818 - an event, not an error
    """The reader of stdout closed the pipe (``| head``)."""


class _StdoutFailed(Exception):  # noqa: N818 - carries the OSError of stdout
    """Writing stdout failed (a full disk behind ``> file``, ``/dev/full``)."""

    def __init__(self, err: OSError) -> None:
        super().__init__(str(err))
        self.err = err


class _PipeGuard:
    """stdout, with a closed pipe raised as :class:`_PipeClosed` instead of an OSError.

    click turns a broken pipe into exit 1 and rich into ``SystemExit(1)``; a reader that
    stopped reading (``pushlog library show LIB | head -1``) got what it wanted, so the
    command ends with 0 (:func:`entry`). Everything else is the stream's own.
    """

    def __init__(self, stream: Any) -> None:  # noqa: ANN401 - any text stream
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return int(self._stream.write(text))
        except BrokenPipeError as err:
            raise _PipeClosed from err
        except OSError as err:
            raise _StdoutFailed(err) from err

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError as err:
            raise _PipeClosed from err
        except OSError as err:
            raise _StdoutFailed(err) from err

    def __getattr__(self, name: str) -> Any:  # noqa: ANN401 - the stream's attributes
        return getattr(self._stream, name)


def _say(line: str) -> None:
    """Write one line to stderr, if stderr can still be written."""
    with contextlib.suppress(OSError, ValueError):
        click.echo(line, err=True)


def _os_error(err: OSError, *, stdout: bool = False) -> int:
    """Report an operating-system error that reached the top in one line; return the exit code.

    A reader that closed the pipe (``pushlog library show LIB | head -1``) has what it
    wanted: exit 0, quietly. Anything else (a full disk or a full stdout, a read-only file
    system, a permission) is one line naming the file and the cause, exit 2; ``-v`` adds the
    traceback.
    """
    import os  # noqa: PLC0415

    from pushlog.io.atomic import write_error  # noqa: PLC0415

    with contextlib.suppress(OSError, ValueError):
        # nothing more reaches a closed or full stdout, and the interpreter must not try again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    if err.errno == errno.EPIPE:
        return 0
    if _VERBOSITY[0] > 0:
        import traceback  # noqa: PLC0415

        with contextlib.suppress(OSError):
            traceback.print_exception(err)
    if stdout:
        cause = err.strerror or " ".join(str(err).split())
        _say(f"pushlog: error: standard output: {cause}; send it elsewhere (or use --out)")
    elif err.filename is not None:
        _say(f"pushlog: error: {write_error(err.filename, err)}")
    else:
        cause = err.strerror or " ".join(str(err).split())
        _say(f"pushlog: error: {cause}; check the disk and the paths given, then run it again")
    return EXIT_USAGE_OR_INPUT
