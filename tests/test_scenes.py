"""Generated scenes: seeded, of the promised shape, and connectivity of tasks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely

from pushlog.errors import ConfigError
from pushlog.planning.scenes import (
    FAMILIES,
    MIN_GAP,
    SceneSpec,
    connected,
    generate,
    generated_world,
    spec_from,
)
from pushlog.planning.world import scene_world


@pytest.mark.parametrize("family", FAMILIES)
def test_a_family_is_seeded_and_varies_with_the_seed(family: str) -> None:
    a, b = generate(SceneSpec(family, 3)), generate(SceneSpec(family, 3))
    assert a == b
    assert generate(SceneSpec(family, 4))["obstacles"] != a["obstacles"]
    world = generated_world(SceneSpec(family, 3))
    assert world.source == f"generated:{family}-3"
    assert len(world.obstacles) >= 3
    free = 1.0 - world.grid.occupied.mean()
    assert 0.4 < free < 0.97  # furnished, and still room to push


def test_office_furniture_keeps_the_gap_between_pieces() -> None:
    doc = generate(SceneSpec("office", 5, density=1.5))
    world = scene_world(doc, Path("office"))
    pieces = list(world.obstacles[: len(doc["obstacles"])])
    standing = [p for p in pieces if shapely.box(0.05, 0.05, 14.95, 14.95).contains(p)]
    assert len(standing) >= 6
    gaps = [a.distance(b) for i, a in enumerate(standing) for b in standing[i + 1 :]]
    assert min(gaps) >= MIN_GAP - 1e-6
    assert len(doc["objects"]) == 2
    assert {o["type"] for o in doc["objects"]} == {"chair"}


def test_density_fills_the_room() -> None:
    sparse = generated_world(SceneSpec("office", 2, density=0.5))
    dense = generated_world(SceneSpec("office", 2, density=2.0))
    assert dense.grid.occupied.mean() > sparse.grid.occupied.mean() + 0.02


def test_connected_tells_rooms_apart() -> None:
    walls = {
        "size": [10.0, 6.0],
        "obstacles": [{"box": {"center": [5.0, 3.0], "size": [0.2, 6.0]}}],  # no door
    }
    world = scene_world(walls, Path("split"))
    a, b, c = np.array([2.0, 3.0, 0.0]), np.array([8.0, 3.0, 0.0]), np.array([2.0, 5.0, 1.0])
    assert not connected(world, a, b, 0.3)
    assert connected(world, a, c, 0.3)
    door = {
        "size": [10.0, 6.0],
        "obstacles": [
            {"box": {"center": [5.0, 1.0], "size": [0.2, 2.0]}},
            {"box": {"center": [5.0, 4.6], "size": [0.2, 2.8]}},  # a door from y 2.0 to 3.2
        ],
    }
    world = scene_world(door, Path("door"))
    assert connected(world, a, b, 0.5)
    assert not connected(world, a, b, 0.65)  # a 1.2 m door is too narrow for a 1.3 m disc


def test_suite_entries_are_checked() -> None:
    assert spec_from({"generate": "ward", "seed": 2, "density": 0.5}, "s").name == "ward-2"
    for bad, word in (
        ({"generate": "castle"}, "unknown family"),
        ({"generate": "office", "size": [1e6, 15]}, "out of range"),
        ({"generate": "office", "seed": -1}, "negative"),
        ({"generate": "office", "colour": "red"}, "unknown keys"),
        ({"generate": "office", "density": "lots"}, "malformed"),
        ("office", "needs 'generate"),
    ):
        with pytest.raises(ConfigError, match=word):
            spec_from(bad, "suite scenes[0]")


def test_scene_command_writes_a_loadable_scene_and_reports_it_as_json(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from pushlog.cli import cli
    from pushlog.io.maps import load_world

    out = tmp_path / "ward-2.yaml"
    result = CliRunner().invoke(cli, ["scene", "ward", "--seed", "2", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)
    world = load_world(out)
    assert doc["size_m"] == [world.width, world.height] == [15.0, 15.0]
    assert doc["obstacles"] == len(generate(SceneSpec("ward", 2))["obstacles"]) > 0
    assert 0 < doc["free_percent"] < 100
