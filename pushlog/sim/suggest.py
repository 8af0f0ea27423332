"""``pushlog library suggest``: which push configurations to record next.

A straight push of the recorder is set by three things: the robot's heading in the object's
frame h (which way it pushes), the signed distance l of the object's centre from its line
of travel (how off-centre, which turns the object), and its duration T (how far). A library
covers the pushes near its sequences' (h, l, T); the outcome of a configuration far from
all of them is unknown, and it is what the library lacks. ``suggest`` proposes K:

1. **Shorter variants of the untrusted.** A sequence dropped as unreliable, or kept with a
   spread above half the reliability thresholds, was a push that coasts too much to be
   repeated: the same start with half the duration (at least the shortest candidate) is
   proposed first — dropped ones, then the widest — at most half of K.
2. **Gaps in (h, l, T).** The rest are chosen from 4000 of the recorder's own random
   configurations (its distributions of direction, offset, gap and duration, seeded) by
   greedy maximin: each time, the candidate farthest from every recorded sequence and every
   proposal so far, in the features (cos h, sin h, l / 0.12 m, (T − T_min) / (T_max − T_min)),
   with durations from half the shortest recorded (nudges) to the longest.

Each proposal says why. The output is a ``record --commands`` list file; written by hand:
the design is ours and the maximin loop is a few lines of numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.errors import PushlogError
from pushlog.sim.configurations import RecordParams, random_configurations
from pushlog.sim.ticks import LOG_RATE_HZ
from pushlog.stages.stats import ReliabilityParams
from pushlog.types.library import Library, LibrarySequence

FloatArray = npt.NDArray[np.float64]

LATERAL_SCALE = 0.12  # m: the recorder's largest lateral offset
CANDIDATES = 4000


@dataclass(frozen=True, slots=True)
class Suggestion:
    """One configuration to record, and why."""

    robot_in_object: tuple[float, float, float]
    duration_s: float
    speed: float
    why: str


def push_features(
    robot_in_object: npt.ArrayLike, duration_s: float, t_range: tuple[float, float]
) -> FloatArray:
    """Return (cos h, sin h, l / 0.12, T scaled to [0, 1]) of a straight push."""
    x, y, h = (float(v) for v in np.asarray(robot_in_object, dtype=np.float64))
    fwd = (math.cos(h), math.sin(h))
    lateral = fwd[0] * (0.0 - y) - fwd[1] * (0.0 - x)  # the centre's side of the travel line
    lo, hi = t_range
    t = 0.0 if hi <= lo else (duration_s - lo) / (hi - lo)
    return np.array([fwd[0], fwd[1], lateral / LATERAL_SCALE, t])


def _duration(q: LibrarySequence) -> float:
    on = np.flatnonzero(np.any(np.abs(q.sequence.command) > 1e-3, axis=1))
    return float(on[-1] - on[0] + 1) / LOG_RATE_HZ if on.size else 0.0


def _speed(q: LibrarySequence) -> float:
    return float(np.max(np.hypot(q.sequence.command[:, 0], q.sequence.command[:, 1])))


def suggest(
    lib: Library, k: int, seed: int = 0, reliability: ReliabilityParams | None = None
) -> list[Suggestion]:
    """Propose ``k`` configurations to record for ``lib`` (see the module docstring).

    Raises:
        PushlogError: if ``k`` < 1 or the library has no sequence.
    """
    if k < 1:
        raise PushlogError(f"cannot suggest {k} configurations; pass --n 1 or more")
    if not lib.sequences:
        raise PushlogError("the library has no sequence to start from; record some first")
    rel = reliability or ReliabilityParams()
    durations = [_duration(q) for q in lib.sequences]
    t_range = (max(0.3, 0.5 * min(durations)), max(durations))  # shorter ones too: nudges
    speed = float(np.median([_speed(q) for q in lib.sequences]))
    feats = [
        push_features(q.sequence.robot_in_object[0], d, t_range)
        for q, d in zip(lib.sequences, durations, strict=True)
    ]
    out: list[Suggestion] = []

    def wide(q: LibrarySequence) -> float:  # spread relative to the thresholds
        sd = q.stats.std
        return max(float(np.hypot(sd[0], sd[1])) / rel.max_std_xy, float(sd[2]) / rel.max_std_theta)

    untrusted = sorted(
        (
            (q, d)
            for q, d in zip(lib.sequences, durations, strict=True)
            if not q.kept or wide(q) > 0.5
        ),
        key=lambda qd: (qd[0].kept, -wide(qd[0])),  # dropped ones first, then the widest
    )
    for q, d in untrusted[: k // 2]:
        short = max(t_range[0], 0.5 * d)
        if short >= d - 1e-6:
            continue
        start = tuple(float(v) for v in q.sequence.robot_in_object[0])
        out.append(
            Suggestion(
                (start[0], start[1], start[2]),
                round(short, 3),
                round(_speed(q), 3),
                f"shorter variant of sequence {q.sequence_id} ({d:.2f} s → {short:.2f} s): "
                f"{'dropped' if not q.kept else 'kept'} with a spread at {wide(q):.0%} of the "
                "reliability thresholds",
            )
        )
        feats.append(push_features(start, short, t_range))
    params = RecordParams(object_name=lib.object_name, duration_range=t_range, speed=speed)
    candidates = random_configurations(params, np.random.default_rng(seed), CANDIDATES)
    cand = np.array([push_features(c.robot_in_object, c.duration_s, t_range) for c in candidates])
    have = np.array(feats)
    nearest = np.min(np.linalg.norm(cand[:, None, :] - have[None, :, :], axis=2), axis=1)
    near_id = np.argmin(
        np.linalg.norm(cand[:, None, :] - have[None, : len(lib.sequences), :], axis=2), axis=1
    )
    while len(out) < k:
        j = int(np.argmax(nearest))
        c = candidates[j]
        q = lib.sequences[int(near_id[j])]
        out.append(
            Suggestion(
                c.robot_in_object,
                c.duration_s,
                c.speed,
                f"gap: pushing at {math.degrees(c.robot_in_object[2]):.0f}° in the object's "
                f"frame for {c.duration_s:.2f} s, {nearest[j]:.2f} from the nearest push "
                f"recorded (sequence {q.sequence_id})",
            )
        )
        nearest = np.minimum(nearest, np.linalg.norm(cand - cand[j], axis=1))
        nearest[j] = -np.inf
    return out


def suggestions_yaml(lib: Library, suggestions: list[Suggestion], command: str) -> str:
    """Return the ``record --commands`` list file of ``suggestions``, saying what made it."""
    import pushlog  # noqa: PLC0415

    lines = [
        (
            f"# {len(suggestions)} push configurations to record for the {lib.object_name} "
            f"library {lib.content_id()}"
        ),
        f"# made by: {command} (pushlog {pushlog.__version__})",
        (
            f"# record: pushlog record --object {lib.object_name} --configs 0 --commands FILE "
            "--trials 8 --out more.mcap"
        ),
        f"object: {lib.object_name}",
        f"library: {lib.content_id()}",
        "configurations:",
    ]
    for s in suggestions:
        x, y, h = s.robot_in_object
        lines.append(
            f"  - {{robot_in_object: [{x:.6f}, {y:.6f}, {h:.6f}], duration_s: {s.duration_s}, "
            f"speed: {s.speed}}}  # {s.why}"
        )
    return "\n".join(lines) + "\n"
