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
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from pushlog.execution.params import CHI2_3_95
from pushlog.geometry.se2 import motion_segments
from pushlog.io.extract import extract
from pushlog.io.messages import read_review_markers
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.types import EventKind, TrialEvent

FloatArray = npt.NDArray[np.float64]
CHI2 = CHI2_3_95  # the monitor's threshold, χ²₃ at p = 0.05
WORK_MARGIN_M = 1.0  # the top-down view shows the work area and this much around it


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
    robot_t: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    object_t: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    command_t: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    commands: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    # one row per step (an execution: its metadata) or per trial (a trial log: its events)
    rows: list[dict[str, Any]] = field(default_factory=list)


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
        tm = TopicMap().with_object(_object_name(meta))
        empty_t = np.zeros(0, np.int64)
        robot_t, object_t, command_t, commands = empty_t, empty_t, empty_t, np.zeros((0, 3))
        try:
            ex = extract(reader, tm)
            robot, obj = ex.robot.poses, ex.object.poses
            robot_t, object_t = ex.robot.t_ns, ex.object.t_ns
            command_t, commands = ex.command.t_ns, ex.command.commands
            events = ex.events
        except Exception:  # noqa: BLE001 - a log without trajectories still gets its summary
            robot, obj, events = np.zeros((0, 3)), np.zeros((0, 3)), ()
        summary: dict[str, Any] = {
            "messages": reader.message_count,
            "duration_s": (reader.end_ns - reader.start_ns) / 1e9,
        }
    shapes, d2 = read_review_markers(path)
    summary.update(_kind_summary(kind, meta, events))
    thresholds = step_thresholds(events, len(d2))
    if kind == "execution":
        rows = step_rows(_value(meta.get("pushlog.execute", {}).get("steps", "[]")), thresholds)
    else:
        rows = trial_rows(events, object_t, obj)
    return Review(
        str(path), kind, meta, summary, shapes, robot, obj, d2, thresholds,
        robot_t, object_t, command_t, commands, rows,
    )  # fmt: skip


def _object_name(meta: dict[str, dict[str, str]]) -> str:
    """Return the object a pushlog log is of, from its metadata (a chair if it does not say)."""
    name = "chair"
    for key in ("pushlog.record", "pushlog.plan"):
        rec = meta.get(key, {})
        if "params" in rec and key == "pushlog.record":
            name = json.loads(rec["params"]).get("object_name", name)
        if "object" in rec:
            name = rec["object"].strip('"')
    return name


_SUMMARY_KEYS = {
    "plan": ("status", "pushes", "nodes", "planning_time_s", "start", "goal"),
    "execution": (
        "success",
        "pushes",
        "replans",
        "collisions",
        "position_error_m",
        "heading_error_rad",
        "reason",
    ),
}


def _kind_summary(
    kind: str, meta: dict[str, dict[str, str]], events: Sequence[TrialEvent]
) -> dict[str, Any]:
    """Return what a plan's or an execution's metadata says, or a trial log's event counts."""
    if kind in _SUMMARY_KEYS:
        rec = meta.get("pushlog.plan" if kind == "plan" else "pushlog.execute", {})
        return {k: _value(rec[k]) for k in _SUMMARY_KEYS[kind] if k in rec}
    trials = len({(e.configuration, e.trial) for e in events if e.trial >= 0})
    return {"events": len(events), "trials": trials}


def step_rows(steps: Any, thresholds: list[float]) -> list[dict[str, Any]]:  # noqa: ANN401
    """Return an execution's steps (its metadata's ``steps``) as the report's table rows."""
    if not isinstance(steps, list):
        return []
    rows = []
    for k, st in enumerate(steps):
        if not isinstance(st, dict):
            continue
        thr = thresholds[k] if k < len(thresholds) else None
        rows.append(
            {
                "step": st.get("index", k),
                "sequence": st.get("sequence_id"),
                "start": st.get("start"),
                "expected": st.get("expected"),
                "observed": st.get("observed"),
                "d²": st.get("d2"),
                "threshold": thr,
                "deviated": st.get("deviated"),
            }
        )
    return rows


