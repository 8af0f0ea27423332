"""The bench's report: rates per object and family, failures by reason, pairs, collisions."""

from __future__ import annotations

from pathlib import Path

import pytest

from pushlog.apps.bench import (
    Run,
    breakdown,
    collisions,
    failures,
    paired,
    plan_params,
    suite_scenes,
    summary_markdown,
)
from pushlog.errors import ConfigError
from pushlog.types.library import Library


def run(planner: str, task: int, success: bool, **kw: object) -> Run:
    base: dict[str, object] = {
        "planner": planner,
        "scene": "office-0",
        "family": "office",
        "object": "chair",
        "task": task,
        "start": [1.0, 1.0, 0.0],
        "goal": [5.0, 1.0, 0.0],
        "planned": True,
        "success": success,
        "pushes": 10,
        "first_plan_pushes": 8,
        "replans": 2,
        "collisions": 0,
        "approach_collisions": 0,
        "push_collisions": 0,
        "hits": "",
        "planning_time_s": 0.1,
        "position_error_m": 0.1 if success else 2.0,
        "reason": "object within 0.2 m and π/9 of the goal"
        if success
        else "replan limit 20 reached",
    }
    base.update(kw)
    return Run(**base)  # type: ignore[arg-type]


def test_paired_counts_the_discordant_tasks() -> None:
    runs = [run("pushlog", k, True) for k in range(10)] + [
        run("baseline", k, k < 2) for k in range(10)
    ]
    pair = paired(runs)
    assert (pair["both"], pair["only_pushlog"], pair["only_baseline"], pair["neither"]) == (
        2,
        8,
        0,
        0,
    )
    assert pair["mcnemar_p"] == pytest.approx(2 * 0.5**8)  # exact two-sided binomial
    # a task run by one planner only is not a pair
    assert paired([*runs, run("pushlog", 99, True)])["tasks"] == 10


def test_failures_count_equal_causes_once() -> None:
    hemmed = (
        "no plan from the observed pose (NO_PLAN: no sequence is achievable from any node of "
        "the tree ({} nodes): the start is hemmed in)"
    )
    runs = [
        run("pushlog", 0, False, reason=hemmed.format(1), hemmed_in=True),
        run("pushlog", 1, False, reason=hemmed.format(37), hemmed_in=True),
        run("pushlog", 2, False),
        run("pushlog", 3, True),
        run("baseline", 0, False, planned=False, reason="no geometric path for the object"),
    ]
    rows = failures(runs)
    # the run's flag, not its text, says it was hemmed in: the long explanation is shortened
    shortened = "no plan from the observed pose: hemmed in (no sequence achievable from it)"
    assert rows[0] == {"planner": "pushlog", "reason": shortened, "runs": 2}
    assert rows[1] == {"planner": "pushlog", "reason": "replan limit # reached", "runs": 1}
    assert rows[2]["reason"].startswith("no first plan:")


def test_collisions_split_by_phase_and_body() -> None:
    runs = [
        run(
            "pushlog",
            0,
            False,
            collisions=3,
            hits="push:object>obstacle 3@4 (0.01 m); approach:robot>wall@1 (0.20 m); "
            "push:object>obstacle 7@5 (0.00 m)",
        ),
        run("baseline", 0, False, collisions=1, hits="push:robot>parked chair 1@2 (0.30 m)"),
    ]
    rows = collisions(runs)
    assert rows[0] == {
        "planner": "pushlog",
        "phase": "push",
        "body": "object",
        "hit": "obstacle",
        "onsets": 2,
    }
    assert {(r["phase"], r["body"], r["hit"]) for r in rows[1:]} == {
        ("approach", "robot", "wall"),
        ("push", "robot", "parked chair"),
    }


def test_breakdown_and_summary_per_family() -> None:
    runs = [run("pushlog", k, k % 2 == 0, family="ward" if k < 4 else "office") for k in range(8)]
    rows = breakdown(runs, "family")
    assert [(r["family"], r["runs"], r["placed"]) for r in rows] == [
        ("ward", 4, 2),
        ("office", 4, 2),
    ]
    text = summary_markdown(runs)
    assert "| ward | pushlog | 4 | 50 % (15–85 %)" in text
    assert "## Failures by reason" in text
    # executed over first-plan pushes: 10 / 8 over the placed runs
    assert "| 1.25 |" in text
    assert [r["planner"] for r in breakdown(runs, "object")] == ["pushlog"]  # no baseline rows


