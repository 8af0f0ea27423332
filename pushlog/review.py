"""``pushlog review``: a summary of any pushlog MCAP, and a self-contained HTML report.

The kind is told from the file: a plan has ``/pushlog/plan``, an execution log the
``pushlog.execute`` metadata, a trial log ``/pushlog/events``. The report needs no network
(no CDN, no script): one HTML file with the summary (numbers with their units, headings in
degrees), a top-down view drawn by matplotlib as inline SVG (axes in metres and a grid,
obstacles, robot and object trajectories, plan ghosts, 3σ ellipses with their step ids,
start and goal, a legend) and, for executions, d² per step with its values against the χ²
threshold. Each drawn element has an SVG id (``obstacles-0``, ``expected-3``,
``object-path``, …) so that a test or a script can find it.
"""

from __future__ import annotations

import html
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from pushlog.execution.monitor import CHI2_3_95
from pushlog.io.extract import extract
from pushlog.io.messages import read_review_markers
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.types import EventKind

FloatArray = npt.NDArray[np.float64]
CHI2 = CHI2_3_95  # the monitor's threshold, χ²₃ at p = 0.05


@dataclass
class Review:
    """What a pushlog MCAP holds, ready to print or draw."""

    path: str
    kind: str
    metadata: dict[str, dict[str, str]]
    summary: dict[str, Any] = field(default_factory=dict)
    shapes: dict[str, list[list[tuple[float, float]]]] = field(default_factory=dict)
    robot_path: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    object_path: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    d2: list[float] = field(default_factory=list)
    # the monitor's threshold of each step (its AT_REST event); χ²₃ for logs without them
    thresholds: list[float] = field(default_factory=list)


def _value(text: str) -> Any:  # noqa: ANN401 - JSON or a plain string
    try:
        return json.loads(text)
    except ValueError:
        return text


def review(path: Path) -> Review:
    """Read a pushlog MCAP (trial log, plan or execution log)."""
    with open_log(path) as reader:
        meta = reader.metadata
        topics = set(reader.topics)
        kind = (
            "plan"
            if "/pushlog/plan" in topics
            else "execution"
            if "pushlog.execute" in meta
            else "trial log"
        )
        name = "chair"
        for key in ("pushlog.record", "pushlog.plan"):
            rec = meta.get(key, {})
            if "params" in rec and key == "pushlog.record":
                name = json.loads(rec["params"]).get("object_name", name)
            if "object" in rec:
                name = rec["object"].strip('"')
        tm = TopicMap().with_object(name)
        try:
            ex = extract(reader, tm)
            robot, obj = ex.robot.poses, ex.object.poses
            events = ex.events
        except Exception:  # noqa: BLE001 - a log without trajectories still gets its summary
            robot, obj, events = np.zeros((0, 3)), np.zeros((0, 3)), ()
        summary: dict[str, Any] = {
            "messages": reader.message_count,
            "duration_s": (reader.end_ns - reader.start_ns) / 1e9,
        }
    shapes, d2 = read_review_markers(path)
    if kind == "plan":
        rec = meta.get("pushlog.plan", {})
        summary.update(
            {
                k: _value(rec[k])
                for k in ("status", "pushes", "nodes", "planning_time_s", "start", "goal")
                if k in rec
            }
        )
    elif kind == "execution":
        rec = meta.get("pushlog.execute", {})
        summary.update(
            {
                k: _value(rec[k])
                for k in (
                    "success",
                    "pushes",
                    "replans",
                    "collisions",
                    "position_error_m",
                    "heading_error_rad",
                    "reason",
                )
                if k in rec
            }
        )
    else:
        summary["events"] = len(events)
        summary["trials"] = len({(e.configuration, e.trial) for e in events if e.trial >= 0})
    return Review(
        str(path), kind, meta, summary, shapes, robot, obj, d2, step_thresholds(events, len(d2))
    )


