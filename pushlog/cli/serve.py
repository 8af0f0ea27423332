"""``pushlog serve``: a long-running planner answering plan requests."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from pushlog.cli._options import (
    LIBRARY_OPTION,
    MAP_OPTION,
)
from pushlog.cli._shared import (
    _info,
    cli,
)
from pushlog.errors import PushlogError


@cli.command("serve")
@LIBRARY_OPTION
@MAP_OPTION
@click.option(
    "--socket",
    "socket_path",
    type=click.Path(path_type=Path),
    help="Also answer on this Unix socket (JSON lines, one connection at a time); without "
    "it, on stdin/stdout.",
)
@click.option("--force", is_flag=True, help="Replace a socket file left at --socket.")
def serve_cmd(library_path: Path, map_path: Path, socket_path: Path | None, force: bool) -> None:
    """Plan on request: load a library and a map once, answer JSON lines (for a robot's driver).

    Each request is one JSON object on a line, {"start": [x, y, theta], "goal": [...]} and
    optionally "id", "seed", "tries", "improve", "risk_weight", "node_cap", "time_limit",
    "clearance", "robot_start", "out" (a plan file to write), "force", "tree"; each answer
    is one line: `pushlog plan --json`'s fields with "id" and "ok", or "error" (one line,
    and the server goes on). It ends at the end of its input (or on SIGINT/SIGTERM with
    --socket). From Python: pushlog.api.PlanService.

    \b
    Examples:
      pushlog serve --library libs/chair --map datasets/maps/small_room.yaml
      echo '{"id": 1, "start": [1.5, 1.5, 0], "goal": [4.2, 2, 1]}' | \\
          pushlog serve --library libs/chair --map datasets/maps/small_room.yaml
      pushlog serve --library libs/chair --map room.yaml --socket /tmp/pushlog.sock
    """
    from pushlog.api import PlanService  # noqa: PLC0415

    service = PlanService(library_path, map_path)
    what = f"{library_path} in {map_path}"
    if socket_path is None:
        _info(f"serving {what}: one JSON request per line on stdin, answers on stdout")
        for line in sys.stdin:
            if line.strip():
                click.echo(json.dumps(_answer_line(service, line)))
                sys.stdout.flush()
        return
    _serve_socket(service, socket_path, force=force, what=what)


def _answer_line(service: Any, line: str) -> dict[str, Any]:  # noqa: ANN401 - a PlanService
    try:
        request = json.loads(line)
    except ValueError as err:
        service.requests += 1
        return {"id": None, "ok": False, "error": f"request {service.requests}: not JSON: {err}"}
    answer: dict[str, Any] = service.answer(request)
    return answer


def _serve_socket(service: Any, path: Path, *, force: bool, what: str) -> None:  # noqa: ANN401
    """Answer JSON lines on a Unix socket until SIGINT or SIGTERM; remove the socket then."""
    import signal  # noqa: PLC0415
    import socketserver  # noqa: PLC0415
    import stat  # noqa: PLC0415

    if path.exists() or path.is_symlink():
        is_socket = stat.S_ISSOCK(path.lstat().st_mode)
        if not (force and is_socket):
            fix = "pass --force to replace it" if is_socket else "choose another --socket path"
            raise PushlogError(
                f"{path}: exists already ({'a socket' if is_socket else 'not a socket'}); {fix}"
            )
        path.unlink()

    class Handler(socketserver.StreamRequestHandler):
        def handle(self) -> None:
            for raw in self.rfile:
                line = raw.decode("utf-8", errors="replace")
                if line.strip():
                    self.wfile.write((json.dumps(_answer_line(service, line)) + "\n").encode())
                    self.wfile.flush()

    try:
        server = socketserver.UnixStreamServer(str(path), Handler)
    except OSError as err:
        raise PushlogError(
            f"{path}: cannot listen there: {err.strerror}; choose another --socket"
        ) from err

    def stop(_signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    _info(f"serving {what} on {path}: one JSON request per line, one answer per line")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        _info(f"stopped after {service.requests} requests")
    finally:
        server.server_close()
        path.unlink(missing_ok=True)
