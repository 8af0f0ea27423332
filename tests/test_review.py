"""pushlog review: terminal summary and a self-contained HTML report, checked in Chromium."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.cli import cli
from pushlog.review import review, to_html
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
    from pushlog.execution.monitor import CHI2_3_95
    from pushlog.review import Review, step_thresholds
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