def step_thresholds(events: Any, n: int) -> list[float]:  # noqa: ANN401 - TrialEvents
    """Return each step's monitor threshold from its ``AT_REST`` event (``threshold=…``).

    Logs written before the per-step threshold, or with fewer events than steps, give
    χ²₃(0.95) for every step, the test they were monitored with.
    """
    found = []
    for e in events:
        if e.kind == EventKind.AT_REST:
            m = re.search(r"threshold=([0-9.]+)", e.detail)
            if m:
                found.append(float(m[1]))
    return found[:n] if len(found) >= n else [CHI2] * n


# What each marker namespace is, how it is drawn, in order (obstacles underneath).
_LAYERS = (
    ("obstacles", "obstacles", {"facecolor": "#bbbbbb", "edgecolor": "#777777"}),
    ("ghosts", "plan: object at each keyframe", {"facecolor": "none", "edgecolor": "#4477ff",
                                                 "alpha": 0.35, "linewidth": 0.6}),
    ("ellipses", "plan: 3σ ellipse of each step", {"facecolor": "none", "edgecolor": "#d62728"}),
    ("expected", "executed: 3σ ellipse of each step", {"facecolor": "none",
                                                       "edgecolor": "#d62728"}),
    ("start", "object at the start", {"facecolor": "none", "edgecolor": "#1f77b4",
                                      "linewidth": 2.0}),
    ("goal", "object at the goal", {"facecolor": "none", "edgecolor": "#2ca02c",
                                    "linewidth": 2.0}),
)  # fmt: skip


def _svg(fig: Any) -> str:  # noqa: ANN401 - a matplotlib figure
    """Return a figure as inline SVG (no XML prolog, no external reference)."""
    import io  # noqa: PLC0415

    import matplotlib.pyplot as plt  # noqa: PLC0415

    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight", metadata={"Date": None})
    plt.close(fig)
    text = buf.getvalue()
    return text[text.index("<svg") :]


def _pyplot() -> Any:  # noqa: ANN401 - the pyplot module
    import matplotlib as mpl  # noqa: PLC0415 - plotting only when a report is drawn

    mpl.use("Agg")
    mpl.rcParams["svg.hashsalt"] = "pushlog"  # the same file for the same input
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def _svg_map(rv: Review) -> str:
    """Draw the top-down view in the map frame: axes in metres, grid, legend, step ids."""
    from matplotlib.patches import Polygon  # noqa: PLC0415

    pts = [p for group in rv.shapes.values() for shape in group for p in shape]
    pts += [(float(x), float(y)) for x, y, _ in rv.robot_path]
    pts += [(float(x), float(y)) for x, y, _ in rv.object_path]
    if not pts:
        return "<p>nothing to draw</p>"
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 7.5), dpi=100)
    for kind, label, style in _LAYERS:
        shapes = [s for s in rv.shapes.get(kind, []) if len(s) >= 3]
        for k, shape in enumerate(shapes):
            patch = Polygon(shape, closed=True, label=label if k == 0 else None, **style)
            patch.set_gid(f"{kind}-{k}")
            ax.add_patch(patch)
        if kind in ("ellipses", "expected"):  # step ids at the ellipses' centres
            for k, shape in enumerate(shapes):
                cx, cy = np.mean(np.asarray(shape), axis=0)
                ax.annotate(str(k), (cx, cy), fontsize=7, ha="center", va="center",
                            color="#d62728")  # fmt: skip
    for name, path, colour in (
        ("robot", rv.robot_path, "#1f77b4"),
        ("object", rv.object_path, "#ff7f0e"),
    ):
        if len(path):
            step = max(1, len(path) // 2000)
            (line,) = ax.plot(path[::step, 0], path[::step, 1], color=colour, lw=1.2,
                              label=f"{name} path")  # fmt: skip
            line.set_gid(f"{name}-path")
    xy = np.array(pts)
    lo, hi = xy.min(axis=0) - 0.5, xy.max(axis=0) + 0.5
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8, loc="best", framealpha=0.85)
    return _svg(fig)


