"""``pushlog serve``: a planner loaded once, answering JSON lines on stdin and on a socket."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlog.io.store.library import save_library
from pushlog.io.store.plan import read_plan
from pushlog.types.library import Library
from tests.conftest import reachable_goal

MAPS = Path(__file__).resolve().parents[1] / "datasets" / "maps"
EXE = [sys.executable, "-m", "pushlog.cli"]
VOLATILE = {"planning_time_s", "id", "ok", "out"}  # the clock, and the serve-only fields


def _setup(tmp_path: Path, chair: Library) -> tuple[Path, Path, list[float], list[float]]:
    lib = tmp_path / "lib"
    save_library(chair, lib)
    start = np.array([7.5, 7.5, 0.0])
    return lib, MAPS / "empty_15x15.yaml", start.tolist(), reachable_goal(chair, start).tolist()


def _plan_json(lib: Path, world: Path, start: list[float], goal: list[float], *extra: str) -> dict:
    poses = ["--start", *map(str, start), "--goal", *map(str, goal)]
    run = subprocess.run(
        [*EXE, "plan", "--library", str(lib), "--map", str(world), "--json", *extra, *poses],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    doc: dict = json.loads(run.stdout)
    return doc


def test_serve_answers_each_line_as_pushlog_plan_does(tmp_path: Path, chair: Library) -> None:
    lib, world, start, goal = _setup(tmp_path, chair)
    requests = [
        {"id": "a", "start": start, "goal": goal},
        {"id": "b", "start": start, "goal": goal, "seed": 3, "improve": 500},
        {"id": "c", "start": start, "goal": [float("nan"), 0, 0]},  # not JSON's number: NaN
        {"id": "d", "start": start},
        {"id": "e", "start": start, "goal": goal, "tries": 0},
        {"id": "f", "start": start, "goal": goal, "colour": "red"},
        {"id": "g", "start": start, "goal": goal, "out": str(tmp_path / "plan.mcap")},
    ]
    lines = [json.dumps(r) for r in requests] + ["not json at all"]
    run = subprocess.run(
        [*EXE, "serve", "--library", str(lib), "--map", str(world)],
        input="\n".join(lines) + "\n",
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    answers = [json.loads(line) for line in run.stdout.splitlines()]
    assert [a["id"] for a in answers] == ["a", "b", "c", "d", "e", "f", "g", None]  # in order
    a, b, c, d, e, f, g, h = answers
    one_shot = _plan_json(lib, world, start, goal)
    assert a["ok"] and {k: v for k, v in a.items() if k not in VOLATILE} == {
        k: v for k, v in one_shot.items() if k not in VOLATILE
    }
    improved = _plan_json(lib, world, start, goal, "--seed", "3", "--improve", "500")
    assert {k: v for k, v in b.items() if k not in VOLATILE} == {
        k: v for k, v in improved.items() if k not in VOLATILE
    }
    # bad requests: one line each, naming the field, and the server goes on
    assert not c["ok"] and "'goal' must be [x, y, theta], three finite numbers" in c["error"]
    assert (
        "'goal' is missing" in d["error"]
        and "'tries' must be an integer in [1, 100]" in (e["error"])
    )
    assert "unknown field(s) ['colour']" in f["error"]
    assert h["error"].startswith("request 8: not JSON")
    assert all("\n" not in x.get("error", "") for x in answers)
    # a plan file on request, the same plan as the answer's
    assert g["ok"] and g["out"] == str(tmp_path / "plan.mcap")
    stored = read_plan(tmp_path / "plan.mcap")
    assert [s.sequence_id for s in stored.steps] == [s["sequence_id"] for s in g["steps"]]


def test_serve_on_a_unix_socket(tmp_path: Path, chair: Library) -> None:
    lib, world, start, goal = _setup(tmp_path, chair)
    path = tmp_path / "planner.sock"
    proc = subprocess.Popen(
        [*EXE, "serve", "--library", str(lib), "--map", str(world), "--socket", str(path)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # the note comes once it listens
        assert f"on {path}" in line, line
        with socket.socket(socket.AF_UNIX) as s:
            s.connect(str(path))
            f = s.makefile("rw")
            for k in range(2):
                f.write(json.dumps({"id": k, "start": start, "goal": goal, "seed": k}) + "\n")
                f.flush()
                answer = json.loads(f.readline())
                assert answer["id"] == k and answer["ok"] and answer["pushes"] >= 1
        proc.terminate()
        assert proc.wait(timeout=60) == 0
    finally:
        proc.kill()
    assert not path.exists()  # the socket file is removed on SIGTERM
    # a file in the way is refused, named, and left alone
    path.write_text("mine")
    run = subprocess.run(
        [*EXE, "serve", "--library", str(lib), "--map", str(world), "--socket", str(path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert run.returncode == 2 and "not a socket" in run.stderr and path.read_text() == "mine"


def test_serve_refuses_a_missing_library_in_one_line(tmp_path: Path) -> None:
    run = subprocess.run(
        [
            *EXE,
            "serve",
            "--library",
            str(tmp_path / "none"),
            "--map",
            str(MAPS / "small_room.yaml"),
        ],
        capture_output=True,
        text=True,
        check=False,
        input="",
    )
    assert run.returncode == 2 and run.stderr.startswith("pushlog: error: ")
    assert run.stderr.count("\n") == 1 and run.stdout == ""


@pytest.mark.parametrize("field", ["start", "goal"])
def test_the_python_api_answers_without_raising(tmp_path: Path, chair: Library, field: str) -> None:
    from pushlog.api import PlanService

    lib, world, start, goal = _setup(tmp_path, chair)
    service = PlanService(lib, world)
    request: dict[str, object] = {"start": start, "goal": goal, field: [1, 2]}
    answer = service.answer(request)
    assert answer["ok"] is False and f"'{field}' must be [x, y, theta]" in str(answer["error"])
    assert service.answer({"start": start, "goal": goal})["ok"] is True
