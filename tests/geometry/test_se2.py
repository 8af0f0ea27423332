import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pushlog.geometry import se2

coord = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
angle = st.floats(-20, 20, allow_nan=False, allow_infinity=False)
pose = st.tuples(coord, coord, angle).map(np.array)
poses = st.lists(pose, min_size=1, max_size=6).map(np.array)


def close(a: np.ndarray, b: np.ndarray, atol: float = 1e-8) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    d = a - b
    d[..., 2] = se2.wrap(d[..., 2])
    return bool(np.all(np.abs(d) < atol))


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_range(theta: float) -> None:
    w = float(se2.wrap(theta))
    assert -np.pi <= w < np.pi
    assert np.isclose(np.cos(w), np.cos(theta), atol=1e-6)
    assert np.isclose(np.sin(w), np.sin(theta), atol=1e-6)


def test_wrap_pi_maps_to_minus_pi() -> None:
    assert se2.wrap(np.pi) == -np.pi
    assert se2.wrap(-np.pi) == -np.pi


@given(poses)
def test_inverse_round_trip(p: np.ndarray) -> None:
    ident = se2.compose(p, se2.inverse(p))
    assert close(ident, np.zeros_like(p))
    assert close(se2.inverse(se2.inverse(p)), p)


@given(pose, pose, pose)
def test_associativity(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
    left = se2.compose(se2.compose(a, b), c)
    right = se2.compose(a, se2.compose(b, c))
    assert close(left, right, 1e-6)


@given(pose, pose)
def test_relative_is_inverse_compose(a: np.ndarray, b: np.ndarray) -> None:
    assert close(se2.relative(a, b), se2.compose(se2.inverse(a), b), 1e-7)
    assert close(se2.compose(a, se2.relative(a, b)), b, 1e-6)


@given(pose, pose)
def test_interpolation_end_points(a: np.ndarray, b: np.ndarray) -> None:
    assert close(se2.interpolate(a, b, 0.0), a)
    assert close(se2.interpolate(a, b, 1.0), b, 1e-7)


@given(pose, pose, st.floats(0, 1))
def test_interpolation_takes_the_short_arc(a: np.ndarray, b: np.ndarray, s: float) -> None:
    mid = se2.interpolate(a, b, s)
    assert abs(float(se2.wrap(mid[2] - a[2]))) <= abs(float(se2.wrap(b[2] - a[2]))) + 1e-9


def test_vectorised_broadcast() -> None:
    a = np.zeros((4, 3))
    b = np.array([1.0, 0.0, 0.5])
    out = se2.compose(a, b)
    assert out.shape == (4, 3)
    assert np.allclose(out, b)


def test_compose_known_value() -> None:
    a = np.array([1.0, 2.0, np.pi / 2])
    b = np.array([1.0, 0.0, 0.0])
    assert np.allclose(se2.compose(a, b), [1.0, 3.0, np.pi / 2])


@given(angle, st.floats(-np.pi, np.pi))
def test_unwrap_about(theta: float, ref: float) -> None:
    u = float(se2.unwrap_about(theta, ref))
    assert abs(u - ref) <= np.pi + 1e-9
    assert np.isclose(float(se2.wrap(u)), float(se2.wrap(theta)), atol=1e-9) or np.isclose(
        abs(float(se2.wrap(u)) - float(se2.wrap(theta))), 2 * np.pi, atol=1e-9
    )


@given(arrays(np.float64, (3,), elements=st.floats(-3, 3)), angle)
def test_rotate_covariance_matches_sampling_rule(v: np.ndarray, theta: float) -> None:
    cov = np.outer(v, v) + np.eye(3) * 0.1
    rot = se2.rotate_covariance(cov, theta)
    assert np.allclose(rot, rot.T)
    assert np.allclose(np.linalg.eigvalsh(rot), np.linalg.eigvalsh(cov), atol=1e-9)
    assert np.isclose(rot[2, 2], cov[2, 2])
    assert np.allclose(se2.rotate_covariance(rot, -theta), cov, atol=1e-9)


def test_rotate_covariance_quarter_turn_swaps_axes() -> None:
    cov = np.diag([4.0, 1.0, 0.5])
    rot = se2.rotate_covariance(cov, np.pi / 2)
    assert np.allclose(rot, np.diag([1.0, 4.0, 0.5]))


@given(poses)
def test_quaternion_and_matrix_round_trip(p: np.ndarray) -> None:
    q = se2.quaternion_from_yaw(p[:, 2])
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0)
    assert np.allclose(se2.wrap(se2.yaw_from_quaternion(q) - p[:, 2]), 0.0, atol=1e-9)
    assert close(se2.from_matrix(se2.to_matrix(p)), p)
    # composition is matrix multiplication
    if len(p) >= 2:
        m = se2.to_matrix(p[0]) @ se2.to_matrix(p[1])
        assert close(se2.from_matrix(m), se2.compose(p[0], p[1]), 1e-6)


def test_yaw_from_unnormalised_quaternion() -> None:
    q = 3.0 * se2.quaternion_from_yaw(1.2)
    assert np.isclose(se2.yaw_from_quaternion(q), 1.2)


@settings(max_examples=50)
@given(st.integers(2, 40))
def test_interpolate_in_time_hits_samples(n: int) -> None:
    t = np.arange(n) * 10.0
    p = np.column_stack([t, -t, se2.wrap(t / 7.0)])
    out = se2.interpolate_in_time(t, t, p)
    assert close(out, p, 1e-9)
    mid = se2.interpolate_in_time(t[:-1] + 5.0, t, p)
    assert np.allclose(mid[:, 0], t[:-1] + 5.0)


def test_bad_shape_rejected() -> None:
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        se2.compose(np.zeros(2), np.zeros(3))