def _svg_d2(values: list[float], thresholds: list[float]) -> str:
    """Draw d² per step against each step's threshold (and χ²₃), values labelled."""
    if not values:
        return ""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.0), dpi=100)
    steps = np.arange(len(values))
    v = np.asarray(values, dtype=np.float64)
    thr = np.asarray(thresholds if len(thresholds) == len(values) else [CHI2] * len(values))
    ok = v <= thr
    if not np.allclose(thr, CHI2):
        ax.step(steps, thr, where="mid", color="#1f77b4", lw=1.0,
                label="the step's threshold (prediction region of its trials)")  # fmt: skip
    ax.scatter(steps[ok], v[ok], color="#2ca02c", label="within the 95 % ellipsoid", zorder=3)
    ax.scatter(steps[~ok], v[~ok], color="#d62728", label="deviated: replan", zorder=3)
    ax.plot(steps, v, color="#555555", lw=0.8)
    ax.axhline(CHI2, color="#999999", ls="--", lw=1.0, label=f"χ²₃(0.95) = {CHI2:.2f}")
    for x, y in zip(steps, v, strict=True):
        ax.annotate(f"{y:.2f}", (x, y), textcoords="offset points", xytext=(0, 6),
                    fontsize=7, ha="center")  # fmt: skip
    if v.max() > 3 * max(CHI2, float(thr.max())):  # far above: linear to 10, log beyond
        ax.set_yscale("symlog", linthresh=10.0)
        ax.set_ylim(bottom=0.0)
    else:
        ax.set_ylim(0.0, 1.2 * max(float(v.max()), float(thr.max())))
    ax.set_xlabel("step")
    ax.set_ylabel("d² of the outcome")
    ax.set_xticks(steps)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    return _svg(fig)


def _label(key: str) -> str:
    """Return a summary key as a table header (its unit goes with the value)."""
    for suffix in ("_rad", "_m", "_s"):
        key = key.removesuffix(suffix)
    return key.replace("_", " ")


def _cell(key: str, value: Any) -> str:  # noqa: ANN401 - a summary value
    """Format a summary value with its unit: metres, seconds, headings in degrees."""
    if isinstance(value, bool) or value is None:
        return str(value).lower() if isinstance(value, bool) else "–"
    if isinstance(value, float):
        if key.endswith("_rad"):
            return f"{np.degrees(value):.1f}°"
        unit = " m" if key.endswith("_m") else " s" if key.endswith("_s") else ""
        return f"{value:.3g}{unit}" if abs(value) < 1000 else f"{value:,.0f}{unit}"
    if (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, int | float) for v in value)
    ):
        x, y, th = (float(v) for v in value)
        return f"({x:.2f} m, {y:.2f} m, {np.degrees(th):.1f}°)"
    return str(value)


def to_html(rv: Review) -> str:
    """Return the self-contained HTML report."""
    rows = "".join(
        f"<tr><th>{html.escape(_label(str(k)))}</th><td>{html.escape(_cell(str(k), v))}</td></tr>"
        for k, v in rv.summary.items()
    )
    d2 = _svg_d2(rv.d2, rv.thresholds)
    d2_block = f'<h2>d² per step</h2><div id="d2">{d2}</div>' if d2 else ""
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>pushlog review: {html.escape(Path(rv.path).name)}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}th,td{{padding:2px 8px;text-align:left;border-bottom:1px solid #ddd}}</style>
</head><body>
<h1>{html.escape(rv.kind)}: {html.escape(Path(rv.path).name)}</h1>
<table id="summary">{rows}</table>
<h2>top-down view (map frame)</h2>
<div id="map">{_svg_map(rv)}</div>
<p>The legend names what is drawn; numbers at the red ellipses are step ids (from 0).</p>
{d2_block}
</body></html>
"""
