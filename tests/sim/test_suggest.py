"""What to record next (pushlog.sim.suggest) and recording it (record --commands LIST)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from pushlog.errors import ConfigError, PushlogError
from pushlog.io.reader import open_log
from pushlog.io.writer import LogFormat
from pushlog.sim.configurations import load_configurations
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.sim.suggest import push_features, suggest, suggestions_yaml
from pushlog.types.library import Library

pytestmark = pytest.mark.sim


def test_gaps_are_the_farthest_pushes_from_the_recorded_ones(chair: Library) -> None:
    out = suggest(chair, 5, seed=3)
    assert len(out) == 5 and out == suggest(chair, 5, seed=3)  # deterministic
    assert out != suggest(chair, 5, seed=4)
    gaps = [s for s in out if s.why.startswith("gap")]
    assert gaps
    durations = [
        float(np.count_nonzero(np.any(np.abs(q.sequence.command) > 1e-3, axis=1))) / 30
        for q in chair.sequences
    ]
    t_range = (max(0.3, 0.5 * min(durations)), max(durations))
    have = np.array(
        [
            push_features(q.sequence.robot_in_object[0], d, t_range)
            for q, d in zip(chair.sequences, durations, strict=True)
        ]
    )
    rng = np.random.default_rng(0)

    def nearest(s: object) -> float:
        f = push_features(s.robot_in_object, s.duration_s, t_range)  # type: ignore[attr-defined]
        return float(np.min(np.linalg.norm(have - f, axis=1)))

    # the first gap is farther from what was recorded than random pushes of the recorder
    from pushlog.sim.configurations import random_configurations

    params = RecordParams(object_name=chair.object_name, duration_range=t_range)
    randoms = random_configurations(params, rng, 200)
    assert nearest(gaps[0]) > np.quantile([nearest(c) for c in randoms], 0.95)


def test_an_untrusted_sequence_gets_a_shorter_variant_first(chair: Library) -> None:
    wide = chair.sequences[2]
    lib = dataclasses.replace(
        chair,
        sequences=tuple(
            dataclasses.replace(q, kept=False, reason="spread") if q is wide else q
            for q in chair.sequences
        ),
    )
    first = next(s for s in suggest(lib, 4) if not s.why.startswith("mirror twin"))
    assert first.why.startswith(f"shorter variant of sequence {wide.sequence_id}")
    assert np.allclose(first.robot_in_object, wide.sequence.robot_in_object[0], atol=1e-6)
    with pytest.raises(PushlogError, match="--n 1"):
        suggest(lib, 0)


def test_record_takes_the_suggested_list(chair: Library, tmp_path: Path) -> None:
    proposals = suggest(chair, 5)
    plan = tmp_path / "suggested.yaml"
    plan.write_text(suggestions_yaml(chair, proposals, "test"))
    configs = load_configurations([plan], 0)
    assert [c.robot_in_object for c in configs] == [
        tuple(round(v, 6) for v in s.robot_in_object) for s in proposals
    ]
    assert [c.duration_s for c in configs] == [s.duration_s for s in proposals]
    log = tmp_path / "more.mcap"
    record(RecordParams(configs=0, trials=1, seed=1), log, LogFormat.MCAP, demonstrations=[plan])
    with open_log(log) as reader:
        recorded = json.loads(reader.metadata["pushlog.record"]["configurations"])
    assert [tuple(c["robot_in_object"]) for c in recorded] == [c.robot_in_object for c in configs]
    bad = tmp_path / "bad.yaml"
    bad.write_text("configurations:\n  - {robot_in_object: [0, 0], duration_s: 1, speed: 0.3}\n")
    with pytest.raises(ConfigError, match="configuration 0"):
        load_configurations([bad], 0)


def test_with_a_map_the_ways_out_of_hemmed_in_poses_come_before_the_gaps(chair: Library) -> None:
    from pushlog.io.maps import load_world
    from pushlog.sim.suggest import hemmed, near_obstacle_poses

    maps = Path(__file__).resolve().parents[2] / "datasets" / "maps"
    room = load_world(maps / "cluttered_room.yaml")
    poses = near_obstacle_poses(room, chair, 60, 0)
    assert len(poses) == 60
    r = float(np.hypot(*chair.object_footprint.T).max())
    assert np.all(room.grid.clearance(poses[:, :2]) < r + 0.4)  # next to an obstacle
    stuck = hemmed(room, chair, poses)
    assert 0 < stuck.sum() < len(poses)
    empty = load_world(maps / "empty_15x15.yaml")
    assert not hemmed(empty, chair, np.array([[7.5, 7.5, 0.3]])).any()  # open floor
    out = suggest(chair, 5, world=room)
    ways = [s for s in out if s.why.startswith("near obstacles")]
    assert ways, [s.why for s in out]
    freed = [int(s.why.split(" would free ")[1].split()[0]) for s in ways]
    assert freed == sorted(freed, reverse=True) and freed[-1] > 0  # greedy cover
    order = ["mirror twin", "shorter variant", "near obstacles", "gap"]
    kinds = [next(i for i, k in enumerate(order) if s.why.startswith(k)) for s in out]
    assert kinds == sorted(kinds)


def test_a_push_to_one_side_gets_its_mirror_image_and_recording_it_makes_a_twin(
    chair: Library, tmp_path: Path
) -> None:
    """Each lonely push (no mirror image in the library) is proposed mirrored across the
    object's x axis, with its own duration; recorded and merged, the pushes it was proposed
    for are lonely no more (the chair is mirror-symmetric: the outcome mirrors too)."""
    from pushlog.apps.ingest import IngestParams, ingest
    from pushlog.io.topicmap import TopicMap
    from pushlog.library.build import BuildParams, update_library
    from pushlog.library.gaps import lonely_drifts

    lonely = lonely_drifts(chair)[:2]
    assert lonely
    twins = [s for s in suggest(chair, 2 * len(lonely) + 1) if s.why.startswith("mirror twin")]
    assert len(twins) == len(lonely)
    for q, s in zip(lonely, twins, strict=True):
        x, y, h = q.sequence.robot_in_object[0]
        np.testing.assert_allclose(s.robot_in_object, (x, -y, -h), atol=1e-6)
        assert s.why.startswith(f"mirror twin of sequence {q.sequence_id}:")
    listed = tmp_path / "twins.yaml"
    listed.write_text(suggestions_yaml(chair, twins, "test"))
    log = tmp_path / "twins.mcap"
    # one random configuration besides: the recorder's count must be prime (2 or 3)
    record(RecordParams(configs=1, trials=3, seed=5), log, LogFormat.MCAP, demonstrations=[listed])
    more = update_library(chair, ingest([log], TopicMap(), IngestParams()), BuildParams())
    new = more.sequences[len(chair.sequences) :]
    for s in twins:  # each proposal recorded from its mirrored start (noise σ 1 cm / 1°)
        assert any(
            np.allclose(q.sequence.robot_in_object[0][:2], s.robot_in_object[:2], atol=0.05)
            for q in new
        )
    # twins now (not every one: a caster can flip, and a mirrored push land elsewhere —
    # measured with the chair's first two: one twin at 0.02 m / 4°, one 0.35 rad off)
    still = {q.sequence_id for q in lonely_drifts(more)}
    assert {q.sequence_id for q in lonely} - still
