"""``pushlog review``: a summary of any pushlog MCAP, and a self-contained HTML report.

The kind is told from the file: a plan has ``/pushlog/plan``, an execution log the
``pushlog.execute`` metadata, a trial log ``/pushlog/events``. The report needs no network
(no CDN, no script): one HTML file with an inline SVG top-down view (obstacles, robot and
object trajectories, plan ghosts, 3σ ellipses, start and goal) and, for executions, an SVG
chart of d² per step against the χ² threshold.
"""

from __future__ import annotations

import html
import json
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
    return Review(str(path), kind, meta, summary, shapes, robot, obj, d2)


def _svg_map(rv: Review, size: int = 640) -> str:
    pts = [p for group in rv.shapes.values() for shape in group for p in shape]
    pts += [(float(x), float(y)) for x, y, _ in rv.robot_path] + [
        (float(x), float(y)) for x, y, _ in rv.object_path
    ]
    if not pts:
        return "<p>nothing to draw</p>"
    xy = np.array(pts)
    x0, y0 = xy.min(axis=0) - 0.5
    x1, y1 = xy.max(axis=0) + 0.5
    scale = size / max(x1 - x0, y1 - y0)

    def tx(p: tuple[float, float]) -> str:
        return f"{(p[0] - x0) * scale:.1f},{(y1 - p[1]) * scale:.1f}"

    styles = {
        "obstacles": 'fill="#bbb" stroke="#777"',
        "ghosts": 'fill="none" stroke="#4477ff" stroke-opacity="0.35"',
        "ellipses": 'fill="none" stroke="#d62728"',
        "expected": 'fill="none" stroke="#d62728"',
        "start": 'fill="none" stroke="#1f77b4" stroke-width="2"',
        "goal": 'fill="none" stroke="#2ca02c" stroke-width="2"',
    }
    parts = [
        f'<svg id="map" xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" style="background:#fafafa">'
    ]
    for kind, group in rv.shapes.items():
        style = styles.get(kind, 'fill="none" stroke="#999"')
        parts.extend(
            f'<polygon class="{html.escape(kind)}" points="{" ".join(tx(p) for p in shape)}" {style}/>'
            for shape in group
        )
    for name, path, colour in (
        ("robot", rv.robot_path, "#1f77b4"),
        ("object", rv.object_path, "#ff7f0e"),
    ):
        if len(path):
            step = max(1, len(path) // 2000)
            line = " ".join(tx((float(p[0]), float(p[1]))) for p in path[::step])
            parts.append(
                f'<polyline class="{name}" points="{line}" fill="none" stroke="{colour}" stroke-width="1.5"/>'
            )
    parts.append("</svg>")
    return "\n".join(parts)


def _svg_d2(values: list[float], width: int = 640, height: int = 200) -> str:
    if not values:
        return ""
    top = max(*(min(v, 100.0) for v in values), CHI2) * 1.1
    xs = [20 + i * (width - 40) / max(1, len(values) - 1) for i in range(len(values))]
    ys = [height - 20 - min(v, 100.0) / top * (height - 40) for v in values]
    thr = height - 20 - CHI2 / top * (height - 40)
    dots = "".join(
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3" fill="{"#d62728" if v > CHI2 else "#2ca02c"}"/>'
        for x, y, v in zip(xs, ys, values, strict=True)
    )
    line = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs, ys, strict=True))
    return (
        f'<svg id="d2" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" style="background:#fafafa">'
        f'<line x1="20" y1="{thr:.1f}" x2="{width - 20}" y2="{thr:.1f}" stroke="#999" stroke-dasharray="4"/>'
        f'<text x="{width - 150}" y="{thr - 4:.1f}" font-size="11">χ² threshold {CHI2:.2f}</text>'
        f'<polyline points="{line}" fill="none" stroke="#555"/>{dots}</svg>'
    )


def to_html(rv: Review) -> str:
    """Return the self-contained HTML report."""
    rows = "".join(
        f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(json.dumps(v))}</td></tr>"
        for k, v in rv.summary.items()
    )
    d2 = _svg_d2(rv.d2)
    d2_block = f"<h2>d² per step</h2>{d2}" if d2 else ""
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>pushlog review: {html.escape(Path(rv.path).name)}</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}th,td{{padding:2px 8px;text-align:left;border-bottom:1px solid #ddd}}</style>
</head><body>
<h1>{html.escape(rv.kind)}: {html.escape(Path(rv.path).name)}</h1>
<table id="summary">{rows}</table>
<h2>top-down view (map frame)</h2>
{_svg_map(rv)}
<p>blue: robot path; orange: object path; grey: obstacles; faint blue: plan ghosts; red: 3σ ellipses; blue/green outlines: start and goal</p>
{d2_block}
</body></html>
"""
