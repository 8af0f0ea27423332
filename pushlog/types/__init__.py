"""The data model: frozen dataclasses around validated numpy arrays.

Names carry the frame and the unit: ``robot_in_map`` is the robot's pose in the ``map``
frame, ``object_in_start`` the object's pose in its start-rest frame S, ``t_ns`` int64
nanoseconds. Poses are (N, 3) float64 ``(x, y, theta)`` in metres and radians, commands
(N, 3) ``(vx, vy, omega)`` in m/s and rad/s in the robot's own frame. This module imports
nothing else from pushlog but the error types; its submodules hold the data that crosses
the layers (:mod:`~pushlog.types.log` extracted logs and timelines,
:mod:`~pushlog.types.trials` trials datasets, :mod:`~pushlog.types.library` libraries,
:mod:`~pushlog.types.plan` plans), so that no layer imports upward to get a type.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final

import numpy as np
import numpy.typing as npt

from pushlog.errors import DataError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _readonly(arr: npt.NDArray[np.generic]) -> None:
    arr.setflags(write=False)


def check_stamps(name: str, t_ns: npt.ArrayLike) -> IntArray:
    """Return ``t_ns`` as a read-only int64 (N,) array that never decreases.

    Raises:
        DataError: on a wrong shape or a stamp that goes backwards.
    """
    t = np.ascontiguousarray(t_ns, dtype=np.int64)
    if t.ndim != 1:
        raise DataError(f"{name}: stamps must have shape (N,), got {t.shape}")
    if t.size > 1 and np.any(np.diff(t) < 0):
        i = int(np.argmax(np.diff(t) < 0))
        raise DataError(
            f"{name}: time goes backwards at index {i + 1}: {int(t[i])} ns -> {int(t[i + 1])} ns; "
            "sort the samples by stamp"
        )
    _readonly(t)
    return t


def check_array(name: str, values: npt.ArrayLike, width: int, n: int | None = None) -> FloatArray:
    """Return ``values`` as a read-only finite float64 (N, width) array.

    Raises:
        DataError: on a wrong shape, a length other than ``n``, or a NaN/inf value.
    """
    a = np.ascontiguousarray(values, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != width:
        raise DataError(f"{name}: expected shape (N, {width}), got {a.shape}")
    if n is not None and a.shape[0] != n:
        raise DataError(f"{name}: expected {n} rows to match the stamps, got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        row = int(np.argmax(~np.all(np.isfinite(a), axis=1)))
        raise DataError(f"{name}: non-finite value {a[row].tolist()} at row {row}")
    _readonly(a)
    return a


MAX_FOOTPRINT_POINTS: Final = 1000
MAX_FOOTPRINT_EXTENT_M: Final = 20.0  # a pushed object or a mobile robot, not a building


def check_footprint(name: str, values: object) -> FloatArray:
    """Return a footprint outline as a read-only (N, 2) float64 array of a simple polygon.

    Raises:
        DataError: on a wrong shape, fewer than 3 or more than ``MAX_FOOTPRINT_POINTS``
            points, a NaN, an extent over ``MAX_FOOTPRINT_EXTENT_M``, a self-intersecting
            outline or zero area.
    """
    import shapely  # noqa: PLC0415 - only loaders need it

    try:
        a = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise DataError(f"{name}: footprint is not a list of [x, y] points ({err})") from err
    if a.ndim != 2 or a.shape[1] != 2 or not 3 <= a.shape[0] <= MAX_FOOTPRINT_POINTS:
        raise DataError(
            f"{name}: footprint must be 3 to {MAX_FOOTPRINT_POINTS} [x, y] points, got shape "
            f"{a.shape}"
        )
    if not np.isfinite(a).all():
        raise DataError(f"{name}: footprint holds NaN or inf")
    extent = float(np.ptp(a, axis=0).max())
    if extent > MAX_FOOTPRINT_EXTENT_M:
        raise DataError(
            f"{name}: footprint is {extent:.3g} m across (at most {MAX_FOOTPRINT_EXTENT_M} m)"
        )
    poly = shapely.Polygon(a)
    if not poly.is_valid or poly.area <= 0:
        raise DataError(
            f"{name}: footprint is not a simple polygon with area (self-intersecting or "
            "degenerate outline)"
        )
    _readonly(a)
    return a


@dataclass(frozen=True, slots=True)
class PoseTrack:
    """A stamped planar pose track of one frame in another (``frame`` seen from ``parent``)."""

    parent: str
    frame: str
    t_ns: IntArray
    poses: FloatArray

    def __post_init__(self) -> None:
        """Validate shapes, finiteness and time order."""
        name = f"pose track {self.parent}->{self.frame}"
        object.__setattr__(self, "t_ns", check_stamps(name, self.t_ns))
        object.__setattr__(self, "poses", check_array(name, self.poses, 3, self.t_ns.size))

    def __len__(self) -> int:
        """Return the number of samples."""
        return int(self.t_ns.size)


@dataclass(frozen=True, slots=True)
class CommandTrack:
    """Stamped velocity commands ``(vx, vy, omega)`` in the robot's frame."""

    t_ns: IntArray
    commands: FloatArray

    def __post_init__(self) -> None:
        """Validate shapes, finiteness and time order."""
        object.__setattr__(self, "t_ns", check_stamps("command track", self.t_ns))
        object.__setattr__(
            self, "commands", check_array("command track", self.commands, 3, self.t_ns.size)
        )

    def __len__(self) -> int:
        """Return the number of samples."""
        return int(self.t_ns.size)


