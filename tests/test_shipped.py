"""Shipped data: every command finds maps, suites and pipelines from any directory."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pushlog.apps.bench import load_suite
from pushlog.cli import cli
from pushlog.errors import ConfigError
from pushlog.io.maps import load_world
from pushlog.io.store.library import save_library
from pushlog.io.store.plan import plan_inputs, read_plan
from pushlog.io.topicmap import load_topic_map
from pushlog.shipped import CHECKOUT_NAMES, DATA, catalogue, resolve
from pushlog.types.library import Library

ROOT = Path(__file__).resolve().parents[1]


def test_the_checkout_shows_the_shipped_folders_under_their_names() -> None:
    for prefix, folder in CHECKOUT_NAMES.items():
        assert (ROOT / prefix).resolve() == (DATA / folder).resolve(), prefix
    assert (DATA / "pipelines" / "demo.yaml").is_file()


def test_checkout_names_resolve_outside_the_checkout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert resolve("datasets/maps/small_room.yaml") == DATA / "maps" / "small_room.yaml"
    assert resolve(Path("pipelines/sim.yaml")) == DATA / "pipelines" / "sim.yaml"
    assert resolve("package://pushlog/maps/doorways.yaml") == DATA / "maps" / "doorways.yaml"
    world = load_world("datasets/maps/small_room.yaml")
    assert (world.width, world.height) == (6.0, 6.0)
    ros = load_world("datasets/maps/ros/cluttered_room.yaml")  # its image, next to it
    assert ros.grid.occupied.any()
    assert load_suite(Path("datasets/bench/suite.yaml"))["objects"]
    tags = load_topic_map("pipelines/real-ros1-tags.yaml")  # its layout: ../objects/chair.yaml
    assert tags.object_name == "chair"
    assert tags.object.tags is not None
    assert tags.object.tags.layout_source.endswith("objects/chair.yaml")
    assert len(tags.object.tags.layout) >= 4


def test_a_file_of_the_users_wins_and_unknown_paths_stay_as_given(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    mine = Path("datasets/maps/small_room.yaml")
    mine.parent.mkdir(parents=True)
    mine.write_text("size: [3.0, 2.0]\nobstacles: []\n")
    assert resolve(mine) == mine
    assert load_world(mine).width == 3.0
    assert resolve("datasets/maps/nowhere.yaml") == Path("datasets/maps/nowhere.yaml")
    assert resolve("datasets/maps") == Path("datasets/maps")  # a folder is not a file name
    with pytest.raises(ConfigError, match=r"datasets/maps/nowhere\.yaml"):
        load_world("datasets/maps/nowhere.yaml")


def test_catalogue_lists_what_resolve_finds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    files = catalogue()
    assert "datasets/maps/small_room.yaml" in files["maps"]
    assert "foxglove/pushlog-layout.json" in files["foxglove"]
    for names in files.values():
        for name in names:
            assert resolve(name).is_file(), name


def test_data_command_prints_installed_paths(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    listed = CliRunner().invoke(cli, ["data", "--json"])
    assert listed.exit_code == 0, listed.output
    assert "pipelines/demo.yaml" in json.loads(listed.output)["pipelines"]
    one = CliRunner().invoke(cli, ["data", "foxglove/pushlog-layout.json"])
    assert one.exit_code == 0
    assert json.loads(Path(one.output.strip()).read_text())["configById"]
    missing = CliRunner().invoke(cli, ["data", "maps/none.yaml"])
    assert missing.exit_code != 0
    assert "not a shipped file" in str(missing.exception or missing.output)


def test_plan_and_execute_find_a_shipped_map_from_any_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, library: Library
) -> None:
    monkeypatch.chdir(tmp_path)
    save_library(library, Path("lib"))
    start, goal = np.array([1.5, 1.5, 0.0]), np.array([2.5, 1.5, 0.0])
    args = ["plan", "--library", "lib", "--map", "datasets/maps/small_room.yaml"]
    poses = ["--start", *map(str, start), "--goal", *map(str, goal), "--out", "plan.mcap"]
    result = CliRunner().invoke(cli, [*args, *poses])
    assert result.exit_code in {0, 3}, result.output  # solved, or no plan: the map was found
    stored = read_plan(Path("plan.mcap"))
    assert stored.metadata["map"] == "datasets/maps/small_room.yaml"  # as the user gave it
    lib_path, map_path = plan_inputs(Path("plan.mcap"), stored, None, None)
    assert lib_path == Path("lib")
    assert map_path == DATA / "maps" / "small_room.yaml"
