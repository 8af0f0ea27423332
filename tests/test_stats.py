import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pushlog.geometry.se2 import wrap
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
from pushlog.types import OutcomeStats

finite = st.floats(-5, 5, allow_nan=False)
samples = st.integers(2, 30).flatmap(lambda n: arrays(np.float64, (n, 3), elements=finite))


def small_headings(x: np.ndarray) -> np.ndarray:
    y = x.copy()
    y[:, 2] = y[:, 2] * 0.3  # within ±1.5 rad of 0: no wrap ambiguity
    return y


@given(samples)
def test_welford_equals_numpy(x: np.ndarray) -> None:
    x = small_headings(x)
    s = welford(x)
    assert s.n == len(x)
    assert np.allclose(s.mean, x.mean(axis=0), atol=1e-9)
    assert np.allclose(s.covariance, np.cov(x.T, ddof=1), atol=1e-9)


@settings(max_examples=60)
@given(samples, st.integers(1, 29))
def test_split_and_merge_equals_whole(x: np.ndarray, cut: int) -> None:
    x = small_headings(x)
    cut = min(cut, len(x) - 1)
    m = merge(welford(x[:cut]), welford(x[cut:]))
    whole = welford(x)
    assert m.n == whole.n
    assert np.allclose(m.mean, whole.mean, atol=1e-9)
    assert np.allclose(m.m2, whole.m2, atol=1e-8)
    assert merge(EMPTY, whole) is whole and merge(whole, EMPTY) is whole


@given(st.lists(st.floats(-0.3, 0.3), min_size=2, max_size=20), st.floats(-math.pi, math.pi))
def test_angles_near_pi_are_safe(offsets: list[float], centre: float) -> None:
    th = wrap(np.pi + np.array(offsets) + centre * 0)  # headings straddling ±π
    x = np.column_stack([np.zeros_like(th), np.zeros_like(th), th])
    s = welford(x)
    unwrapped = np.pi + np.array(offsets)
    assert abs(float(wrap(s.mean[2] - unwrapped.mean()))) < 1e-9
    assert np.isclose(s.covariance[2, 2], np.var(unwrapped, ddof=1), atol=1e-9)


def test_reliability_thresholds() -> None:
    p = ReliabilityParams()

    def stats_with_std(sx: float, st_: float) -> OutcomeStats:
        return OutcomeStats(5, np.array([0.5, 0.0, 0.0]), np.diag([sx**2, 0.0, st_**2]) * 4)

    assert reliability(stats_with_std(0.19, 0.3), p)[0]
    kept, why = reliability(stats_with_std(0.21, 0.1), p)
    assert not kept and "position std 0.210 m > 0.200 m" in why
    kept, why = reliability(stats_with_std(0.05, math.pi / 9 + 0.01), p)
    assert not kept and "heading std" in why
    kept, why = reliability(welford(np.zeros((1, 3))), p)
    assert not kept and "only 1 trial" in why


def test_mad_flags_a_botched_trial(rng: np.random.Generator) -> None:
    x = np.column_stack(
        [rng.normal(1.0, 0.03, 8), rng.normal(0.0, 0.03, 8), rng.normal(0.5, 0.03, 8)]
    )
    x[5] = [1.6, 0.0, 0.5]  # the object hit something
    out = mad_outliers(x, OutlierParams())
    assert out.tolist() == [k == 5 for k in range(8)]
    assert not mad_outliers(x[:3], OutlierParams()).any()  # too few to judge


def test_mahalanobis_against_stored(rng: np.random.Generator) -> None:
    x = rng.normal(0, 0.05, size=(20, 3))
    s = welford(x)
    assert mahalanobis2(s, s.mean) < 1e-12
    assert mahalanobis2(s, s.mean + np.array([0.5, 0, 0])) > OutlierParams().chi2_max


@pytest.mark.parametrize(
    ("std", "n", "kept", "reason"),
    [
        ((0.199, 0.199, math.pi / 9 - 1e-3), 5, True, "reliable"),
        ((0.201, 0.05, 0.05), 5, False, "position std 0.201 m"),
        ((0.05, 0.201, 0.05), 5, False, "position std 0.201 m"),
        ((0.05, 0.05, math.pi / 9 + 1e-3), 5, False, "heading std 20.1°"),
        ((0.05, 0.05, 0.05), 1, False, "only 1 trial"),
        ((0.05, 0.05, 0.05), 2, True, "reliable"),
        ((0.05, 0.05, math.pi / 9), 5, True, "reliable"),
        ((0.2, 0.2, 0.05), 5, True, "reliable"),
    ],
)
def test_each_reliability_filter_alone_rejects_its_sequence(
    std: tuple[float, float, float], n: int, kept: bool, reason: str
) -> None:
    """A hand-built sequence that only one filter (x, y, θ spread, the trial count) rejects."""
    cov = np.diag(np.square(std)) if n >= 2 else np.zeros((3, 3))
    stats = OutcomeStats(n, np.array([0.5, 0.0, 0.0]), cov * max(n - 1, 0))
    ok, why = reliability(stats, ReliabilityParams())
    assert ok is kept and reason in why


