"""A recording session: configurations × schedule, run trial by trial, resumable.

The session's state (configurations, schedule, the world's snapshot, the noise stream)
is saved after every trial into the partial directory next to the output, so that
``pushlog record --resume`` continues bit-identically.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.errors import PushlogError
from pushlog.io.atomic import atomic_path, fit_name
from pushlog.sim.configurations import (
    PushConfiguration,
    load_configurations,
    random_configurations,
)
from pushlog.sim.params import RecordParams
from pushlog.sim.ticks import (
    T0_NS,
)
from pushlog.sim.trial import Snapshot, TrialRecord, run_trial
from pushlog.sim.world import World, WorldParams
from pushlog.stages.schedule import hash_probe_schedule

FloatArray = npt.NDArray[np.float64]


FORMAT_VERSION: Final = 1


# ----------------------------------------------------------------------------------------
# A session: configurations × schedule, resumable


def atomic_json(path: Path, data: Any) -> None:  # noqa: ANN401
    """Write JSON to ``path`` atomically."""
    with atomic_path(path, overwrite=True) as tmp:
        tmp.write_text(json.dumps(data, sort_keys=True))


@dataclass
class Session:
    """State of a recording between trials (saved after every trial in ``OUT.partial/``)."""

    params: RecordParams
    configurations: list[PushConfiguration]
    order: list[int]
    snapshot: Snapshot
    rng_state: dict[str, Any]
    done: int = 0

    def to_json(self) -> dict[str, Any]:
        """Return the session as JSON-ready data."""
        return {
            "format_version": FORMAT_VERSION,
            "pushlog_version": pushlog.__version__,
            "params": asdict(self.params),
            "configurations": [asdict(c) for c in self.configurations],
            "order": self.order,
            "snapshot": asdict(self.snapshot),
            "rng_state": self.rng_state,
            "done": self.done,
        }

    @staticmethod
    def from_json(d: dict[str, Any]) -> Session:
        """Rebuild a session saved by :meth:`to_json`."""
        p = dict(d["params"])
        p["duration_range"] = tuple(p["duration_range"])
        p["gap_range"] = tuple(p["gap_range"])
        configs = []
        for raw in d["configurations"]:
            c = dict(raw)
            c["robot_in_object"] = tuple(c["robot_in_object"])
            c["commands"] = tuple(tuple(x) for x in c["commands"])
            configs.append(PushConfiguration(**c))
        return Session(
            RecordParams(**p),
            configs,
            list(d["order"]),
            Snapshot(**d["snapshot"]),
            d["rng_state"],
            int(d["done"]),
        )


def partial_dir(out: Path) -> Path:
    """Return the work directory of an interrupted recording of ``out``."""
    return out.with_name(fit_name(out.name, ".partial"))


def new_session(params: RecordParams, demonstrations: Sequence[Path] = ()) -> Session:
    """Draw the configurations and the schedule; build the world once to take its rest state."""
    rng = np.random.default_rng(params.seed)
    configs = random_configurations(params, rng, params.configs)
    configs += load_configurations(demonstrations, params.configs)
    total = len(configs)
    if params.session:
        # Another session of the same configurations: its own noise, derived from the
        # run's seed and the session's number only (session 0 keeps the stream above).
        rng = np.random.default_rng([params.seed, params.session])
    order = hash_probe_schedule(total, params.trials)
    world = World(WorldParams(object_name=params.object_name, floor=params.floor))
    try:
        world.settle(1.0)
        snap = Snapshot.take(world, T0_NS)
    finally:
        world.close()
    return Session(params, configs, order, snap, dict(rng.bit_generator.state))


ProgressFn = Callable[[int, int], None]


def record_session(
    session: Session,
    work: Path,
    *,
    progress: ProgressFn | None = None,
    stop_after: int | None = None,
    on_trial: Callable[[TrialRecord], None] | None = None,
) -> Session:
    """Run the remaining trials of ``session``, saving each trial and the state atomically.

    ``stop_after`` ends the run after that many trials in this call (to test resuming);
    ``on_trial`` is called with each trial once it is saved (the live view).
    """
    work.mkdir(parents=True, exist_ok=True)
    params = session.params
    rng = np.random.default_rng()
    rng.bit_generator.state = session.rng_state
    commands = {c.config_id: c.command_profile() for c in session.configurations}
    ran = 0
    while session.done < len(session.order):
        if stop_after is not None and ran >= stop_after:
            break
        k = session.done
        config = session.configurations[session.order[k]]
        world = World(WorldParams(object_name=params.object_name, floor=params.floor))
        try:
            session.snapshot.restore(world)
            rec = run_trial(
                world, config, commands[config.config_id], k, session.snapshot.t_ns, rng, params
            )
            t_end = rec.t_ns[-1] + 1_000_000_000  # one second between trials
            snap = Snapshot.take(world, t_end)
        finally:
            world.close()
        atomic_json(work / f"trial_{k:05d}.json", rec.to_json())
        session.snapshot = snap
        session.rng_state = dict(rng.bit_generator.state)
        session.done = k + 1
        atomic_json(work / "session.json", session.to_json())
        ran += 1
        if on_trial is not None:
            on_trial(rec)
        if progress is not None:
            progress(session.done, len(session.order))
    return session


def load_session(work: Path) -> Session:
    """Load an interrupted recording's state.

    Raises:
        PushlogError: if the state is missing, damaged or of another format version.
    """
    path = work / "session.json"
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise PushlogError(
            f"{path}: cannot read the interrupted recording ({err}); remove {work} and record again"
        ) from err
    if doc.get("format_version") != FORMAT_VERSION:
        raise PushlogError(
            f"{path}: recording state of format {doc.get('format_version')}, this pushlog "
            f"reads {FORMAT_VERSION}; remove {work} and record again"
        )
    session = Session.from_json(doc)
    for k in range(session.done):
        if not (work / f"trial_{k:05d}.json").is_file():
            raise PushlogError(
                f"{work}: trial {k} is missing although the state says {session.done} are "
                f"done; remove {work} and record again"
            )
    return session
