"""Executions are trials: an execution's pushes update the library they were planned with."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlog.apps.ingest import IngestParams, attribute_executed, execution_source, ingest
from pushlog.errors import PushlogError
from pushlog.execution.params import ExecuteParams
from pushlog.execution.policy import Execution
from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.io.reader import open_log
from pushlog.io.store.library import load_library, save_library
from pushlog.io.topicmap import TopicMap
from pushlog.library.build import BuildParams, build_library, update_library
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.sim.executor import execute
from pushlog.stages.trials import ClusterParams
from pushlog.types.library import EXECUTED, RECORDED, Library
from pushlog.types.plan import Status
from pushlog.types.trials import TrialsDataset

pytestmark = pytest.mark.sim
MAPS = Path(__file__).resolve().parents[2] / "datasets" / "maps"


@pytest.fixture(scope="module")
def run(chair: Library, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Execution]:
    """An execution of a three-push plan with the chair library, and its log."""
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([7.5, 7.5, 0.0])
    a, b = chair.kept[0], chair.kept[1]
    goal = se2.compose(se2.compose(se2.compose(start, a.stats.mean), b.stats.mean), a.stats.mean)
    first = plan(world, chair, start, goal, PlanParams(), seed=1)
    assert first.status is Status.EXACT
    out = tmp_path_factory.mktemp("exec") / "run.mcap"
    result = execute(
        world, chair, start, goal, first, ExecuteParams(max_pushes=6), PlanParams(), 0, out
    )
    assert result.pushes >= 2
    return out, result


@pytest.fixture(scope="module")
def executed(run: tuple[Path, Execution]) -> TrialsDataset:
    return ingest([run[0]], TopicMap(), IngestParams())


def test_an_execution_log_names_its_library_and_each_push_its_sequence(
    chair: Library, run: tuple[Path, Execution], executed: TrialsDataset
) -> None:
    _, result = run
    assert [t.sequence_id for t in executed.trials] == [s.sequence_id for s in result.steps]
    assert {t.origin for t in executed.trials} == {EXECUTED}
    assert {t.library for t in executed.trials} == {chair.content_id()}
    # one configuration per sequence pushed, not one for the whole execution
    assert len(set(executed.configurations)) == len({s.sequence_id for s in result.steps})
    assert executed.logs[0].grouping == "executed" and executed.logs[0].off_sequence == 0


def test_updating_with_executions_equals_building_at_once(
    chair_log: Path, chair: Library, run: tuple[Path, Execution], executed: TrialsDataset
) -> None:
    updated = update_library(chair, executed, BuildParams())
    at_once = build_library(ingest([chair_log, run[0]], TopicMap(), IngestParams()), BuildParams())
    assert updated.content_id() == at_once.content_id()
    assert len(updated.sequences) == len(chair.sequences)  # merged, no new sequence
    pushed = {s.sequence_id for s in run[1].steps}
    for old, new in zip(chair.sequences, updated.sequences, strict=True):
        added = [t for t in new.trials if t.origin == EXECUTED]
        assert [t.origin for t in new.trials[: len(old.trials)]] == [RECORDED] * len(old.trials)
        assert bool(added) == (old.sequence_id in pushed)
        assert {t.log for t in added} <= {str(run[0])}
        assert new.stats.n == old.stats.n + sum(t.used for t in added)
    assert updated.content_id() != chair.content_id()


def test_executions_of_another_library_or_object_are_refused(
    chair: Library, executed: TrialsDataset
) -> None:
    updated = update_library(chair, executed, BuildParams())
    with pytest.raises(PushlogError, match="executions made with library"):
        update_library(updated, executed, BuildParams())  # the same executions twice
    assert executed.obj is not None
    cart = dataclasses.replace(executed, obj=dataclasses.replace(executed.obj, name="cart"))
    with pytest.raises(PushlogError, match="trials are of 'cart'"):
        update_library(chair, cart, BuildParams())


def test_a_push_started_off_its_sequence_is_its_own_configuration(
    chair: Library, run: tuple[Path, Execution], executed: TrialsDataset
) -> None:
    with open_log(run[0]) as reader:
        src = execution_source(reader.metadata, str(run[0]))
    assert src is not None
    seq = executed.trials[0].sequence_id
    p = ClusterParams()
    # the recorded start moved by just more than the tolerance: no longer a trial of it
    for shift, attributed in ((0.9 * p.position, True), (1.1 * p.position + 0.01, False)):
        starts = dict(src.sequence_starts)
        starts[seq] = executed.trials[0].robot_in_object[0] + np.array([shift, 0.0, 0.0])
        keys = [("x", t.sequence_id) for t in executed.trials[:1]]
        raw = [dataclasses.replace(t, sequence_id=-1) for t in executed.trials[:1]]
        raw = [dataclasses.replace(t, source_configuration=seq) for t in raw]
        trials, out_keys, off = attribute_executed(
            raw, keys, dataclasses.replace(src, sequence_starts=starts), p
        )
        assert (trials[0].sequence_id == seq) is attributed
        assert (out_keys[0] is not None) is attributed and off == (0 if attributed else 1)
        assert trials[0].origin == EXECUTED and trials[0].library == chair.content_id()


def test_the_cli_updates_a_library_from_an_execution(
    chair: Library, run: tuple[Path, Execution], tmp_path: Path
) -> None:
    lib_dir, trials_dir = tmp_path / "lib", tmp_path / "run_trials"
    save_library(chair, lib_dir)
    exe = [sys.executable, "-m", "pushlog.cli"]
    ingest_out = subprocess.run(
        [*exe, "ingest", str(run[0]), "--out", str(trials_dir)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert f"executed with library {chair.content_id()}" in ingest_out.stdout
    done = subprocess.run(
        [*exe, "build-library", "--update", str(lib_dir), str(trials_dir), "--json"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    summary = json.loads(done.stdout)
    assert summary["trials"]["executed"]["trials"] == run[1].pushes
    lib = load_library(lib_dir)
    assert sum(t.origin == EXECUTED for s in lib.sequences for t in s.trials) == run[1].pushes
    shown = subprocess.run(
        [*exe, "library", "show", str(lib_dir), "--json"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert sum(r["executed"] for r in json.loads(shown.stdout)) == run[1].pushes
    again = subprocess.run(
        [*exe, "build-library", "--update", str(lib_dir), str(trials_dir)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert again.returncode != 0 and "Traceback" not in again.stderr
    assert "executions made with library" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1


def test_rounds_plan_with_the_libraries_their_executions_updated(
    chair: Library, tmp_path: Path
) -> None:
    from pushlog.apps.bench import run_rounds
    from pushlog.apps.learning import round_rows, write_rounds

    save_library(chair, tmp_path / "chair")
    suite = {
        "objects": {"chair": {"library": str(tmp_path / "chair")}},
        "scenes": [str(MAPS / "empty_15x15.yaml")],
        "tasks_per_scene": 1,
        "distance": [1.0, 2.0],
        "max_pushes": 5,
        "max_replans": 2,
    }
    result = run_rounds(suite, 2)
    assert [(r.round, r.task_set) for r in result.runs] == [
        (1, "same"), (1, "fresh"), (2, "same"), (2, "fresh")
    ]  # fmt: skip
    same = [r for r in result.runs if r.task_set == "same"]
    fresh = [r for r in result.runs if r.task_set == "fresh"]
    assert same[0].start == same[1].start and same[0].goal == same[1].goal
    assert fresh[0].start != fresh[1].start  # drawn anew each round
    libs = result.libraries["chair"]
    assert len(libs) == 3 and libs[0].content_id() == chair.content_id()
    for r in (1, 2):  # each round's pushes are in the next library, as executed trials
        pushes = sum(x.pushes for x in result.runs if x.round == r)

        def executed(lib: Library) -> int:
            return sum(t.origin == EXECUTED for s in lib.sequences for t in s.trials)

        assert executed(libs[r]) - executed(libs[r - 1]) == pushes > 0
    rows = {(x["round"], x["tasks"]): x for x in round_rows(result.runs)}
    assert rows[(1, "all")]["pushes_judged"] == sum(x.pushes for x in result.runs if x.round == 1)
    write_rounds(result, tmp_path / "out")
    assert "Learning from executions" in (tmp_path / "out" / "summary.md").read_text()
    assert (tmp_path / "out" / "learning.png").stat().st_size > 10_000
    back = load_library(tmp_path / "out" / "libraries" / "chair" / "round2")
    assert back.content_id() == libs[2].content_id()
