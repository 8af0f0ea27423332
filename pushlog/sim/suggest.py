"""``pushlog library suggest``: which push configurations to record next.

A straight push of the recorder is set by three things: the robot's heading in the object's
frame h (which way it pushes), the signed distance l of the object's centre from its line
of travel (how off-centre, which turns the object), and its duration T (how far). A library
covers the pushes near its sequences' (h, l, T); the outcome of a configuration far from
all of them is unknown, and it is what the library lacks. ``suggest`` proposes K:

0. **Mirror twins.** A kept sequence that moves the object to one side of its x axis with
   no kept push doing the mirror image (:func:`pushlog.library.gaps.lonely_drifts`) gets
   that mirror image: start (x, −y, −θ), the same duration and speed — what ``record
   --mirror`` records for a configuration. At most half of K.
1. **Shorter variants of the untrusted.** A sequence dropped as unreliable, or kept with a
   spread above half the reliability thresholds, was a push that coasts too much to be
   repeated: the same start with half the duration (at least the shortest candidate) is
   proposed first — dropped ones, then the widest — at most half of K.
2. **Ways out, with a map.** Free object poses within 0.4 m of an obstacle where no
   sequence is achievable (the planner's own test) are where plans end "hemmed in". For
   each candidate (below) its rest pose is predicted from the library — the outcome per
   second of its pushes of similar heading and offset, kernel-weighted — and it would free
   such a pose if its robot start is free there and the object's straight path to the
   predicted rest is free with 5 cm to spare; of the first 1000 candidates, those that free
   the most poses not yet freed are proposed (greedy cover) until none frees another.
3. **Gaps in (h, l, T).** The rest are chosen from 4000 of the recorder's own random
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
import shapely

from pushlog.errors import PushlogError
from pushlog.geometry import se2
from pushlog.library.gaps import lonely_drifts
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.index import build_index
from pushlog.planning.rrt import achievable_from
from pushlog.planning.world import World
from pushlog.sim.configurations import PushConfiguration, random_configurations
from pushlog.sim.params import RecordParams
from pushlog.sim.ticks import LOG_RATE_HZ
from pushlog.stages.params import ReliabilityParams
from pushlog.types.library import Library, LibrarySequence

FloatArray = npt.NDArray[np.float64]

LATERAL_SCALE = 0.12  # m: the recorder's largest lateral offset
CANDIDATES = 4000
NEAR_M = 0.4  # m beyond the object's circumradius: "next to an obstacle"
HEMMED_SAMPLES = 400
MAP_CANDIDATES = 1000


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
    h = float(np.asarray(robot_in_object, dtype=np.float64)[2])
    lo, hi = t_range
    t = 0.0 if hi <= lo else (duration_s - lo) / (hi - lo)
    return np.array([math.cos(h), math.sin(h), _lateral(robot_in_object) / LATERAL_SCALE, t])


def _lateral(robot_in_object: npt.ArrayLike) -> float:
    """Return the signed distance of the object's centre from the push's line of travel."""
    x, y, h = (float(v) for v in np.asarray(robot_in_object, dtype=np.float64))
    return math.cos(h) * -y + math.sin(h) * x


def _duration(q: LibrarySequence) -> float:
    on = np.flatnonzero(np.any(np.abs(q.sequence.command) > 1e-3, axis=1))
    return float(on[-1] - on[0] + 1) / LOG_RATE_HZ if on.size else 0.0


def _speed(q: LibrarySequence) -> float:
    return float(np.max(np.hypot(q.sequence.command[:, 0], q.sequence.command[:, 1])))


def near_obstacle_poses(world: World, lib: Library, n: int, seed: int) -> FloatArray:
    """Draw up to ``n`` free object poses within 0.4 m of an obstacle (seeded)."""
    rng = np.random.default_rng([seed, 7])
    fp = Footprint.of(lib.object_footprint)
    checker = Checker(world.grid)
    x0, y0, x1, y1 = world.bounds
    xy = rng.uniform([x0 + 0.3, y0 + 0.3], [x1 - 0.3, y1 - 0.3], size=(20 * n, 2))
    poses = np.column_stack([xy, rng.uniform(-math.pi, math.pi, len(xy))])
    free = checker.free(fp, poses)
    near = free & (world.grid.clearance(poses[:, :2]) < fp.radius + NEAR_M)
    return np.asarray(poses[near][:n], dtype=np.float64)


def hemmed(
    world: World, lib: Library, poses: FloatArray, zeta: float = 3.0
) -> npt.NDArray[np.bool_]:
    """Return, per pose, whether no reliable sequence of ``lib`` is achievable from it.

    The planner's own test (:func:`pushlog.planning.rrt.achievable_from`, ζ = 3).
    """
    index = build_index(lib, zeta)
    object_fp, robot_fp = Footprint.of(lib.object_footprint), Footprint.of(lib.robot_footprint)
    return np.array(
        [not achievable_from(world, object_fp, robot_fp, index, p).any() for p in poses]
    )


def _predicted(lib: Library, candidates: list[PushConfiguration]) -> FloatArray:
    """Predict each candidate's final ℘O from the library (kernel regression).

    Per recorded straight push, its outcome per second of pushing in its own push frame
    (along, across, turn); a candidate gets the Gaussian-kernel average over the recorded
    pushes' heading h (σ 25°) and offset l (σ 4 cm), times its duration, turned back by h.
    """
    rec = []
    for q in lib.kept:
        start = q.sequence.robot_in_object[0]
        h = float(start[2])
        d = max(_duration(q), 1e-3)
        m = q.stats.mean
        c, s_ = math.cos(h), math.sin(h)
        lateral = _lateral(start)
        rec.append((h, lateral, (c * m[0] + s_ * m[1]) / d, (-s_ * m[0] + c * m[1]) / d, m[2] / d))
    r = np.array(rec)
    out = np.zeros((len(candidates), 3))
    for j, cfg in enumerate(candidates):
        h = cfg.robot_in_object[2]
        c, s_ = math.cos(h), math.sin(h)
        lateral = _lateral(cfg.robot_in_object)
        dh = np.angle(np.exp(1j * (r[:, 0] - h)))
        w = np.exp(-0.5 * ((dh / math.radians(25.0)) ** 2 + ((r[:, 1] - lateral) / 0.04) ** 2))
        w = w / w.sum() if w.sum() > 1e-12 else np.full(len(r), 1.0 / len(r))
        along, across, turn = (w @ r[:, 2:5]) * cfg.duration_s
        out[j] = (c * along - s_ * across, s_ * along + c * across, turn)
    return out


def _unhemming(
    world: World, lib: Library, candidates: list[PushConfiguration], k: int, seed: int
) -> tuple[list[tuple[int, int]], int]:
    """Choose up to ``k`` candidates that free the most hemmed-in poses (greedy cover).

    At each pose where the library has no achievable push, a candidate would free it if
    the robot's start is free and the object's straight path to its predicted rest (5
    poses) is free with 5 cm to spare. Returns (candidate index, poses freed).
    """
    poses = near_obstacle_poses(world, lib, HEMMED_SAMPLES, seed)
    if len(poses) == 0 or k < 1:
        return [], 0
    stuck = poses[hemmed(world, lib, poses)]
    if len(stuck) == 0:
        return [], 0
    checker = Checker(world.grid)
    grown = shapely.Polygon(np.asarray(lib.object_footprint)).buffer(0.05, join_style="mitre")
    object_fp = Footprint.of(np.asarray(grown.exterior.coords[:-1], dtype=np.float64))
    robot_fp = Footprint.of(lib.robot_footprint)
    final = _predicted(lib, candidates)
    frees = np.zeros((len(candidates), len(stuck)), dtype=bool)
    for j, cfg in enumerate(candidates):
        robot_ok = checker.free(robot_fp, se2.compose(stuck, np.array(cfg.robot_in_object)))
        path = [se2.compose(stuck, se2.interpolate(np.zeros(3), final[j], np.array([t]))[0])
                for t in (0.25, 0.5, 0.75, 1.0)]  # fmt: skip
        obj_ok = np.all([checker.free(object_fp, p) for p in path], axis=0)
        frees[j] = robot_ok & obj_ok
    chosen: list[tuple[int, int]] = []
    left = np.ones(len(stuck), dtype=bool)
    for _ in range(k):
        gain = (frees & left).sum(axis=1)
        j = int(np.argmax(gain))
        if gain[j] == 0:
            break
        chosen.append((j, int(gain[j])))
        left &= ~frees[j]
    return chosen, len(stuck)


def suggest(
    lib: Library,
    k: int,
    seed: int = 0,
    reliability: ReliabilityParams | None = None,
    world: World | None = None,
) -> list[Suggestion]:
    """Propose ``k`` configurations to record for ``lib`` (see the module docstring).

    With ``world``, the pushes that would get the object out of where it is hemmed in
    there come before the gaps.

    Raises:
        PushlogError: if ``k`` < 1 or the library has no sequence.
    """
    if k < 1:
        raise PushlogError(f"cannot suggest {k} configurations; pass --n 1 or more")
    if not lib.sequences:
        raise PushlogError("the library has no sequence to start from; record some first")
    durations = [_duration(q) for q in lib.sequences]
    t_range = (max(0.3, 0.5 * min(durations)), max(durations))  # shorter ones too: nudges
    feats = [
        push_features(q.sequence.robot_in_object[0], d, t_range)
        for q, d in zip(lib.sequences, durations, strict=True)
    ]
    out = _mirror_twins(lib, k // 2, t_range, feats)
    out += _shorter_variants(lib, k // 2, reliability or ReliabilityParams(), t_range, feats)
    speed = float(np.median([_speed(q) for q in lib.sequences]))
    params = RecordParams(object_name=lib.object_name, duration_range=t_range, speed=speed)
    candidates = random_configurations(params, np.random.default_rng(seed), CANDIDATES)
    cand = np.array([push_features(c.robot_in_object, c.duration_s, t_range) for c in candidates])
    if world is not None:
        pool = candidates[:MAP_CANDIDATES]  # the map's checks cost more per candidate
        chosen, n_stuck = _unhemming(world, lib, pool, k - len(out), seed)
        for j, freed in chosen:
            c = candidates[j]
            out.append(
                Suggestion(
                    c.robot_in_object,
                    c.duration_s,
                    c.speed,
                    f"near obstacles: pushing at {math.degrees(c.robot_in_object[2]):.0f}° for "
                    f"{c.duration_s:.2f} s would free {freed} of the {n_stuck} sampled poses "
                    "next to obstacles where no sequence of the library is achievable",
                )
            )
            feats.append(cand[j])
    return out + _gaps(lib, k - len(out), candidates, cand, np.array(feats))


def _mirror_twins(
    lib: Library, k: int, t_range: tuple[float, float], feats: list[FloatArray]
) -> list[Suggestion]:
    """Return up to ``k`` mirror twins of drifting pushes that have none (adding to ``feats``)."""
    out: list[Suggestion] = []
    for q in lonely_drifts(lib)[:k]:
        x, y, h = (round(float(v), 6) for v in q.sequence.robot_in_object[0])
        d, m = _duration(q), q.stats.mean
        out.append(
            Suggestion(
                (x, -y, -h),
                round(d, 3),
                round(_speed(q), 3),
                f"mirror twin of sequence {q.sequence_id}: it moves the object {m[1]:+.2f} m "
                f"across its axis and turns it {math.degrees(m[2]):+.0f}°, and no reliable "
                "push does the mirror image",
            )
        )
        feats.append(push_features((x, -y, -h), d, t_range))
    return out


def _shorter_variants(
    lib: Library,
    k: int,
    rel: ReliabilityParams,
    t_range: tuple[float, float],
    feats: list[FloatArray],
) -> list[Suggestion]:
    """Return up to ``k`` shorter variants of dropped or wide pushes (adding to ``feats``)."""

    def wide(q: LibrarySequence) -> float:  # spread relative to the thresholds
        sd = q.stats.std
        return max(float(np.hypot(sd[0], sd[1])) / rel.max_std_xy, float(sd[2]) / rel.max_std_theta)

    untrusted = sorted(
        ((q, _duration(q)) for q in lib.sequences if not q.kept or wide(q) > 0.5),
        key=lambda qd: (qd[0].kept, -wide(qd[0])),  # dropped ones first, then the widest
    )
    out: list[Suggestion] = []
    for q, d in untrusted[:k]:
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
    return out


def _gaps(
    lib: Library,
    k: int,
    candidates: list[PushConfiguration],
    cand: FloatArray,
    have: FloatArray,
) -> list[Suggestion]:
    """Return ``k`` candidates, each the farthest from the pushes had and chosen so far."""
    nearest = np.min(np.linalg.norm(cand[:, None, :] - have[None, :, :], axis=2), axis=1)
    near_id = np.argmin(
        np.linalg.norm(cand[:, None, :] - have[None, : len(lib.sequences), :], axis=2), axis=1
    )
    out: list[Suggestion] = []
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
