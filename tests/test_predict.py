"""Predicting a plan's execution in the recording's model (pushlog.execution.predict)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.execution.params import ExecuteParams
from pushlog.execution.predict import ModelRobot, predict_execution
from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import scene_world
from pushlog.types import EventKind
from pushlog.types.library import Library
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def _straight(library: Library):
    return max(
        (s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )


def test_a_model_push_lands_where_one_of_its_recorded_trials_did(library: Library) -> None:
    world = load_world(MAPS / "empty_15x15.yaml")
    q = _straight(library)
    start = np.array([7.5, 7.5, 0.3])
    finals = {tuple(np.round(se2.compose(start, np.array(t.final)), 9)) for t in q.trials if t.used}
    assert len(finals) == 3
    seen = set()
    for k in range(40):
        robot = ModelRobot(world, library, start, start, np.random.default_rng(k))
        robot.event(EventKind.PUSH_START, 0, "", q.sequence_id)
        robot.play(q.sequence.command)
        landed = tuple(np.round(robot.observe(), 9))
        assert landed in finals
        seen.add(landed)
        assert not robot.collisions()
    assert seen == finals  # every recorded outcome is drawn, not only the mean


def test_twins_that_play_the_same_commands_land_where_each_ones_trials_did(
    library: Library,
) -> None:
    """A mirrored pair replays identical commands from mirrored starts: the model must take
    the outcome of the sequence the push named, not of whichever has those commands (it
    did, and predicted deviations on the first push of most runs)."""
    q = _straight(library)
    twin = dataclasses.replace(
        q,
        sequence=dataclasses.replace(q.sequence, sequence_id=999),
        trials=tuple(
            dataclasses.replace(t, final=(float(t.final[0]), -0.3, -0.2)) for t in q.trials
        ),
    )
    lib = dataclasses.replace(library, sequences=(*library.sequences, twin))
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([7.5, 7.5, 0.0])
    for sid, y in ((q.sequence_id, 0.0), (999, -0.3)):
        robot = ModelRobot(world, lib, start, start, np.random.default_rng(0))
        robot.event(EventKind.PUSH_START, 0, "", sid)
        robot.play(q.sequence.command)
        assert robot.observe()[1] - start[1] == pytest.approx(y, abs=1e-9)


def test_a_model_push_into_a_wall_stops_before_it(library: Library) -> None:
    """A wall 0.6 m ahead of a 0.9 m push: the object rests clear of it, short of the
    drawn outcome, and the contact is counted (shapely, not the raster, as the oracle)."""
    import shapely

    from pushlog.planning.world import polygon_at

    q = _straight(library)
    world = scene_world(
        {"size": [10.0, 10.0], "obstacles": [{"box": {"center": [5.9, 5.0], "size": [0.2, 4.0]}}]},
        Path("wall.yaml"),
    )
    front = float(np.asarray(library.object_footprint)[:, 0].max())
    start = np.array([5.8 - front - 0.3, 5.0, 0.0])  # 0.3 m of a 0.9 m push to the wall
    robot = ModelRobot(world, library, start, start, np.random.default_rng(0))
    robot.event(EventKind.PUSH_START, 0, "", q.sequence_id)
    robot.play(q.sequence.command)
    rest = robot.observe()
    assert q.stats.mean[0] > 0.8
    assert 0.2 < rest[0] - start[0] <= 0.3
    wall = shapely.box(5.8, 3.0, 6.0, 7.0)
    assert not polygon_at(library.object_footprint, rest).intersects(wall)
    assert len(robot.collisions()) == 1


def test_a_plan_whose_pushes_repeat_exactly_is_predicted_exactly(library: Library) -> None:
    """Every trial of every sequence landing on its mean: each model execution is the plan
    itself — placed every time, in the plan's own number of pushes, no replan."""
    exact = dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(
                s,
                trials=tuple(
                    dataclasses.replace(t, final=tuple(float(v) for v in s.stats.mean))
                    for t in s.trials
                ),
            )
            for s in library.sequences
        ),
    )
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([3.0, 7.5, 0.0])
    goal = np.array([6.5, 8.0, 0.4])
    first = plan(world, exact, start, goal, PlanParams(), seed=0)
    assert first.status is Status.EXACT
    pred = predict_execution(world, exact, first, ExecuteParams(), PlanParams(), 4, seed=0)
    assert (pred.placed, pred.mean_pushes, pred.mean_replans) == (4, len(first.steps), 0.0)


def test_a_prediction_is_seeded_and_spreads_with_the_recording(library: Library) -> None:
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([3.0, 7.5, 0.0])
    goal = np.array([11.0, 8.0, 0.5])
    first = plan(world, library, start, goal, PlanParams(), seed=0)
    a = predict_execution(world, library, first, ExecuteParams(), PlanParams(), 6, seed=1)
    assert a == predict_execution(world, library, first, ExecuteParams(), PlanParams(), 6, seed=1)
    assert a.runs == 6 and 0 <= a.placed <= 6 and a.plan_pushes == len(first.steps)
    assert a.mean_pushes >= 1 and a.p90_pushes >= a.mean_pushes - 1e-9
    with pytest.raises(ValueError, match="cannot predict 0 runs"):
        predict_execution(world, library, first, ExecuteParams(), PlanParams(), 0)


def test_calibration_on_hand_counted_runs() -> None:
    from pushlog.apps.bench import calibration, summary_markdown
    from tests.test_bench import run

    runs = [
        run("pushlog", 0, True, predicted_p=0.9, predicted_pushes=9.0, pushes=10),
        run("pushlog", 1, False, predicted_p=0.9, predicted_pushes=11.0, pushes=30),
        run("pushlog", 2, True, predicted_p=0.3, predicted_pushes=12.0, pushes=14),
        run("pushlog", 3, True),  # no prediction: left out
    ]
    cal = calibration(runs)
    assert cal is not None and cal["runs"] == 3
    assert cal["brier"] == pytest.approx((0.1**2 + 0.9**2 + 0.7**2) / 3)
    assert cal["predicted_pushes"] == pytest.approx(32 / 3)
    assert cal["executed_pushes"] == pytest.approx(18.0)
    assert [(b["runs"], b["placed"]) for b in cal["reliability"]] == [(1, 1.0), (2, 0.5)]
    assert "Brier score 0.437" in summary_markdown(runs)
    assert calibration(runs[3:]) is None
    assert math.isnan(run("pushlog", 0, True).predicted_p)


def test_plan_predict_prints_and_stores_the_prediction(library: Library, tmp_path: Path) -> None:
    from pushlog.cli import cli
    from pushlog.io.store.library import save_library
    from pushlog.io.store.plan import read_plan

    save_library(library, tmp_path / "lib")
    out = tmp_path / "plan.mcap"
    args = ["plan", "--library", str(tmp_path / "lib"), "--map", str(MAPS / "empty_15x15.yaml")]
    args += ["--start", "3", "7.5", "0", "--goal", "6.5", "8", "0.4", "--predict", "3"]
    res = CliRunner().invoke(cli, [*args, "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "predicted over 3 model executions" in res.stdout
    stored = read_plan(out).metadata["params"]["prediction"]
    assert stored["runs"] == 3 and 0.0 <= stored["p_place"] <= 1.0
    as_json = CliRunner().invoke(cli, [*args, "--json"])
    assert json.loads(as_json.stdout)["prediction"] == stored
