"""One tick at the log rate, for the recorder and the executor alike, and its log.

A tick sets the robot's command, steps the physics to the next log stamp (240 Hz physics,
30 Hz log) and appends one sample (stamp, robot pose, object pose, command) to a
:class:`TickSink`. :func:`write_ticks` writes such samples and their events as the
canonical trial log (tf, ``/cmd_vel``, poses, footprint markers once a second).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Final, Protocol

import numpy as np
import numpy.typing as npt

from pushlog.io import topics
from pushlog.io.messages import MarkerSpec
from pushlog.io.writer import TrialLogWriter
from pushlog.sim.world import World
from pushlog.types import TrialEvent

LOG_RATE_HZ: Final = 30
TICK_NS: Final = 1_000_000_000 // LOG_RATE_HZ
T0_NS: Final = 1_700_000_000_000_000_000
REST_SPEED: Final = 0.005  # m/s
REST_YAW_RATE: Final = 0.01  # rad/s
REST_HOLD_S: Final = 0.5
REST_TIMEOUT_S: Final = 15.0


class TickSink(Protocol):
    """Where ticks go: four parallel lists, one entry per tick."""

    t_ns: list[int]
    robot: list[list[float]]
    obj: list[list[float]]
    command: list[list[float]]


class Ticker:
    """Drive a world tick by tick, appending each tick's sample to ``sink``.

    ``on_tick`` runs after each tick (the executor's observer and contact counter).
    """

    def __init__(
        self,
        world: World,
        sink: TickSink,
        t_ns: int,
        on_tick: Callable[[], None] | None = None,
    ) -> None:
        """Start at stamp ``t_ns``."""
        self.world = world
        self.sink = sink
        self.t_ns = t_ns
        self.on_tick = on_tick
        self.steps_per_tick = world.params.rate_hz // LOG_RATE_HZ

    def tick(self, command: npt.ArrayLike) -> None:
        """Apply ``command`` (vx, vy, ω in the robot frame) for one log period."""
        w = self.world
        w.set_command(command)
        for _ in range(self.steps_per_tick):
            w.step()
        self.t_ns += TICK_NS
        self.sink.t_ns.append(self.t_ns)
        self.sink.robot.append(w.robot_pose().tolist())
        self.sink.obj.append(w.object_pose().tolist())
        self.sink.command.append([float(v) for v in np.asarray(command)])
        if self.on_tick is not None:
            self.on_tick()

    def wait_at_rest(self) -> bool:
        """Tick with zero command until the object rests; False if not within the timeout.

        At rest: speed and yaw rate below REST_SPEED and REST_YAW_RATE for REST_HOLD_S.
        """
        hold, still = round(REST_HOLD_S * LOG_RATE_HZ), 0
        for _ in range(round(REST_TIMEOUT_S * LOG_RATE_HZ)):
            self.tick((0.0, 0.0, 0.0))
            v, w = self.world.object_speed()
            still = still + 1 if (v < REST_SPEED and w < REST_YAW_RATE) else 0
            if still >= hold:
                return True
        return False


def ticks_with_events(
    log: TrialLogWriter, t_ns: Sequence[int], events: Sequence[TrialEvent]
) -> Iterator[tuple[int, int]]:
    """Yield (index, stamp) of the ticks, writing each event before the tick it precedes.

    Events after the last tick are written when the ticks run out.
    """
    ordered = sorted(events, key=lambda e: e.t_ns)
    i_ev = 0
    for j, t in enumerate(t_ns):
        while i_ev < len(ordered) and ordered[i_ev].t_ns <= t:
            log.write_event(ordered[i_ev])
            i_ev += 1
        yield j, t
    for e in ordered[i_ev:]:
        log.write_event(e)


def write_ticks(
    log: TrialLogWriter,
    object_name: str,
    sink: TickSink,
    events: Sequence[TrialEvent],
    markers: Sequence[MarkerSpec],
) -> None:
    """Write ticks as the canonical log: tf, command, poses, and ``markers`` once a second.

    Each event is written before the first tick at or after its stamp; the events after
    the last tick at the end (:class:`TickPublisher`, all at once).
    """
    ordered = sorted(events, key=lambda e: e.t_ns)
    TickPublisher(log, object_name, sink, ordered, markers).finish()


class TickPublisher:
    """Write the ticks a sink gains, as they come, with its events: the live view's feed.

    :meth:`publish` writes every tick since the last call (the canonical topics of
    :func:`write_ticks`, markers once a second) and, before each tick, the events stamped
    up to it; the executor calls it after every tick.
    """

    def __init__(
        self,
        log: TrialLogWriter,
        object_name: str,
        sink: TickSink,
        events: Sequence[TrialEvent],
        markers: Sequence[MarkerSpec],
    ) -> None:
        """Publish ``sink``'s ticks and ``events`` (a list that grows) to ``log``."""
        self.log, self.object_name, self.sink = log, object_name, sink
        self.events, self.markers = events, list(markers)
        self.ticks = 0
        self.sent_events = 0

    def publish(self) -> None:
        """Write the ticks and events added since the last call."""
        sink, log = self.sink, self.log
        for j in range(self.ticks, len(sink.t_ns)):
            t = sink.t_ns[j]
            while self.sent_events < len(self.events) and self.events[self.sent_events].t_ns <= t:
                log.write_event(self.events[self.sent_events])
                self.sent_events += 1
            robot, obj = sink.robot[j], sink.obj[j]
            log.write_tf(
                t,
                [
                    (topics.MAP_FRAME, topics.BASE_FRAME, robot),
                    (topics.MAP_FRAME, self.object_name, obj),
                ],
            )
            log.write_command(t, sink.command[j])
            log.write_pose(topics.ROBOT_POSE, t, robot)
            log.write_pose(topics.object_pose_topic(self.object_name), t, obj)
            if j % LOG_RATE_HZ == 0:
                log.write_markers(t, self.markers)
        self.ticks = len(sink.t_ns)

    def finish(self) -> None:
        """Write what is left: the last ticks and the events after them."""
        self.publish()
        for e in self.events[self.sent_events :]:
            self.log.write_event(e)
        self.sent_events = len(self.events)
