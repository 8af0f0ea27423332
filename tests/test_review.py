"""pushlog review: terminal summary and a self-contained HTML report, checked in Chromium."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.apps.review import Review, review, to_html
from pushlog.cli import cli
from tests.conftest import SAMPLES

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def test_review_of_a_trial_log() -> None:
    rv = review(SAMPLES / "chair_pushes.mcap")
    assert rv.kind == "trial log"
    assert rv.summary["trials"] == 3
    assert len(rv.object_path) == len(rv.robot_path) > 100
    page = to_html(rv)
    assert "<svg" in page and 'id="object-path"' in page and 'id="robot-path"' in page
    assert 'id="xtick_1"' in page and "x (m, map frame)" in page  # axes in metres
    assert 'xlink:href="http' not in page and "<script" not in page  # no network needed


def test_review_cli_json() -> None:
    for name in ("chair_pushes.mcap", "chair_pushes.bag"):
        r = CliRunner().invoke(cli, ["review", "--json", str(SAMPLES / name)])
        assert r.exit_code == 0, r.output
        assert '"kind": "trial log"' in r.output and '"trials": 3' in r.output


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is installed by `make test`")
def test_html_report_loads_and_draws_in_chromium(tmp_path: Path) -> None:
    out = tmp_path / "report.html"
    r = CliRunner().invoke(cli, ["review", str(SAMPLES / "chair_pushes.mcap"), "--html", str(out)])
    assert r.exit_code == 0, r.output
    assert CHROMIUM is not None
    profile = tmp_path / "profile"
    dom = subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", out.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert dom.returncode == 0, dom.stderr[-500:]
    assert '<div id="map"><svg' in dom.stdout and 'id="object-path"' in dom.stdout
    assert 'id="axes_1"' in dom.stdout and 'id="legend_1"' in dom.stdout
    assert "Uncaught" not in dom.stderr
    shot = tmp_path / "shot.png"
    subprocess.run(
        [
            CHROMIUM,
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={shot}",
            "--window-size=800,1000",
            out.as_uri(),
        ],
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert shot.read_bytes()[:4] == b"\x89PNG" and shot.stat().st_size > 5000
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("L"))
    assert pixels.std() > 10 and (pixels < 128).mean() > 0.005  # something dark is drawn


def test_each_steps_threshold_comes_from_its_at_rest_event() -> None:
    from pushlog.apps.review import Review, step_thresholds
    from pushlog.execution.params import CHI2_3_95
    from pushlog.types import EventKind, TrialEvent

    def rest(k: int, detail: str) -> TrialEvent:
        return TrialEvent(k, EventKind.AT_REST, "chair", 3, k, detail)

    events = [
        TrialEvent(0, EventKind.PUSH_START, "chair", 3, 0, "sequence 3"),
        rest(1, "d2=30.100 threshold=25.560"),
        rest(2, "d2=2.000 threshold=33.900"),
    ]
    assert step_thresholds(events, 2) == [25.56, 33.9]
    old = [rest(1, "d2=30.100"), rest(2, "d2=2.000")]  # logs from before the thresholds
    assert step_thresholds(old, 2) == [CHI2_3_95, CHI2_3_95]
    assert step_thresholds(events, 3) == [CHI2_3_95] * 3  # fewer events than steps
    # the report's d² plot draws the per-step thresholds when they differ from χ²₃
    page = to_html(Review("x.mcap", "execution", {}, d2=[30.1, 2.0], thresholds=[25.56, 33.9]))
    assert "the step&#x27;s threshold" in page or "the step's threshold" in page


def _room_with_a_reset() -> Review:
    """A 15 m room (four walls) and 2 m of work in it: the robot drives 0.5 m, is reset (a
    second's gap, 2 m away) and drives on; the object is pushed 0.5 m in each trial."""
    from pushlog.apps.review import trial_rows
    from pushlog.types import EventKind, TrialEvent

    walls = [
        [(0.0, 0.0), (15.0, 0.0), (15.0, 0.2), (0.0, 0.2)],
        [(0.0, 14.8), (15.0, 14.8), (15.0, 15.0), (0.0, 15.0)],
        [(0.0, 0.0), (0.2, 0.0), (0.2, 15.0), (0.0, 15.0)],
        [(14.8, 0.0), (15.0, 0.0), (15.0, 15.0), (14.8, 15.0)],
    ]
    t = np.concatenate([np.arange(30), np.arange(30) + 60]) * 33_333_333 + 10**18
    x = np.concatenate([np.linspace(5.0, 5.5, 30), np.linspace(5.0, 5.5, 30)])
    y = np.concatenate([np.full(30, 5.0), np.full(30, 7.0)])
    robot = np.column_stack([x, y, np.zeros(60)])
    obj = robot.copy()
    obj[:, 0] = np.concatenate([np.linspace(5.5, 6.0, 30), np.linspace(5.5, 6.0, 30)])
    events = [
        TrialEvent(int(t[0]), EventKind.TRIAL_START, "chair", 0, 0, ""),
        TrialEvent(int(t[29]), EventKind.TRIAL_END, "chair", 0, 0, ""),
        TrialEvent(int(t[30]), EventKind.TRIAL_START, "chair", 1, 1, ""),
        TrialEvent(int(t[59]), EventKind.TRIAL_END, "chair", 1, 1, ""),
    ]
    return Review(
        "room.mcap", "trial log", {}, shapes={"obstacles": walls}, robot_path=robot,
        object_path=obj,
        robot_t=t, object_t=t, command_t=t, commands=np.zeros((60, 3)),
        rows=trial_rows(events, t, obj),
    )  # fmt: skip


def test_the_report_zooms_to_the_work_area_and_keeps_the_legend_off_the_data() -> None:
    from pushlog.apps.review import map_figure, time_figure

    rv = _room_with_a_reset()
    fig = map_figure(rv)
    main, overview = fig.axes
    (x0, x1), (y0, y1) = main.get_xlim(), main.get_ylim()
    # the work (x 5–6, y 5–7) and a metre around it, not the 15 m room
    assert (x0, x1, y0, y1) == pytest.approx((4.0, 7.0, 4.0, 8.0))
    assert overview.get_xlim() == (0.0, 15.0)  # the whole room beside it, the view outlined
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    assert not legend.overlaps(main.get_window_extent(renderer))
    robot_line, _ = main.get_lines()
    xs = robot_line.get_xdata()
    assert np.isnan(xs).sum() == 2 and np.isnan(xs[30])  # broken at the reset (and the end)
    speed_lines = time_figure(rv).axes[0].get_lines()
    assert all(np.nanmax(line.get_ydata()) < 1.0 for line in speed_lines)  # no 2 m jump


def test_the_report_tabulates_trials_and_names_only_what_it_draws() -> None:
    rv = _room_with_a_reset()
    assert [(r["trial"], round(r["moved_m"], 3)) for r in rv.rows] == [(0, 0.5), (1, 0.5)]
    assert [round(r["duration_s"], 3) for r in rv.rows] == [0.967, 0.967]
    page = to_html(rv)
    assert '<table id="rows">' in page and "<th>moved (m)</th>" in page
    assert "red ellipses" not in page  # a trial log draws none
    assert 'id="robot-speed"' in page and 'id="command-0"' in page
