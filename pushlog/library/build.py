"""``pushlog build-library``: from a trials dataset to a sequence library (pure stages).

Per configuration, in dataset order: its first trial becomes the sequence (every frame,
with keyframes every k-th frame and the last); every trial's final pose ℘O is tested for
being an outlier (robust z over the configuration's trials; against the stored statistics
when updating) and, if not, updates the statistics with the Welford recursion; then the
reliability filter keeps or drops the sequence. Sequences are numbered in order of
configuration and grouped in batches of ``batch_size`` (m) for the proficiency evaluation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.errors import PushlogError
from pushlog.stages.params import ReliabilityParams
from pushlog.stages.stats import (
    EMPTY,
    OutlierParams,
    mad_outliers,
    mahalanobis2,
    merge,
    reliability,
    welford,
)
from pushlog.stages.trials import ClusterParams, same_configuration
from pushlog.types import FloatArray, IntArray, Sequence
from pushlog.types.library import EXECUTED, RECORDED, Library, LibrarySequence, TrialOutcome
from pushlog.types.trials import TrialFrames, TrialsDataset


@dataclass(frozen=True, slots=True)
class KeyframeParams:
    """Keep every ``every``-th frame and the last one (``None``: the object's default)."""

    every: int | None = None


@dataclass(frozen=True, slots=True)
class BuildParams:
    """Everything that shapes a library; stored in its manifest."""

    keyframes: KeyframeParams = field(default_factory=KeyframeParams)
    reliability: ReliabilityParams = field(default_factory=ReliabilityParams)
    outliers: OutlierParams = field(default_factory=OutlierParams)
    cluster: ClusterParams = field(default_factory=ClusterParams)
    batch_size: int | None = None  # None: from the recording (m), else 7


def keyframe_indices(n: int, every: int) -> IntArray:
    """Return every ``every``-th frame index of ``n`` frames, and always the last."""
    if every < 1:
        raise PushlogError(f"keyframe step must be >= 1, got {every}: pass --keyframe-every 10")
    idx = np.arange(0, n, every, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def sequence_of(trial: TrialFrames, sequence_id: int, every: int) -> Sequence:
    """Make a sequence of a trial (times relative to its first frame)."""
    return Sequence(
        sequence_id=sequence_id,
        t_ns=trial.t_ns - trial.t_ns[0],
        robot_in_object=trial.robot_in_object,
        object_in_start=trial.object_in_start,
        command=trial.command,
        keyframes=keyframe_indices(len(trial), every),
    )


def _outcomes(trials: list[TrialFrames], outliers: np.ndarray) -> tuple[TrialOutcome, ...]:
    return tuple(
        TrialOutcome(
            t.log,
            t.log_trial,
            (float(t.final[0]), float(t.final[1]), float(t.final[2])),
            not bool(o),
            "outlier: far from the other trials of its configuration" if o else "",
            t.origin,
        )
        for t, o in zip(trials, outliers, strict=True)
    )


def _merged_into(
    old: LibrarySequence, trials: list[TrialFrames], params: BuildParams
) -> LibrarySequence:
    """Merge a configuration's trials into a sequence's statistics (parallel Welford).

    Executed pushes get the rule recorded trials get: robust z among all the sequence's
    trials (its used finals and these), so that only a botched push is rejected. Other
    trials (a later recording session) are tested among themselves (robust z) and, once the
    sequence has ``min_n_mahalanobis`` trials, against its statistics (Mahalanobis d² ≤ χ²).
    The inliers' statistics are merged and the reliability filter decides again.

    Executions are not tested against the stored covariance: a library recorded with few
    trials is overconfident, and that test would reject exactly the outcomes that show it
    (measured with ``pushlog bench --rounds``: most executed pushes of a 4-trial sequence
    were rejected, and its calibration did not move).
    """
    finals = np.array([t.final for t in trials])
    if _executed(trials):
        out = _executed_outliers(old, finals, params)
    else:
        out = mad_outliers(finals, params.outliers)
        if old.stats.n >= params.outliers.min_n_mahalanobis:
            far = np.array([mahalanobis2(old.stats, f) > params.outliers.chi2_max for f in finals])
            out = out | far
    return _with_finals(old, finals, out, _outcomes(trials, out), params)


def _executed_outliers(
    old: LibrarySequence, finals: FloatArray, params: BuildParams
) -> npt.NDArray[np.bool_]:
    """Return which executed finals are outliers: robust z among all the sequence's trials."""
    used = [t.final for t in old.trials if t.used]
    both = np.vstack([np.asarray(used, dtype=np.float64).reshape(-1, 3), finals])
    return mad_outliers(both, params.outliers)[len(used) :]


def _with_finals(
    old: LibrarySequence,
    finals: FloatArray,
    out: npt.NDArray[np.bool_],
    outcomes: tuple[TrialOutcome, ...],
    params: BuildParams,
) -> LibrarySequence:
    """Return ``old`` with the inliers of ``finals`` merged; the filter decides again."""
    merged = merge(old.stats, welford(finals[~out]) if (~out).any() else EMPTY)
    kept, why = reliability(merged, params.reliability)
    return replace(old, stats=merged, kept=kept, reason=why, trials=old.trials + outcomes)


def merge_executed_push(
    old: LibrarySequence, final: npt.ArrayLike, params: BuildParams, log: str = ""
) -> LibrarySequence:
    """Merge one executed push's final pose (in its start frame) into its sequence.

    The rule of ``build-library --update`` for executions, one push at a time (what a
    running execution does with its working copy of the library): an outlier by robust z
    among the sequence's trials is recorded but not merged; the filter decides again, so a
    push whose outcomes spread too far stops being kept.
    """
    finals = np.asarray(final, dtype=np.float64).reshape(1, 3)
    out = _executed_outliers(old, finals, params)
    f = finals[0]
    outcome = TrialOutcome(
        log,
        -1,
        (float(f[0]), float(f[1]), float(f[2])),
        not bool(out[0]),
        "outlier: far from the other trials of its configuration" if out[0] else "",
        EXECUTED,
    )
    return _with_finals(old, finals, out, (outcome,), params)


def _new_sequence(
    trials: list[TrialFrames], sequence_id: int, batch: int, every: int, params: BuildParams
) -> LibrarySequence:
    """Make a new sequence of a configuration's trials (its first trial's frames)."""
    finals = np.array([t.final for t in trials])
    out = mad_outliers(finals, params.outliers)
    stats = welford(finals[~out])
    kept, why = reliability(stats, params.reliability)
    first = trials[0]
    return LibrarySequence(
        sequence=sequence_of(first, sequence_id, every),
        stats=stats,
        kept=kept,
        reason=why,
        batch=batch,
        source_log=first.log,
        source_configuration=first.source_configuration,
        source_trial=first.log_trial,
        trials=_outcomes(trials, out),
    )


def _executed(trials: list[TrialFrames]) -> bool:
    return all(t.origin == EXECUTED for t in trials)


def _group(ds: TrialsDataset) -> list[list[TrialFrames]]:
    groups: dict[int, list[TrialFrames]] = {}
    for t, c in zip(ds.trials, ds.configurations, strict=True):
        groups.setdefault(c, []).append(t)
    return [groups[c] for c in sorted(groups)]


def _source(ds: TrialsDataset) -> dict[str, object]:
    return {
        "kind": "trials",
        "path": ds.source,
        "sha256": ds.source_sha256,
        "logs": [asdict(r) for r in ds.logs],
    }


def build_library(ds: TrialsDataset, params: BuildParams) -> Library:
    """Build a library from a trials dataset.

    Raises:
        PushlogError: if the dataset has no kept trial or no object information.
    """
    if not ds.trials:
        reasons = sorted({d.reason for d in ds.dropped})
        raise PushlogError(
            f"the trials dataset has no usable trial (dropped: {reasons or 'none'}); record "
            "more trials or check the topic map with `pushlog info`"
        )
    if ds.obj is None or not ds.obj.object_footprint:
        raise PushlogError(
            "the trials dataset does not say the object's footprint; ingest logs of a known "
            "object (--object chair|cart|trolley) or of `pushlog record`"
        )
    every = params.keyframes.every or ds.obj.keyframe_every
    batch = params.batch_size or ds.obj.batch_size
    sequences: list[LibrarySequence] = []
    for trials in _group(ds):
        if _executed(trials):  # an execution's pushes of a sequence: merge into it
            first = trials[0]
            match = _matching(sequences, first.robot_in_object[0], first.command, params)
            if match is not None:
                sequences[match] = _merged_into(sequences[match], trials, params)
                continue
        k = len(sequences)
        sequences.append(_new_sequence(trials, k, k // batch, every, params))
    return Library(
        object_name=ds.obj.name,
        object_footprint=np.asarray(ds.obj.object_footprint, dtype=np.float64),
        robot_footprint=np.asarray(ds.obj.robot_footprint, dtype=np.float64),
        keyframe_every=every,
        batch_size=batch,
        sequences=tuple(sequences),
        params={"build": asdict(params), "ingest": ds.params},
        sources=(_source(ds),),
        pushlog_version=pushlog.__version__,
    )


def _matching(
    sequences: list[LibrarySequence],
    robot_in_object0: FloatArray,
    command: FloatArray,
    params: BuildParams,
) -> int | None:
    """Return the index of the sequence a push of this start and commands belongs to."""
    return next(
        (
            i
            for i, s in enumerate(sequences)
            if same_configuration(
                s.sequence.robot_in_object[0],
                s.sequence.command,
                robot_in_object0,
                command,
                params.cluster,
            )
        ),
        None,
    )


def _next_ids(sequences: list[LibrarySequence]) -> tuple[int, int]:
    """Return the next free sequence id and batch number."""
    next_id = max((s.sequence_id for s in sequences), default=-1) + 1
    next_batch = max((s.batch for s in sequences), default=-1) + 1
    return next_id, next_batch


def trial_origins(lib: Library) -> dict[str, dict[str, int]]:
    """Count a library's trials by origin: trials, sequences with one, outliers."""
    out = {}
    for origin in (RECORDED, EXECUTED):
        seqs = [[t for t in s.trials if t.origin == origin] for s in lib.sequences]
        out[origin] = {
            "trials": sum(len(ts) for ts in seqs),
            "sequences": sum(1 for ts in seqs if ts),
            "outliers": sum(1 for ts in seqs for t in ts if not t.used),
        }
    return out


def _check_update(lib: Library, ds: TrialsDataset) -> None:
    """Refuse trials of another object, or executions made with another library."""
    if ds.obj is not None and ds.obj.name != lib.object_name:
        raise PushlogError(
            f"the trials are of {ds.obj.name!r}, the library of {lib.object_name!r}; "
            "update a library with trials of its own object"
        )
    ident = lib.content_id()
    others = sorted({t.library for t in ds.trials if t.origin == EXECUTED} - {ident})
    if others:
        raise PushlogError(
            f"the trials hold executions made with library {others[0]}, not this one "
            f"({ident}); update the library those executions used (`pushlog info` on the "
            "execution log names it), once"
        )


def update_library(lib: Library, ds: TrialsDataset, params: BuildParams) -> Library:
    """Merge new trials into a library without its old trials (parallel Welford).

    An execution's pushes attributed to a sequence (``pushlog ingest`` of an execution log
    of this library) merge into that sequence. Any other configuration whose first trial
    matches a sequence (initial robot-in-object pose and command profile within the
    clustering tolerances) updates it. Merged trials are tested for outliers (robust z
    among themselves; Mahalanobis against the stored statistics once n ≥ 4) and the
    inliers' statistics are merged. Others become new sequences in new batches. Updating
    with executions equals building from the recorded and executed trials at once (the
    same merge, in the same order; tested).

    Raises:
        PushlogError: if the trials are of another object, or executions of another library.
    """
    _check_update(lib, ds)
    sequences = list(lib.sequences)
    next_id, next_batch = _next_ids(sequences)
    fresh = 0
    for trials in _group(ds):
        first = trials[0]
        match = None
        if _executed(trials) and first.sequence_id >= 0:
            match = next(
                (i for i, s in enumerate(sequences) if s.sequence_id == first.sequence_id), None
            )
        if match is None:
            match = _matching(sequences, first.robot_in_object[0], first.command, params)
        if match is None:
            batch = next_batch + fresh // lib.batch_size
            sequences.append(_new_sequence(trials, next_id, batch, lib.keyframe_every, params))
            next_id += 1
            fresh += 1
            continue
        sequences[match] = _merged_into(sequences[match], trials, params)
    return replace(
        lib,
        sequences=tuple(sequences),
        sources=(*lib.sources, _source(ds)),
        pushlog_version=pushlog.__version__,
    )


def merge_libraries(libs: list[Library], params: BuildParams) -> Library:
    """Merge the libraries of independent sessions of one object (parallel Welford).

    A sequence of a later library whose first frame and command profile match one already
    in the merge (the clustering tolerances) merges its statistics into it; the others are
    appended with new ids in new batches. Each library's outliers were rejected within its
    own session; with none flagged the result equals building from all the sessions'
    trials at once (tested).

    Raises:
        PushlogError: if there is no library or they are of different objects.
    """
    if not libs:
        raise PushlogError("no library to merge; pass at least one library directory")
    base = libs[0]
    for lib in libs[1:]:
        if lib.object_name != base.object_name or not np.allclose(
            lib.object_footprint, base.object_footprint
        ):
            raise PushlogError(
                f"cannot merge a library of {lib.object_name!r} into one of "
                f"{base.object_name!r}; merge libraries of one object"
            )
    sequences = list(base.sequences)
    next_id, next_batch = _next_ids(sequences)
    fresh = 0
    for lib in libs[1:]:
        for new in lib.sequences:
            match = _matching(
                sequences, new.sequence.robot_in_object[0], new.sequence.command, params
            )
            if match is None:
                sequences.append(
                    replace(
                        new,
                        sequence=replace(new.sequence, sequence_id=next_id),
                        batch=next_batch + fresh // base.batch_size,
                    )
                )
                next_id += 1
                fresh += 1
                continue
            old = sequences[match]
            merged = merge(old.stats, new.stats)
            kept, why = reliability(merged, params.reliability)
            sequences[match] = replace(
                old, stats=merged, kept=kept, reason=why, trials=old.trials + new.trials
            )
    return replace(
        base,
        sequences=tuple(sequences),
        sources=tuple(src for lib in libs for src in lib.sources),
        params={**base.params, "merge": {"libraries": len(libs), "build": asdict(params)}},
        pushlog_version=pushlog.__version__,
    )