def trial_rows(
    events: Any,  # noqa: ANN401 - TrialEvents
    t_ns: npt.NDArray[np.int64],
    poses: FloatArray,
) -> list[dict[str, Any]]:
    """Return a trial log's trials: configuration, duration, the object's displacement."""
    spans: dict[tuple[int, int], list[int]] = {}
    for e in events:
        if e.trial < 0:
            continue
        span = spans.setdefault((e.configuration, e.trial), [e.t_ns, e.t_ns])
        span[0], span[1] = min(span[0], e.t_ns), max(span[1], e.t_ns)
    rows = []
    for (config, trial), (t0, t1) in sorted(spans.items(), key=lambda kv: kv[1][0]):
        row: dict[str, Any] = {
            "trial": trial,
            "configuration": config,
            "duration_s": (t1 - t0) / 1e9,
        }
        if len(t_ns):
            a, b = np.searchsorted(t_ns, [t0, t1]).clip(0, len(t_ns) - 1)
            dx, dy = poses[b, :2] - poses[a, :2]
            row["moved_m"] = float(np.hypot(dx, dy))
            turn = float(np.angle(np.exp(1j * (poses[b, 2] - poses[a, 2]))))
            row["turned_rad"] = turn
        rows.append(row)
    return rows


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


def _broken(t_ns: npt.NDArray[np.int64], poses: FloatArray) -> FloatArray:
    """Return ``poses`` with a NaN row between motion segments (matplotlib breaks there)."""
    parts = []
    for seg in motion_segments(t_ns, poses):
        parts += [poses[seg], np.full((1, poses.shape[1]), np.nan)]
    return np.concatenate(parts) if parts else poses


def _work_area(rv: Review) -> tuple[FloatArray, FloatArray] | None:
    """Return the corners of where the work happens: paths, start, goal, plan, ellipses."""
    pts = [p for k in ("ghosts", "ellipses", "expected", "start", "goal")
           for shape in rv.shapes.get(k, []) for p in shape]  # fmt: skip
    pts += [(float(x), float(y)) for x, y, _ in rv.robot_path]
    pts += [(float(x), float(y)) for x, y, _ in rv.object_path]
    if not pts:
        return None
    xy = np.array(pts, dtype=np.float64)
    return xy.min(axis=0) - WORK_MARGIN_M, xy.max(axis=0) + WORK_MARGIN_M


def _draw_obstacles(ax: Any, rv: Review, *, gid: str) -> None:  # noqa: ANN401 - an Axes
    from matplotlib.patches import Polygon  # noqa: PLC0415

    kind, label, style = _LAYERS[0]
    for k, shape in enumerate(s for s in rv.shapes.get(kind, []) if len(s) >= 3):
        patch = Polygon(shape, closed=True, label=label if k == 0 else None, **style)
        patch.set_gid(f"{gid}-{k}")
        ax.add_patch(patch)


def _svg_map(rv: Review) -> str:
    """Return the top-down view (:func:`map_figure`) as inline SVG."""
    fig = map_figure(rv)
    return "<p>nothing to draw</p>" if fig is None else _svg(fig)


def map_figure(rv: Review) -> Any:  # noqa: ANN401 - a matplotlib Figure, or None
    """Draw the top-down view in the map frame, zoomed to the work area.

    Axes in metres, a grid, step ids at the ellipses, the legend outside the data; when the
    map is much larger than the work area, an overview of the whole map beside it with the
    zoomed area outlined. Paths are broken where the log has no motion (resets between
    trials).
    """
    work = _work_area(rv)
    every = [p for group in rv.shapes.values() for shape in group for p in shape]
    if work is None and not every:
        return None
    if work is None:
        xy = np.array(every, dtype=np.float64)
        work = xy.min(axis=0) - 0.5, xy.max(axis=0) + 0.5
    lo, hi = work
    whole = np.array(every, dtype=np.float64) if every else np.array([lo, hi])
    map_lo, map_hi = whole.min(axis=0), whole.max(axis=0)
    overview = bool(np.prod(map_hi - map_lo) > 2.0 * np.prod(hi - lo))
    plt = _pyplot()
    fig = plt.figure(figsize=(10.5, 7.0), dpi=100)
    ax = fig.add_axes((0.07, 0.08, 0.6, 0.88))
    _draw_obstacles(ax, rv, gid="obstacles")
    _draw_layers(ax, rv)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3)
    legend_at = (0.70, 0.08, 0.28, 0.5) if overview else (0.70, 0.3, 0.28, 0.6)
    handles, labels = ax.get_legend_handles_labels()
    legend = fig.legend(handles, labels, loc="upper left", bbox_to_anchor=legend_at,
                        fontsize=8, frameon=False)  # fmt: skip
    legend.set_gid("legend-outside")
    if overview:
        _draw_overview(fig, rv, (lo, hi), (map_lo, map_hi))
    return fig


