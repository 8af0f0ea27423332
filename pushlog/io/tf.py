"""A time-indexed transform buffer, as tf keeps one.

Edges parent → child with stamped transforms, chains composed across edges, lookups at any
stamp with interpolation.

Filled from tf messages and from pose topics (a pose of ``child`` in ``parent`` is an edge
like any other), then frozen into numpy arrays for vectorised lookups.
"""

from __future__ import annotations

from array import array
from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.errors import DataError
from pushlog.geometry import se3
from pushlog.io.decode import FrameSample
from pushlog.types import IntArray

BoolArray = npt.NDArray[np.bool_]


class _EdgeBuilder:
    __slots__ = ("t", "v")

    def __init__(self) -> None:
        self.t: array[int] = array("q")
        self.v: array[float] = array("d")


@dataclass(frozen=True, slots=True)
class Edge:
    """A frozen edge: ``child`` in ``parent`` at stamps ``t_ns`` (K,), ``values`` (K, 7)."""

    parent: str
    child: str
    static: bool
    t_ns: IntArray
    values: npt.NDArray[np.float64]

    def at(self, t_query: IntArray) -> tuple[se3.Transforms, BoolArray]:
        """Interpolate at ``t_query``; the mask says which stamps lie inside the edge's span."""
        n = t_query.size
        if self.static or self.t_ns.size == 1:
            row = self.values[-1]
            tf = se3.Transforms(np.tile(row[:3], (n, 1)), np.tile(row[3:], (n, 1)))
            valid = np.ones(n, dtype=bool) if self.static else t_query == self.t_ns[0]
            return tf, valid
        hi = np.clip(np.searchsorted(self.t_ns, t_query, side="right"), 1, self.t_ns.size - 1)
        lo = hi - 1
        t0, t1 = self.t_ns[lo], self.t_ns[hi]
        span = (t1 - t0).astype(np.float64)
        f = np.where(span > 0, (t_query - t0) / np.where(span > 0, span, 1.0), 0.0)
        f = np.clip(f, 0.0, 1.0)
        a = se3.Transforms(self.values[lo, :3], self.values[lo, 3:])
        b = se3.Transforms(self.values[hi, :3], self.values[hi, 3:])
        valid = (t_query >= self.t_ns[0]) & (t_query <= self.t_ns[-1])
        return se3.interpolate(a, b, f), valid


class TransformBuffer:
    """Collect stamped transforms, then look up frame chains at any stamp."""

    def __init__(self) -> None:
        """Start empty."""
        self._build: dict[tuple[str, str], _EdgeBuilder] = {}
        self._static: set[tuple[str, str]] = set()
        self._edges: dict[tuple[str, str], Edge] | None = None

    def add(self, s: FrameSample, *, static: bool = False) -> None:
        """Append a transform of ``s.child`` in ``s.parent`` at ``s.t_ns``."""
        key = (s.parent.lstrip("/"), s.child.lstrip("/"))
        edge = self._build.get(key)
        if edge is None:
            edge = self._build[key] = _EdgeBuilder()
            self._edges = None
        edge.t.append(s.t_ns)
        edge.v.extend((s.tx, s.ty, s.tz, s.qx, s.qy, s.qz, s.qw))
        if static:
            self._static.add(key)

    def edges(self) -> dict[tuple[str, str], Edge]:
        """Return the frozen edges (built on first use after adding).

        Raises:
            DataError: if an edge's stamps go backwards (the message gives edge and stamps).
        """
        if self._edges is None:
            out: dict[tuple[str, str], Edge] = {}
            for (parent, child), b in self._build.items():
                t = np.frombuffer(b.t, dtype=np.int64).copy()
                v = np.frombuffer(b.v, dtype=np.float64).reshape(-1, 7).copy()
                static = (parent, child) in self._static
                if not static and t.size > 1:
                    back = np.flatnonzero(np.diff(t) < 0)
                    if back.size:
                        i = int(back[0])
                        raise DataError(
                            f"transform {parent} -> {child}: time goes backwards at sample "
                            f"{i + 1}: {int(t[i])} ns -> {int(t[i + 1])} ns"
                        )
                    keep = np.append(np.diff(t) > 0, True)  # duplicate stamps: keep the last
                    t, v = t[keep], v[keep]
                out[(parent, child)] = Edge(parent, child, static, t, v)
            self._edges = out
        return self._edges

    def frames(self) -> set[str]:
        """Return every frame named by an edge."""
        return {f for key in self._build for f in key}

    def chain(self, target: str, source: str) -> list[tuple[Edge, bool]] | None:
        """Return the edges from ``target`` to ``source`` (``True`` = traversed parent→child).

        ``None`` if the frames do not connect.
        """
        target, source = target.lstrip("/"), source.lstrip("/")
        edges = self.edges()
        if target == source:
            return []
        adjacent: dict[str, list[tuple[str, Edge, bool]]] = {}
        for (parent, child), edge in edges.items():
            adjacent.setdefault(parent, []).append((child, edge, True))
            adjacent.setdefault(child, []).append((parent, edge, False))
        previous: dict[str, tuple[str, Edge, bool]] = {}
        queue = deque([target])
        seen = {target}
        while queue:
            frame = queue.popleft()
            if frame == source:
                path: list[tuple[Edge, bool]] = []
                while frame != target:
                    before, edge, forward = previous[frame]
                    path.append((edge, forward))
                    frame = before
                return path[::-1]
            for nxt, edge, forward in adjacent.get(frame, []):
                if nxt not in seen:
                    seen.add(nxt)
                    previous[nxt] = (frame, edge, forward)
                    queue.append(nxt)
        return None

    def connected_groups(self) -> list[set[str]]:
        """Return the frames grouped into trees that connect (for error messages)."""
        groups: list[set[str]] = []
        for parent, child in self.edges():
            hit = [g for g in groups if parent in g or child in g]
            merged = {parent, child}.union(*hit) if hit else {parent, child}
            groups = [g for g in groups if g not in hit] + [merged]
        return sorted(groups, key=sorted)

    def native_stamps(self, chain: list[tuple[Edge, bool]]) -> IntArray:
        """Return the stamps of the chain's most frequently updated dynamic edge."""
        dynamic = [e for e, _ in chain if not e.static]
        if not dynamic:
            return np.zeros(0, dtype=np.int64)
        best = max(dynamic, key=lambda e: e.t_ns.size)
        return best.t_ns

    def lookup(
        self, chain: list[tuple[Edge, bool]], t_query: npt.ArrayLike
    ) -> tuple[se3.Transforms, BoolArray]:
        """Compose ``chain`` at ``t_query`` (M,); the mask says where every edge has data."""
        t = np.asarray(t_query, dtype=np.int64)
        out = se3.identity(t.size)
        valid = np.ones(t.size, dtype=bool)
        for edge, forward in chain:
            tf, ok = edge.at(t)
            out = se3.compose(out, tf if forward else se3.invert(tf))
            valid &= ok
        return out, valid