def test_suite_parameters_are_checked() -> None:
    assert plan_params({"plan": {"clearance": 0.1, "node_cap": 500}}).clearance == 0.1
    with pytest.raises(ConfigError, match="unknown planner parameters"):
        plan_params({"plan": {"clearence": 0.1}})
    with pytest.raises(ConfigError, match="malformed"):
        plan_params({"plan": {"zeta": "three"}})
    assert plan_params({"plan": {"mirror_twins": True}}).mirror_twins
    assert plan_params({}).mirror_twins  # the default
    assert not plan_params({"plan": {"mirror_twins": False}}).mirror_twins
    with pytest.raises(ConfigError, match="take true or false"):
        plan_params({"plan": {"mirror_twins": "false"}})
    with pytest.raises(ConfigError, match="listed twice"):
        suite_scenes({"scenes": [{"generate": "ward", "seed": 1}, {"generate": "ward", "seed": 1}]})


def test_a_suite_can_name_a_library_of_the_right_object(chair: Library, tmp_path: Path) -> None:
    from pushlog.apps.bench import _given_library
    from pushlog.io.store.library import save_library

    save_library(chair, tmp_path / "lib")
    assert len(_given_library("chair", {"library": str(tmp_path / "lib")}).kept) == len(chair.kept)
    with pytest.raises(ConfigError, match="is of the chair, not the cart"):
        _given_library("cart", {"library": str(tmp_path / "lib")})


def test_the_generalization_suite_has_the_promised_shape() -> None:
    from pushlog.apps.bench import load_suite

    root = Path(__file__).resolve().parent.parent
    suite = load_suite(root / "datasets" / "bench" / "generalization.yaml")
    worlds, families = suite_scenes(suite)
    assert len(worlds) >= 6 and len(set(families.values())) >= 3
    assert set(suite["objects"]) == {"chair", "cart", "trolley"}
    assert suite["tasks_per_scene"] >= 8
    assert all(w.source.startswith("generated:") for w in worlds.values())


def test_calibration_is_the_share_of_pushes_inside_the_95_percent_ellipsoid() -> None:
    from pushlog.apps.learning import round_rows, sequence_rows, step_d2

    def run(rnd: int, task_set: str, d2: str) -> Run:
        return Run(
            "pushlog", "s", "s", "chair", 0, [0, 0, 0], [1, 0, 0], True, True, 2, 2, 0, 0, 0,
            0, "", 0.1, 0.0, "", round=rnd, task_set=task_set, d2=d2,
        )  # fmt: skip

    runs = [
        run(1, "same", "3:7.80; 4:7.82; 3:1.0"),
        run(1, "fresh", "3:0.5"),
        run(2, "same", "4:9.0"),
    ]
    assert step_d2(runs[0]) == [(3, 7.80), (4, 7.82), (3, 1.0)]
    rows = {(r["round"], r["tasks"]): r for r in round_rows(runs)}
    assert rows[(1, "same")]["calibration"] == 2 / 3  # 7.80 inside, 7.82 outside χ²₃(0.95)
    assert rows[(1, "all")]["calibration"] == 3 / 4 and rows[(1, "all")]["pushes_judged"] == 4
    assert rows[(2, "same")]["calibration"] == 0.0 and (2, "fresh") not in rows
    per_seq = {(s["sequence"], s["round"]): s["calibration"] for s in sequence_rows(runs)}
    assert per_seq == {(3, 1): 1.0, (4, 1): 0.0, (4, 2): 0.0}


def test_per_library_seed_gives_each_draws_share_and_the_spread() -> None:
    from pushlog.apps.bench import per_seed

    # seed 1: 3 of 4 placed, seed 2: 1 of 4, seed 3: 4 of 4
    placed = {1: 3, 2: 1, 3: 4}
    runs = [
        run("pushlog", k, k < n, library_seed=seed) for seed, n in placed.items() for k in range(4)
    ]
    (row,) = per_seed(runs)
    assert (row["object"], row["runs"], row["placed"]) == ("chair", 12, 8)
    assert {s: v["placed"] for s, v in row["seeds"].items()} == placed
    assert (row["lowest"], row["highest"]) == (0.25, 1.0)
    text = summary_markdown(runs)
    assert "## Per library seed" in text
    assert (
        "| chair | pushlog | 67 % (39–86 %) | 75 % (4) | 25 % (4) | 100 % (4) | 25–100 % |" in text
    )
    # the same task with two libraries is two pairs, not one overwritten
    both = runs + [run("baseline", r.task, False, library_seed=r.library_seed) for r in runs]
    assert paired(both)["tasks"] == 12
    # one seed: no section
    assert per_seed([r for r in runs if r.library_seed == 1]) == []
    assert "## Per library seed" not in summary_markdown([r for r in runs if r.library_seed == 1])


