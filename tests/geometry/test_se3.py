import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from pushlog.geometry import se2, se3

coord = st.floats(-20, 20, allow_nan=False)
yaw = st.floats(-np.pi, np.pi, allow_nan=False)


def planar(x: float, y: float, th: float) -> se3.Transforms:
    return se3.Transforms(np.array([[x, y, 0.0]]), se2.quaternion_from_yaw(np.array([th])))


@given(coord, coord, yaw, coord, coord, yaw)
def test_planar_compose_matches_se2(
    x1: float, y1: float, t1: float, x2: float, y2: float, t2: float
) -> None:
    c = se3.compose(planar(x1, y1, t1), planar(x2, y2, t2)).planar()[0]
    d = se2.compose(np.array([x1, y1, t1]), np.array([x2, y2, t2]))
    assert np.allclose(c[:2], d[:2], atol=1e-7)
    assert abs(float(se2.wrap(c[2] - d[2]))) < 1e-7


@given(coord, coord, yaw)
def test_invert_round_trip(x: float, y: float, t: float) -> None:
    a = planar(x, y, t)
    ident = se3.compose(a, se3.invert(a))
    assert np.allclose(ident.translation, 0.0, atol=1e-7)
    assert np.isclose(abs(ident.rotation[0, 3]), 1.0)


@given(coord, coord, yaw, coord, coord, yaw)
def test_interpolate_end_points(
    x1: float, y1: float, t1: float, x2: float, y2: float, t2: float
) -> None:
    a, b = planar(x1, y1, t1), planar(x2, y2, t2)
    s0 = se3.interpolate(a, b, np.array([0.0])).planar()[0]
    s1 = se3.interpolate(a, b, np.array([1.0])).planar()[0]
    assert np.allclose(s0[:2], [x1, y1]) and abs(float(se2.wrap(s0[2] - t1))) < 1e-6
    assert np.allclose(s1[:2], [x2, y2]) and abs(float(se2.wrap(s1[2] - t2))) < 1e-6


def test_slerp_midpoint_of_yaws() -> None:
    a, b = planar(0, 0, 0.2), planar(2, 0, 0.8)
    mid = se3.interpolate(a, b, np.array([0.5])).planar()[0]
    assert np.allclose(mid, [1.0, 0.0, 0.5])