class EventKind:
    """Kinds of pushlog trial events (the ``kind`` field of ``pushlog_msgs/msg/TrialEvent``)."""

    TRIAL_START: Final = 0
    PUSH_START: Final = 1
    PUSH_END: Final = 2
    AT_REST: Final = 3
    TRIAL_END: Final = 4
    TRIAL_ABORTED: Final = 5

    NAMES: Final = {
        0: "trial_start",
        1: "push_start",
        2: "push_end",
        3: "at_rest",
        4: "trial_end",
        5: "trial_aborted",
    }


@dataclass(frozen=True, slots=True)
class TrialEvent:
    """One trial event: what happened, when, to which object, in which configuration/trial."""

    t_ns: int
    kind: int
    object_name: str
    configuration: int
    trial: int
    detail: str = ""

    @property
    def kind_name(self) -> str:
        """Return the event kind as a word (``push_start`` …)."""
        return EventKind.NAMES.get(self.kind, f"unknown({self.kind})")


@dataclass(frozen=True, slots=True)
class Sequence:
    """A remembered push, independent of where the object stands (docs/method.md, "Sequences").

    Attributes:
        sequence_id: the push configuration's id.
        t_ns: (N,) stamps relative to the first command (t_ns[0] == 0).
        robot_in_object: (N, 3) ℘R, the robot seen from the object.
        object_in_start: (N, 3) ℘O, the object seen from its start-rest pose S.
        command: (N, 3) a, the robot's velocity command in its own frame.
        keyframes: (K,) increasing indices of the keyframes; the last index is N - 1.
    """

    sequence_id: int
    t_ns: IntArray
    robot_in_object: FloatArray
    object_in_start: FloatArray
    command: FloatArray
    keyframes: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        """Validate arrays and keyframe indices; default keyframes to every frame."""
        name = f"sequence {self.sequence_id}"
        t = check_stamps(name, self.t_ns)
        n = t.size
        object.__setattr__(self, "t_ns", t)
        for attr in ("robot_in_object", "object_in_start", "command"):
            object.__setattr__(self, attr, check_array(f"{name} {attr}", getattr(self, attr), 3, n))
        k = np.asarray(self.keyframes, dtype=np.int64)
        if k.size == 0:
            k = np.arange(n, dtype=np.int64)
        if k.ndim != 1 or np.any(np.diff(k) <= 0) or k[0] < 0 or k[-1] != n - 1:
            raise DataError(
                f"{name}: keyframes must increase and end at the last frame {n - 1}, got "
                f"{k.tolist()[:8]}"
            )
        k = np.ascontiguousarray(k)
        _readonly(k)
        object.__setattr__(self, "keyframes", k)

    def __len__(self) -> int:
        """Return the number of frames."""
        return int(self.t_ns.size)


@dataclass(frozen=True, slots=True)
class OutcomeStats:
    """Running statistics of a sequence's final object pose ℘O (Welford form).

    ``mean`` (3,) and ``m2`` (3, 3), the sum of outer products of deviations, with the heading
    unwrapped about the mean, so that ``covariance = m2 / (n - 1)`` for n ≥ 2.
    """

    n: int
    mean: FloatArray
    m2: FloatArray

    def __post_init__(self) -> None:
        """Validate shapes, finiteness and the count."""
        if self.n < 0:
            raise DataError(f"outcome stats: count must be >= 0, got {self.n}")
        mean = np.ascontiguousarray(self.mean, dtype=np.float64).reshape(3)
        m2 = np.ascontiguousarray(self.m2, dtype=np.float64).reshape(3, 3)
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(m2))):
            raise DataError(f"outcome stats: non-finite mean {mean.tolist()} or m2")
        _readonly(mean)
        _readonly(m2)
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "m2", m2)

    @property
    def covariance(self) -> FloatArray:
        """Return the unbiased covariance (3, 3); NaN-filled while n < 2 (spread unknown)."""
        if self.n < 2:
            return np.full((3, 3), np.nan)
        out: FloatArray = self.m2 / (self.n - 1)
        return out

    @property
    def std(self) -> FloatArray:
        """Return the standard deviations (3,) of x, y, theta; NaN while n < 2."""
        return np.sqrt(np.diag(self.covariance))