def test_library_seeds_are_checked() -> None:
    from pushlog.apps.bench import library_draws, run_rounds

    suite = {"objects": {"chair": {"seed": 4}, "cart": {}}, "scenes": []}
    assert [(d.key, d.seed) for d in library_draws(suite)] == [("chair", 4), ("cart", 0)]
    draws = library_draws({**suite, "library_seeds": [2, 7]})
    assert [(d.key, d.name, d.seed, d.spec["seed"]) for d in draws] == [
        ("chair@2", "chair", 2, 2),
        ("chair@7", "chair", 7, 7),
        ("cart@2", "cart", 2, 2),
        ("cart@7", "cart", 7, 7),
    ]
    for bad in ([], [1, 1], [-1], ["1"], 3, [True]):
        with pytest.raises(ConfigError, match="library_seeds"):
            library_draws({**suite, "library_seeds": bad})
    with pytest.raises(ConfigError, match="no seed to draw it again"):
        library_draws({"objects": {"chair": {"library": "lib/"}}, "library_seeds": [1, 2]})
    with pytest.raises(ConfigError, match="--rounds learns one library"):
        run_rounds({**suite, "library_seeds": [1, 2]}, 1)


@pytest.mark.parametrize(
    "name",
    [
        "seeds.yaml",
        "user.yaml",
        "user-3-trials.yaml",
        "user-fresh.yaml",
        "user-fresh2.yaml",
        "user-dense.yaml",
    ],
)
def test_the_seed_suites_run_several_draws_of_every_object(name: str) -> None:
    from pushlog.apps.bench import library_draws, load_suite

    root = Path(__file__).resolve().parent.parent
    suite = load_suite(root / "datasets" / "bench" / name)
    draws = library_draws(suite)
    assert {d.name for d in draws} == {"chair", "cart", "trolley"}
    assert len({d.seed for d in draws}) >= 3
    assert 0 not in {d.seed for d in draws}  # not the generalization suite's own draw
    gen = load_suite(root / "datasets" / "bench" / "generalization.yaml")
    assert not set(suite_scenes(suite)[0]) & set(suite_scenes(gen)[0])  # other rooms


@pytest.mark.parametrize("name", ["user-fresh2.yaml", "user-dense.yaml"])
def test_the_judging_suites_share_no_library_draw_or_room_with_any_other(name: str) -> None:
    """user-fresh2.yaml and user-dense.yaml judge changes made on the other suites'
    failures: none of their library seeds or rooms may be one of another suite's."""
    from pushlog.apps.bench import library_draws, load_suite

    bench = Path(__file__).resolve().parent.parent / "datasets" / "bench"
    fresh = load_suite(bench / name)
    seeds = {d.seed for d in library_draws(fresh)}
    rooms = set(suite_scenes(fresh)[0])
    for other in sorted(bench.glob("*.yaml")):
        if other.name == name:
            continue
        suite = load_suite(other)
        assert not seeds & {d.seed for d in library_draws(suite)}, other.name
        assert not rooms & set(suite_scenes(suite)[0]), other.name


def test_bench_mirror_twins_refuses_rounds(tmp_path: Path) -> None:
    """`--rounds` learns into the recorded libraries, which have no twins: refused, exit 2."""
    from pushlog.cli import main

    suite = tmp_path / "s.yaml"
    suite.write_text(
        "objects: {chair: {configs: 7, trials: 3}}\nscenes: [datasets/maps/small_room.yaml]\n"
    )
    with pytest.raises(SystemExit) as stop:
        main(
            [
                "bench",
                "--suite",
                str(suite),
                "--rounds",
                "2",
                "--mirror-twins",
                "--out",
                str(tmp_path / "o"),
            ]
        )
    assert stop.value.code == 2
    assert not (tmp_path / "o").exists()
