"""Mirrored twins of a symmetric object's pushes (pushlog.library.mirror)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from pushlog.library.mirror import (
    mirror_sequence,
    planning_library,
    symmetric_object,
    with_mirrored_twins,
)
from pushlog.planning.params import PlanParams
from pushlog.types import OutcomeStats
from pushlog.types.library import TWIN_ID_OFFSET, Library, LibrarySequence


def _correlated(library: Library) -> LibrarySequence:
    """The library's first kept push, its outcome spread given correlated terms (n = 8)."""
    q = library.kept[0]
    cov = np.array([[0.004, 0.0015, 0.002], [0.0015, 0.003, -0.001], [0.002, -0.001, 0.01]])
    stats = OutcomeStats(8, np.array([0.45, 0.12, 0.3]), cov * 7)
    return dataclasses.replace(q, stats=stats)


def test_a_twin_is_the_push_reflected_across_the_object_x_axis(library: Library) -> None:
    """Oracle: the recorded arrays with y and θ negated by hand, and the spread of samples
    drawn from the recorded outcome, reflected one by one (numpy, not the code's M Σ M)."""
    q = _correlated(library)
    twin = mirror_sequence(q)
    s, t = q.sequence, twin.sequence
    assert t.sequence_id == TWIN_ID_OFFSET + s.sequence_id
    for attr in ("robot_in_object", "object_in_start", "command"):
        want = getattr(s, attr).copy()
        want[:, 1:] *= -1.0
        assert np.array_equal(getattr(t, attr), want), attr
    assert np.array_equal(t.t_ns, s.t_ns) and np.array_equal(t.keyframes, s.keyframes)
    assert np.allclose(twin.stats.mean, [0.45, -0.12, -0.3])
    rng = np.random.default_rng(3)
    draws = rng.multivariate_normal(q.stats.mean, q.stats.covariance, 200_000)
    draws[:, 1:] *= -1.0
    assert np.allclose(twin.stats.covariance, np.cov(draws.T), atol=2e-4)
    # the x–y and x–θ terms change sign, y–θ keeps it
    c, r = twin.stats.covariance, q.stats.covariance
    assert c[0, 1] == -r[0, 1] and c[0, 2] == -r[0, 2] and c[1, 2] == r[1, 2]
    assert twin.stats.n == q.stats.n and twin.kept == q.kept
    assert [tr.final for tr in twin.trials] == [
        (f[0], -f[1], -f[2]) for f in (tr.final for tr in q.trials)
    ]


def _one_sided(library: Library) -> Library:
    """The synthetic library without its pushes that turn clockwise (mean ω < 0)."""
    return dataclasses.replace(
        library,
        sequences=tuple(q for q in library.sequences if q.sequence.command[:, 2].mean() >= 0),
    )


def test_twins_only_for_pushes_whose_mirror_image_is_not_recorded(library: Library) -> None:
    """The synthetic library turns both ways from one start: no twin is missing. Without
    its clockwise pushes, each anticlockwise one gets its twin and the straight ones
    (their own mirror image) none; a library of twins gets none more."""
    assert with_mirrored_twins(library) is library
    one = _one_sided(library)
    out = with_mirrored_twins(one)
    turning = {q.sequence_id for q in one.kept if q.sequence.command[:, 2].mean() > 0}
    added = {q.sequence_id for q in out.sequences} - {q.sequence_id for q in one.sequences}
    assert len(turning) == 4
    assert added == {TWIN_ID_OFFSET + i for i in turning}
    assert with_mirrored_twins(out) is out
    # each twin's outcome is about its recorded counterpart's (the pushes dropped above)
    recorded = {q.sequence_id: q for q in library.kept}
    for q in out.kept:
        if q.sequence_id in added:
            (match,) = [
                r for r in recorded.values()
                if r.sequence.command[:, 2].mean() < 0
                and np.allclose(r.sequence.command.mean(axis=0), q.sequence.command.mean(axis=0))
                and len(r.sequence.t_ns) == len(q.sequence.t_ns)
            ]  # fmt: skip
            assert np.allclose(q.stats.mean, match.stats.mean, atol=0.03)


