"""The live view: ``record --live`` / ``execute --live`` watched by a client of Foxglove's
WebSocket protocol.

The client here is written from the protocol's specification (foxglove/ws-protocol): it
shares no code with the server (Foxglove's SDK, in Rust) or with pushlog's writer. It
subscribes to every advertised channel, decodes every message with Foxglove's
``mcap_ros2`` decoder from the channel's advertised schema, and leaves once the last
trial's end event arrives; ``--live-wait`` holds the run until it has subscribed and the
server until it has left, so the counts must equal the log file's, topic by topic.
"""

from __future__ import annotations

import json
import signal
import socket
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from websockets.sync.client import connect

from pushlog.io.reader import open_log
from pushlog.io.store.library import save_library
from pushlog.types.library import Library
from tests.conftest import reachable_goal

MAPS = Path(__file__).resolve().parents[2] / "datasets" / "maps"

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01  # binary opcode: subscription id u32, log time u64, payload


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _default_sigint() -> None:
    # a test run started in the background (a CI job, `cmd &`) ignores SIGINT, and a child
    # inherits that; Ctrl-C's KeyboardInterrupt needs the default disposition at start-up
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args: list[str]) -> tuple[subprocess.Popen[str], str]:
    """Start a pushlog command with --live-wait; return it once it says where to connect."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "pushlog.cli", *args, "--live-wait", "--live-port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,  # noqa: PLW1509 - a test's own child, before exec
    )
    assert proc.stderr is not None
    for line in proc.stderr:  # the note comes once the server listens
        if "ws://" in line:
            return proc, f"ws://127.0.0.1:{port}"
    proc.wait(timeout=60)
    pytest.fail(f"no live note; exit {proc.returncode}")


def _watch(url: str) -> tuple[Counter[str], list[str]]:
    """Subscribe to every channel as it is advertised; decode and count every message until
    the run's end message (on /pushlog/live/end); return the counts and the end's text."""
    factory = DecoderFactory()
    channels: dict[int, dict[str, object]] = {}
    decoders = {}
    counts: Counter[str] = Counter()
    with connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:  # type: ignore[arg-type]
        assert ws.subprotocol in SUBPROTOCOLS
        while True:
            frame = ws.recv(timeout=300)
            if isinstance(frame, str):
                op = json.loads(frame)
                if op["op"] == "advertise":
                    new = [ch for ch in op["channels"] if int(ch["id"]) not in channels]
                    channels.update({int(ch["id"]): ch for ch in new})
                    subs = [{"id": int(ch["id"]), "channelId": int(ch["id"])} for ch in new]
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            assert frame[0] == MESSAGE_DATA
            sub, _log_time = struct.unpack_from("<IQ", frame, 1)
            ch = channels[sub]
            if sub not in decoders:
                assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
                schema = Schema(sub, str(ch["schema"]).encode(), "ros2msg", str(ch["schemaName"]))
                decoders[sub] = factory.decoder_for("cdr", schema)
            msg = decoders[sub](frame[13:])
            counts[str(ch["topic"])] += 1
            if ch["topic"] == "/pushlog/live/end":
                return counts, [msg.data]


def _file_counts(path: Path) -> Counter[str]:
    with open_log(path) as reader:
        return Counter({t: info.count for t, info in reader.topics.items()})


def _run_live(args: list[str], out: Path) -> tuple[Counter[str], Counter[str], str, str]:
    proc, url = _start(args)
    try:
        counts, (end,) = _watch(url)
        stdout, _ = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode in (0, 8), stdout
    assert counts.pop("/pushlog/live/end") == 1
    return counts, _file_counts(out), end, stdout


def test_record_live_serves_every_message_of_the_log(tmp_path: Path) -> None:
    out = tmp_path / "chair.mcap"
    args = ["record", "--configs", "2", "--trials", "1", "--out", str(out), "--live"]
    counts, in_file, end, stdout = _run_live(args, out)
    assert set(counts) == {"/tf", "/cmd_vel", "/robot/pose", "/chair/pose", "/pushlog/markers"} | {
        "/pushlog/events"
    }
    for topic, n in counts.items():
        assert n == in_file[topic] > 0, topic  # every message of the log, live
    assert end == stdout.strip().splitlines()[0] and end.startswith(f"wrote {out}")


def test_execute_live_serves_the_map_scene_and_run(tmp_path: Path, chair: Library) -> None:
    lib = tmp_path / "lib"
    save_library(chair, lib)
    start = np.array([7.5, 7.5, 0.0])
    goal = reachable_goal(chair, start)
    out = tmp_path / "run.mcap"
    args = [
        *("execute", "--library", str(lib), "--map", str(MAPS / "empty_15x15.yaml")),
        *("--start", *map(str, start), "--goal", *map(str, goal), "--out", str(out), "--live"),
    ]
    counts, in_file, end, stdout = _run_live(args, out)
    # the run's ticks and events, the map and the scene: exactly what the log has of them
    for topic in ("/tf", "/cmd_vel", "/robot/pose", "/chair/pose", "/pushlog/events", "/map"):
        assert counts[topic] == in_file[topic] > 0, topic
    assert counts["/pushlog/execute/scene"] == 1
    assert end.split(":")[0] in ("placed", "not placed") and end.split(":")[0] in stdout


def test_interrupted_while_waiting_for_a_viewer_leaves_nothing(tmp_path: Path) -> None:
    """Ctrl-C while --live-wait waits: exit 130, no log and no partial recording to resume."""
    out = tmp_path / "chair.mcap"
    proc, _ = _start(["record", "--configs", "2", "--trials", "1", "--out", str(out), "--live"])
    try:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 130
    finally:
        proc.kill()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
