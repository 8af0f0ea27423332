"""Live view: the canonical topics served over Foxglove's WebSocket protocol while a run runs.

``pushlog record --live`` and ``pushlog execute --live`` publish what they log — tf, poses,
``/cmd_vel``, markers, trial events — to a server of Foxglove's own SDK (``foxglove-sdk``,
the ``live`` extra), so the Foxglove app connected to ``ws://HOST:PORT`` shows the run as it
happens. Messages are the log's: ``ros2msg`` schemas and CDR, built in the same typestore
as the MCAP writer, so a panel that works on the file works live.

:class:`LiveLog` has the writer's API (:class:`~pushlog.io.writer.TrialLogWriter`), with a
server instead of a file.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections.abc import Callable, Mapping, Sequence
from types import TracebackType
from typing import Any, Self

from rosbags.typesys.store import Typestore

from pushlog.errors import PushlogError
from pushlog.io import topics
from pushlog.io.typestores import EVENT_MSGTYPE, ros2_writer_typestore
from pushlog.io.writer import TrialLogWriter

DEFAULT_PORT = 8765
# published once, last, when the run ends (its text says which): a viewer that must see
# everything reads until this message, which travels behind every other on the connection
END_TOPIC = "/pushlog/live/end"


def canonical_channels(object_name: str) -> dict[str, str]:
    """Return the topics a recording or an execution publishes, with their types."""
    return {
        topics.TF: topics.TF_MSGTYPE,
        topics.CMD_VEL: topics.TWIST_MSGTYPE,
        topics.ROBOT_POSE: topics.POSE_MSGTYPE,
        topics.object_pose_topic(object_name): topics.POSE_MSGTYPE,
        topics.MARKERS: topics.MARKERS_MSGTYPE,
        topics.EVENTS: EVENT_MSGTYPE,
    }


class _Listener:
    """Counts subscriptions per channel, so a run can wait for its viewer."""

    def __init__(self) -> None:
        self.subscribed: set[int] = set()
        self.ever: set[int] = set()
        self.changed = threading.Condition()

    def on_subscribe(self, client: Any, channel: Any) -> None:  # noqa: ANN401 - SDK types
        del client
        with self.changed:
            self.subscribed.add(int(channel.id))
            self.ever.add(int(channel.id))
            self.changed.notify_all()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:  # noqa: ANN401 - SDK types
        del client
        with self.changed:
            self.subscribed.discard(int(channel.id))
            self.changed.notify_all()


class _LiveBackend:
    """A writer backend whose topics are channels of a Foxglove WebSocket server."""

    def __init__(self, foxglove: Any, context: Any) -> None:  # noqa: ANN401 - the SDK module
        self.store: Typestore = ros2_writer_typestore()
        self._foxglove = foxglove
        self.context = context
        self.channels: dict[str, Any] = {}
        self.last_t_ns = 0

    def add_topic(self, topic: str, msgtype: str) -> None:
        text, _ = self.store.generate_msgdef(msgtype, ros_version=2)
        schema = self._foxglove.Schema(name=msgtype, encoding="ros2msg", data=text.encode())
        self.channels[topic] = self._foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self.context
        )

    def write(self, topic: str, t_ns: int, msgtype: str, message: object) -> None:
        self.channels[topic].log(bytes(self.store.serialize_cdr(message, msgtype)), log_time=t_ns)
        self.last_t_ns = max(self.last_t_ns, t_ns)

    def set_metadata(self, name: str, data: Mapping[str, str]) -> None:
        del name, data  # metadata belongs to files; the live view has the messages

    def close(self) -> None:
        for channel in self.channels.values():
            channel.close()


class LiveLog(TrialLogWriter):
    """Publish the canonical topics on a Foxglove WebSocket server (``ws://host:port``).

    The server starts when the context is entered. :meth:`advertise` announces the run's
    channels before its first message, so a viewer can subscribe to them; with ``wait`` it
    blocks until a client has subscribed to all of them, and leaving the context blocks
    until it has unsubscribed (disconnected): nothing is published to nobody, and nothing
    is cut off.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        wait: bool = False,
        name: str = "pushlog",
        announce: Callable[[str], None] | None = None,
    ) -> None:
        """Prepare a server; ``announce`` is told its address once it listens."""
        super().__init__(f"ws://{host}:{port}", fmt="mcap")
        self.host, self.port, self.wait, self.name = host, port, wait, name
        self.announce = announce
        self._foxglove: Any = None
        self._server: Any = None
        self._live: _LiveBackend | None = None
        self._ended = False
        self._listener = _Listener()

    @property
    def url(self) -> str:
        """Return the address a Foxglove client connects to."""
        return f"ws://{self.host}:{self.port}"

    def __enter__(self) -> Self:
        """Load the SDK and check the address; the server starts at :meth:`advertise`."""
        try:
            import foxglove  # noqa: PLC0415 - the optional `live` extra
        except ImportError as err:
            raise PushlogError(
                "--live needs Foxglove's SDK: pip install 'pushlog[live]' (foxglove-sdk)"
            ) from err
        if self.port != 0:  # fail before the run, not in its middle
            with socket.socket() as probe:
                try:
                    probe.bind((self.host, self.port))
                except OSError as err:
                    raise PushlogError(
                        f"{self.url}: cannot serve the live view: {err.strerror}; pass "
                        "--live-port with a free port (0: any free one)"
                    ) from err
        self._foxglove = foxglove
        self._live = _LiveBackend(foxglove, foxglove.Context())
        self._backend = self._live
        return self

    def advertise(self, channels: Mapping[str, str]) -> None:
        """Announce ``channels`` (topic -> type); with ``wait``, until a client takes them all.

        The first call starts the server with them already there: a client that connects
        then is told of every channel at once (the SDK loses a subscription sent while a
        channel is still being announced) and calls ``announce`` with the address.
        """
        live = self._live
        if live is None:
            raise RuntimeError("LiveLog.advertise outside its 'with' block")
        channels = {**channels, END_TOPIC: topics.STRING_MSGTYPE}  # advertised from the start
        for topic, msgtype in channels.items():
            if topic not in self._topics:
                live.add_topic(topic, msgtype)
                self._topics[topic] = msgtype
        if self._server is None:
            self._start(live)
        if self.wait:
            want = {int(live.channels[topic].id()) for topic in channels}
            _wait_until(self._listener.changed, lambda: want <= self._listener.subscribed)

    def _start(self, live: _LiveBackend) -> None:
        try:
            self._server = self._foxglove.start_server(
                name=self.name,
                host=self.host,
                port=self.port,
                context=live.context,
                server_listener=self._listener,
            )
        except Exception as err:  # the SDK raises its own error type for a taken port
            raise PushlogError(
                f"{self.url}: cannot serve the live view: {err}; pass --live-port with a free "
                "port (0: any free one)"
            ) from err
        self.port = int(self._server.port)
        if self.announce is not None:
            self.announce(self.url)

    def end(self, text: str) -> None:
        """Publish the end of the run on :data:`END_TOPIC` (once) and as a server status.

        The message goes out behind every message published before it.
        """
        if self._live is None or self._ended:
            return
        self._ended = True
        stamp = self._live.last_t_ns
        self.write_message(END_TOPIC, topics.STRING_MSGTYPE, stamp, _end_message(self.store, text))
        if self._server is not None:
            level = self._foxglove.StatusLevel.Info
            with contextlib.suppress(Exception):
                self._server.publish_status(text, level, id="pushlog-end")

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Say the run ended, wait for the viewer to leave (with ``wait``), stop the server."""
        if self._live is not None and exc is None:
            with contextlib.suppress(Exception):
                self.end(f"{self.name}: the run ended")
        if self.wait and exc is None and self._listener.ever:
            _wait_until(self._listener.changed, lambda: not self._listener.subscribed)
        if self._backend is not None:
            with contextlib.suppress(Exception):
                self._backend.close()
        if self._server is not None:
            self._server.stop()
        self._backend = self._live = None


def _end_message(store: Typestore, text: str) -> object:
    return store.types[topics.STRING_MSGTYPE](data=text)


def _wait_until(changed: threading.Condition, done: Callable[[], bool]) -> None:
    """Wait on ``changed`` until ``done()``, waking every 0.2 s so that Ctrl-C stops it.

    A signal can land on one of the server's own threads; the main thread, blocked in a
    wait with no timeout, would then never run Python's handler (the SIGINT a test sends
    hung `record --live-wait` now and then). Waking to look again lets it run.
    """
    with changed:
        while not done():
            changed.wait(timeout=0.2)


def serve_note(url: str, what: str, *, wait: bool) -> str:
    """Return the line that tells the user where to connect."""
    waiting = "; waiting for a client to subscribe" if wait else ""
    return f"live {what}: open Foxglove, 'Open connection', {url}{waiting}"


__all__: Sequence[str] = ("DEFAULT_PORT", "LiveLog", "canonical_channels", "serve_note")