def _draw_layers(ax: Any, rv: Review) -> None:  # noqa: ANN401 - matplotlib Axes
    """Draw the markers' layers (step ids at the ellipses) and the robot's and object's paths."""
    from matplotlib.patches import Polygon  # noqa: PLC0415

    for kind, label, style in _LAYERS[1:]:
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
    for name, t_ns, path, colour in (
        ("robot", rv.robot_t, rv.robot_path, "#1f77b4"),
        ("object", rv.object_t, rv.object_path, "#ff7f0e"),
    ):
        if len(path):
            broken = _broken(t_ns, path) if len(t_ns) == len(path) else path
            step = max(1, len(broken) // 4000)
            (line,) = ax.plot(broken[::step, 0], broken[::step, 1], color=colour, lw=1.2,
                              label=f"{name} path")  # fmt: skip
            line.set_gid(f"{name}-path")


def _draw_overview(
    fig: Any,  # noqa: ANN401 - a matplotlib Figure
    rv: Review,
    view: tuple[FloatArray, FloatArray],
    whole: tuple[FloatArray, FloatArray],
) -> None:
    """Draw the whole map beside the view, the viewed area outlined in red."""
    from matplotlib.patches import Rectangle  # noqa: PLC0415

    (lo, hi), (map_lo, map_hi) = view, whole
    ov = fig.add_axes((0.72, 0.62, 0.26, 0.34))
    _draw_obstacles(ov, rv, gid="overview-obstacles")
    box = Rectangle(tuple(lo), *(hi - lo), fill=False, edgecolor="#d62728", lw=1.2)
    box.set_gid("overview-work-area")
    ov.add_patch(box)
    ov.set_xlim(map_lo[0], map_hi[0])
    ov.set_ylim(map_lo[1], map_hi[1])
    ov.set_aspect("equal")
    ov.set_title("whole map; red: the view", fontsize=8)
    ov.tick_params(labelsize=6)


def _speeds(t_ns: npt.NDArray[np.int64], poses: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return each sample's time (s) and planar speed (m/s), NaN across resets."""
    ts: list[FloatArray] = []
    vs: list[FloatArray] = []
    gap = np.full(1, np.nan)
    for seg in motion_segments(t_ns, poses):
        t = t_ns[seg].astype(np.float64) / 1e9
        if len(t) >= 2:
            v = np.hypot(*np.diff(poses[seg, :2], axis=0).T) / np.maximum(np.diff(t), 1e-9)
            ts += [t[1:], gap]
            vs += [v, gap]
    if not ts:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(ts), np.concatenate(vs)


def _svg_time(rv: Review) -> str:
    """Return the time plots (:func:`time_figure`) as inline SVG, or nothing."""
    fig = time_figure(rv)
    return "" if fig is None else _svg(fig)


def time_figure(rv: Review) -> Any:  # noqa: ANN401 - a matplotlib Figure, or None
    """Plot speeds (robot, object) and the commands over time, seconds from the log's start."""
    if not len(rv.robot_t) and not len(rv.command_t):
        return None
    stamps = [a[0] for a in (rv.robot_t, rv.object_t, rv.command_t) if len(a)]
    t0 = min(stamps) / 1e9
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10.5, 4.5), dpi=100, sharex=True)
    for name, t_ns, path, colour in (
        ("robot", rv.robot_t, rv.robot_path, "#1f77b4"),
        ("object", rv.object_t, rv.object_path, "#ff7f0e"),
    ):
        if len(t_ns) == len(path) and len(t_ns) >= 2:
            t, v = _speeds(t_ns, path)
            (line,) = top.plot(t - t0, v, color=colour, lw=0.8, label=f"{name} speed")
            line.set_gid(f"{name}-speed")
    top.set_ylabel("speed (m/s)")
    top.grid(True, lw=0.3)
    top.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    if len(rv.command_t):
        t = rv.command_t / 1e9 - t0
        for k, (name, colour) in enumerate(
            (("vx (m/s)", "#1f77b4"), ("vy (m/s)", "#ff7f0e"), ("ω (rad/s)", "#2ca02c"))
        ):
            (line,) = bottom.step(t, rv.commands[:, k], where="post", color=colour, lw=0.8,
                                  label=f"command {name}")  # fmt: skip
            line.set_gid(f"command-{k}")
    bottom.set_ylabel("command")
    bottom.set_xlabel("time (s from the log's start)")
    bottom.grid(True, lw=0.3)
    bottom.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return fig