def test_planning_library_adds_twins_when_asked_and_only_for_a_symmetric_object(
    library: Library,
) -> None:
    one = _one_sided(library)
    assert symmetric_object(one)  # the chair: parts, casters and footprint
    assert planning_library(one, mirror_twins=False) is one
    assert PlanParams().mirror_twins  # on by default
    assert len(planning_library(one, PlanParams().mirror_twins).kept) == len(one.kept) + 4
    lopsided = dataclasses.replace(
        one,
        object_name="lopsided",
        object_footprint=np.array([[0.3, 0.3], [-0.3, 0.3], [-0.3, -0.1], [0.3, -0.1]]),
    )
    assert not symmetric_object(lopsided)
    assert planning_library(lopsided, mirror_twins=True) is lopsided


def _pair(library: Library) -> tuple[LibrarySequence, LibrarySequence]:
    """The synthetic library's shorter anticlockwise push and its recorded mirror image."""
    short = min(len(q.sequence.t_ns) for q in library.kept)
    (a,) = [
        q for q in library.kept
        if len(q.sequence.t_ns) == short and 0.25 < q.sequence.command[:, 2].mean() < 0.4
    ]  # fmt: skip
    (b,) = [
        q for q in library.kept
        if len(q.sequence.t_ns) == short and -0.4 < q.sequence.command[:, 2].mean() < -0.25
    ]  # fmt: skip
    return a, b


def _edited(q: LibrarySequence, start: tuple[float, float, float] = (0, 0, 0),
            command: tuple[float, float, float] = (0, 0, 0), frames: int = 0) -> LibrarySequence:  # fmt: skip
    """``q`` with its first robot pose moved by ``start``, ``command`` added to every command
    and the last ``frames`` frames dropped (built by hand: the oracle of the twin rule)."""
    s = q.sequence
    n = len(s.t_ns) - frames
    rio = s.robot_in_object[:n].copy()
    rio[0] += start
    seq = dataclasses.replace(
        s,
        t_ns=s.t_ns[:n],
        robot_in_object=rio,
        object_in_start=s.object_in_start[:n],
        command=s.command[:n] + np.array(command),
        keyframes=np.arange(n, dtype=np.int64),
    )
    return dataclasses.replace(q, sequence=seq)


@pytest.mark.parametrize(
    ("edit", "twin"),
    [
        ({"start": (0.04, 0.0, 0.0)}, True),
        ({"start": (0.06, 0.0, 0.0)}, False),
        ({"start": (0.0, 0.04, 0.0)}, True),
        ({"start": (0.0, -0.06, 0.0)}, False),
        ({"start": (0.03, 0.03, 0.0)}, True),  # 4.2 cm
        ({"start": (0.04, 0.04, 0.0)}, False),  # 5.7 cm: the distance, not each axis
        ({"start": (0.0, 0.0, math.radians(9.0))}, True),
        ({"start": (0.0, 0.0, -math.radians(11.0))}, False),
        ({"frames": 4}, True),  # 51 frames → 47: within 10 %
        ({"frames": 6}, False),
        ({"command": (0.04, 0.0, 0.0)}, True),
        ({"command": (0.06, 0.0, 0.0)}, False),
        ({"command": (0.0, 0.04, 0.0)}, True),
        ({"command": (0.0, -0.06, 0.0)}, False),
        ({"command": (0.0, 0.0, 0.09)}, True),
        ({"command": (0.0, 0.0, -0.11)}, False),
    ],
)
def test_a_recorded_push_is_a_twin_within_the_rule_s_bounds(
    library: Library, edit: dict[str, Any], twin: bool
) -> None:
    """The clockwise push, edited by hand on one side of each bound of the twin rule (5 cm
    of start, 10°, ± 10 % of the frames, 5 cm/s, 5 cm/s, 0.1 rad/s of mean command): within,
    the anticlockwise push has its twin and gets none; beyond, it gets one."""
    a, b = _pair(library)
    lib = dataclasses.replace(library, sequences=(a, _edited(b, **edit)))
    out = with_mirrored_twins(lib)
    assert (out is lib) is twin
    if not twin:  # each of the two gets its own twin now
        added = {q.sequence_id: q for q in out.sequences if q.sequence_id >= TWIN_ID_OFFSET}
        assert set(added) == {TWIN_ID_OFFSET + a.sequence_id, TWIN_ID_OFFSET + b.sequence_id}
        mine = added[TWIN_ID_OFFSET + a.sequence_id]
        assert mine.reason == f"mirror image of sequence {a.sequence_id}"