@pytest.mark.parametrize(
    ("mean", "kept"),
    [
        ((0.049, 0.0, 0.0), False),
        ((0.0, -0.049, math.radians(4.9)), False),
        ((0.0353, 0.0353, 0.0), False),  # 0.0499 m along the diagonal
        ((0.0355, 0.0355, 0.0), True),  # 0.0502 m
        ((0.051, 0.0, 0.0), True),
        ((0.0, 0.0, math.radians(5.1)), True),  # a turn on the spot is a move
        ((0.0, 0.0, -math.radians(5.1)), True),
    ],
)
def test_a_push_that_moves_the_object_under_5_cm_and_5_degrees_is_no_move(
    mean: tuple[float, float, float], kept: bool
) -> None:
    stats = OutcomeStats(8, np.array(mean), np.diag([0.003**2] * 3) * 7)
    ok, why = reliability(stats, ReliabilityParams())
    assert ok is kept, why
    assert ("no move" in why) is not kept


def _mad_oracle(x: np.ndarray, p: OutlierParams) -> np.ndarray:
    """The robust z of each coordinate from scipy's MAD (normal scale), floored as the
    parameters say; a trial is out if any z > z_max. Headings away from ±π: no wrapping."""
    from scipy.stats import median_abs_deviation

    med = np.median(x, axis=0)
    mad = median_abs_deviation(x, axis=0, scale="normal")
    scale = np.maximum(mad, [p.min_scale_xy, p.min_scale_xy, p.min_scale_theta])
    out: np.ndarray = (np.abs(x - med) / scale > p.z_max).any(axis=1)
    return out


def test_mad_outliers_are_scipy_s_per_coordinate_and_turn_with_the_headings() -> None:
    """300 heavy-tailed batches of 5–12 trials, each coordinate with its own spread (above
    the floors, so the MAD decides): the mask is the one from scipy's MAD, coordinate by
    coordinate, and the same with every heading turned by a constant (the batch then
    straddles ±π for some turns)."""
    p = OutlierParams()
    rng = np.random.default_rng(7)
    flagged = 0
    for _ in range(300):
        k = int(rng.integers(5, 13))
        spread = np.array([0.3, 0.08, 0.25])  # x, y (m), heading (rad): each its own
        x = rng.standard_t(2.0, size=(k, 3)) * spread + [1.0, -0.5, 0.1]
        x[:, 2] = np.clip(x[:, 2], -2.5, 2.5)  # away from ±π for the oracle
        expected = _mad_oracle(x, p)
        flagged += int(expected.sum())
        assert mad_outliers(x, p).tolist() == expected.tolist()
        for turn in (math.pi, -2.0, 2.9):
            turned = x.copy()
            turned[:, 2] = wrap(x[:, 2] + turn)
            assert mad_outliers(turned, p).tolist() == expected.tolist(), turn
    assert 100 < flagged < 1500  # outliers in most batches, not everywhere


def test_a_trial_out_in_y_alone_is_an_outlier_and_the_batch_size_is_the_bound() -> None:
    """Five trials (the smallest batch judged) with one 0.5 m off in y only: out; four
    such trials are too few to judge."""
    x = np.array([[1.0, 0.0, 0.2]] * 5) + np.array(
        [[0.01, 0.0, 0.0], [-0.01, 0.01, 0.01], [0.0, -0.01, -0.01], [0.02, 0.0, 0.0],
         [0.0, 0.5, 0.0]]
    )  # fmt: skip
    assert mad_outliers(x, OutlierParams()).tolist() == [False] * 4 + [True]
    assert not mad_outliers(x[1:], OutlierParams()).any()
    assert mad_outliers(x[1:], OutlierParams(min_batch=4)).tolist() == [False] * 3 + [True]


@pytest.mark.parametrize(
    "mean",
    [(0.05, 0.0, 0.0), (0.0, -0.05, 0.0), (0.0, 0.0, math.radians(5.0)),
     (0.0, 0.0, -math.radians(5.0))],
)  # fmt: skip
def test_a_push_exactly_at_the_motion_bounds_is_a_move(mean: tuple[float, ...]) -> None:
    """Under 5 cm and under 5° is no move: exactly 5 cm, or exactly 5°, is kept, and the
    reason of a kept sequence is exactly "reliable"."""
    stats = OutcomeStats(8, np.array(mean), np.diag([0.003**2] * 3) * 7)
    assert reliability(stats, ReliabilityParams()) == (True, "reliable")