def _svg_d2(values: list[float], thresholds: list[float]) -> str:
    """Draw d² per step against each step's threshold (and χ²₃), values labelled."""
    if not values:
        return ""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10.5, 3.0), dpi=100)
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
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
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


def _table(rows: list[dict[str, Any]]) -> str:
    """Return rows (one dict each, the same keys) as an HTML table, units in the headers."""
    if not rows:
        return ""
    keys = list(rows[0])

    def head(key: str) -> str:
        unit = " (m)" if key.endswith("_m") else " (s)" if key.endswith("_s") else ""
        unit = " (°)" if key.endswith("_rad") else unit
        return html.escape(_label(key) + unit)

    def cell(key: str, value: Any) -> str:  # noqa: ANN401 - a row's value
        text = _cell(key, value)
        for unit in (" m", " s", "°"):  # the header has the unit
            if not key.endswith(("_m", "_s", "_rad")):
                break
            text = text.removesuffix(unit)
        return html.escape(text)

    body = "".join(
        "<tr>" + "".join(f"<td>{cell(k, r.get(k))}</td>" for k in keys) + "</tr>" for r in rows
    )
    return f'<table id="rows"><tr>{"".join(f"<th>{head(k)}</th>" for k in keys)}</tr>{body}</table>'


def to_html(rv: Review) -> str:
    """Return the self-contained HTML report."""
    rows = "".join(
        f"<tr><th>{html.escape(_label(str(k)))}</th><td>{html.escape(_cell(str(k), v))}</td></tr>"
        for k, v in rv.summary.items()
    )
    d2 = _svg_d2(rv.d2, rv.thresholds)
    d2_block = f'<h2>d² per step</h2><div id="d2">{d2}</div>' if d2 else ""
    time_plot = _svg_time(rv)
    time_block = (
        f'<h2>speeds and commands</h2><div id="time">{time_plot}</div>' if time_plot else ""
    )
    what = "steps" if rv.kind == "execution" else "trials"
    table = _table(rv.rows)
    table_block = f"<h2>{what}</h2>{table}" if table else ""
    ellipses = bool(rv.shapes.get("ellipses") or rv.shapes.get("expected"))
    caption = (
        "<p>Zoomed to the work area; the legend names what is drawn; numbers at the red "
        "ellipses are step ids (from 0).</p>"
        if ellipses
        else "<p>Zoomed to the work area; the legend names what is drawn; paths break where "
        "the log has no motion (the resets between trials).</p>"
    )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>pushlog review: {html.escape(Path(rv.path).name)}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}th,td{{padding:2px 8px;text-align:left;border-bottom:1px solid #ddd}}</style>
</head><body>
<h1>{html.escape(rv.kind)}: {html.escape(Path(rv.path).name)}</h1>
<table id="summary">{rows}</table>
<h2>top-down view (map frame)</h2>
<div id="map">{_svg_map(rv)}</div>
{caption}
{d2_block}
{time_block}
{table_block}
</body></html>
"""