def test_an_object_pushlog_does_not_ship_is_judged_by_its_footprint(library: Library) -> None:
    """A library of an object outside pushlog's models: a footprint symmetric about the x
    axis has twins, one that is not has none (the chair's own footprint, renamed)."""
    renamed = dataclasses.replace(_one_sided(library), object_name="my_trolley")
    assert symmetric_object(renamed)
    assert len(planning_library(renamed, mirror_twins=True).kept) == len(renamed.kept) + 4
    fp = renamed.object_footprint.copy()
    fp[fp[:, 1] > 0, 1] *= 1.5  # wider on its left
    assert not symmetric_object(dataclasses.replace(renamed, object_footprint=fp))


def test_off_axis_twins_are_found_past_a_push_that_is_not_one(library: Library) -> None:
    """Both pushes of a pair started 10 cm to their side and turned 0.3 rad, each the
    other's mirror image (hand-edited): a twin, found after the push itself fails the rule;
    the same edit on one side only is none."""
    a, b = _pair(library)
    a2, b2 = _edited(a, start=(0.0, 0.1, 0.3)), _edited(b, start=(0.0, -0.1, -0.3))
    lib = dataclasses.replace(library, sequences=(a2, b2))
    assert with_mirrored_twins(lib) is lib
    lopsided = dataclasses.replace(library, sequences=(a2, _edited(b, start=(0.0, 0.1, 0.3))))
    assert with_mirrored_twins(lopsided) is not lopsided


def test_a_shipped_object_is_judged_by_its_model_not_the_footprint_it_carries(
    library: Library,
) -> None:
    """The chair (its model: symmetric) with a lopsided footprint in its library still has
    twins; the same footprint under a name pushlog does not ship has none."""
    fp = library.object_footprint.copy()
    fp[fp[:, 1] > 0, 1] *= 1.5
    odd = dataclasses.replace(library, object_footprint=fp)
    assert symmetric_object(odd)
    assert not symmetric_object(dataclasses.replace(odd, object_name="my_chair"))


def test_ten_percent_more_or_fewer_frames_is_still_a_twin(library: Library) -> None:
    """50 frames against 45 (hand-trimmed): 5 frames is 10 % of the 50-frame push, the
    rule's bound, so it has its twin; for the 45-frame one it is more than 10 %: it has none."""
    a, b = _pair(library)
    lib = dataclasses.replace(library, sequences=(_edited(a, frames=1), _edited(b, frames=6)))
    assert len(lib.sequences[0].sequence.t_ns) == 50 and len(lib.sequences[1].sequence.t_ns) == 45
    ids = {q.sequence_id for q in with_mirrored_twins(lib).sequences}
    assert TWIN_ID_OFFSET + a.sequence_id not in ids
    assert TWIN_ID_OFFSET + b.sequence_id in ids


def test_twins_do_not_change_the_library_s_identity(library: Library) -> None:
    """An execution names the library by its content id: the one on disk, twins or not (so
    that `build-library --update` takes the execution); any recorded change still shows."""
    one = _one_sided(library)
    twins = with_mirrored_twins(one)
    assert twins is not one
    assert twins.content_id() == one.content_id()
    q = one.sequences[0]
    moved = dataclasses.replace(
        one, sequences=(dataclasses.replace(q, kept=not q.kept), *one.sequences[1:])
    )
    assert moved.content_id() != one.content_id()


def test_a_twin_is_labelled_as_its_push_mirrored() -> None:
    from pushlog.types.library import TWIN_ID_OFFSET, sequence_label

    assert sequence_label(7) == "7"
    assert sequence_label(TWIN_ID_OFFSET + 7) == "7 mirrored"
    assert sequence_label(TWIN_ID_OFFSET - 1) == str(TWIN_ID_OFFSET - 1)
    assert sequence_label(TWIN_ID_OFFSET) == "0 mirrored"
