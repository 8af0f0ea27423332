"""A plan's pushes stay achievable from where the push before them may leave the object."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.planning.chain import fragile_step, landings
from pushlog.planning.collision import Footprint
from pushlog.planning.index import build_index
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.rrt import achievable_from
from pushlog.planning.world import World, polygon_at, scene_world
from pushlog.types import OutcomeStats
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def _straight(lib: Library) -> LibrarySequence:
    """The library's longest straight push (no turn, no drift)."""
    return max(
        (s for s in lib.kept if abs(s.stats.mean[2]) < 1e-6 and abs(s.stats.mean[1]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )


def _with_cov(lib: Library, sid: int, cov: np.ndarray, n: int = 8) -> Library:
    seqs = tuple(
        dataclasses.replace(s, stats=OutcomeStats(n, s.stats.mean, cov * (n - 1)))
        if s.sequence_id == sid
        else s
        for s in lib.sequences
    )
    return dataclasses.replace(lib, sequences=seqs)


def _exact_free(world: World, lib: Library, pose: np.ndarray) -> bool:
    return bool(world.exact_free(polygon_at(lib.object_footprint, pose)))


@pytest.mark.parametrize("face", [0.45, 0.60])
def test_a_push_achievable_only_from_the_mean_of_the_one_before_is_fragile(
    library: Library, face: float
) -> None:
    """Two straight pushes along a wall. The second one's 3σ outcome clears the wall when
    pushed from the first one's mean; pushed from 1σ further towards the wall (where the
    first push lands about one time in six) it does not when the wall is 0.45 m from the
    object's side, and does when it is 0.60 m away. The oracle is the exact footprint at
    the hand-computed sigma points (a diagonal Σ: the axes)."""
    s = _straight(library)
    sigma_y = 0.12
    cov = np.diag([0.02**2, sigma_y**2, 0.002**2])
    lib = _with_cov(library, s.sequence_id, cov)
    half = float(library.object_footprint[:, 1].max())
    x0 = np.array([2.0, 5.0, 0.0])
    wall = 5.0 + half + face  # the wall's face, `face` m beside the object's side
    world = scene_world(
        {
            "size": [12.0, 10.0],
            "obstacles": [{"box": {"center": [6.0, wall + 0.25], "size": [10.0, 0.5]}}],
        },
        Path("wall"),
    )
    mu = s.stats.mean
    x1 = se2.compose(x0, mu)
    x2 = se2.compose(x1, mu)
    along = np.array([0.0, 1.0, 0.0])
    # from the mean: the second push's outcome at +3σ_y clears the wall on exact geometry
    assert _exact_free(world, lib, se2.compose(x1, mu + 3 * sigma_y * along))
    # from the landing 1σ_y towards the wall: +3σ_y of the second push (4σ_y in all)
    landed = se2.compose(x0, mu + sigma_y * along)
    far_side = se2.compose(landed, mu + 3 * sigma_y * along)
    fragile = not _exact_free(world, lib, far_side)
    assert fragile is (face == 0.45)

    index = build_index(lib, 3.0)
    k = int(np.flatnonzero(index.ids == s.sequence_id)[0])
    ob, rb = Footprint.of(lib.object_footprint), Footprint.of(lib.robot_footprint)
    assert achievable_from(world, ob, rb, index, x0)[k]
    assert achievable_from(world, ob, rb, index, x1)[k]  # the paper's test passes both steps
    poses = np.array([x0, x1, x2])
    got = fragile_step(world, ob, rb, index, poses, [k, k], PlanParams(chain_zeta=1.0))
    assert got == (1 if fragile else None)
    assert fragile_step(world, ob, rb, index, poses, [k, k], PlanParams(chain_zeta=0.0)) is None
    # a one-push plan has nothing before its push
    assert fragile_step(world, ob, rb, index, poses[:2], [k], PlanParams()) is None


def test_the_landings_are_the_sigma_points_of_the_push_before(library: Library) -> None:
    """The 6 landings: ± ζ_c along each axis of a diagonal Σ, composed on the push's start,
    the execution noise added to Σ as in the planner's own sigma points."""
    s = _straight(library)
    cov = np.diag([0.03**2, 0.05**2, 0.04**2])
    index = build_index(_with_cov(library, s.sequence_id, cov), 3.0)
    k = int(np.flatnonzero(index.ids == s.sequence_id)[0])
    at = np.array([1.0, 2.0, 0.7])
    extra = (0.04, 0.0, 0.03)
    got = landings(index, at, k, PlanParams(chain_zeta=2.0, extra_std=extra))
    std = np.sqrt(np.diag(cov) + np.square(extra))
    want = [
        se2.compose(at, s.stats.mean + sign * 2.0 * std[i] * np.eye(3)[i])
        for sign in (1, -1)
        for i in range(3)
    ]
    np.testing.assert_allclose(got, np.array(want), atol=1e-12)


def _robust(world: World, lib: Library, result: object, zeta: float) -> list[bool]:
    """Per step k ≥ 1: achievable (the planner's test) from all 6 landings of step k − 1."""
    index = build_index(lib, 3.0)
    ob, rb = Footprint.of(lib.object_footprint), Footprint.of(lib.robot_footprint)
    steps = result.steps  # type: ignore[attr-defined]
    out = []
    for before, step in itertools.pairwise(steps):
        b = int(np.flatnonzero(index.ids == before.sequence_id)[0])
        k = int(np.flatnonzero(index.ids == step.sequence_id)[0])
        q = index.sequences[b]
        root = np.linalg.cholesky(q.stats.covariance + np.eye(3) * 1e-10)
        lands = [
            se2.compose(before.start, q.stats.mean + sign * zeta * root[:, i])
            for sign in (1, -1)
            for i in range(3)
        ]
        out.append(all(achievable_from(world, ob, rb, index, x)[k] for x in lands))
    return out


@pytest.mark.parametrize("improve", [0, 3000])
def test_plans_in_clutter_are_robust_with_the_chain_test_and_not_without(
    library: Library, improve: int
) -> None:
    """In the cluttered room, plans checked at the mean alone have steps that fail from
    one σ beside it; with the chain test none does (and the plans still reach the goal)."""
    world = load_world(MAPS / "cluttered_room.yaml")
    a = np.array([[0.05, 0.0, 0.0], [0.03, 0.07, 0.0], [0.01, 0.04, 0.05]])
    spread = a @ a.T  # a caster's spread, correlated as pybullet records it
    for s in library.kept:
        library = _with_cov(library, s.sequence_id, spread)
    queries = [((1.5, 1.5, 0.0), (5.0, 5.0, 1.5)), ((1.0, 5.5, 0.0), (6.0, 1.5, -1.0))]
    weak = rejected = robust_plans = 0
    for seed in range(4):
        for start, goal in queries:
            for zeta in (0.0, 1.0):
                params = PlanParams(chain_zeta=zeta, improve=improve)
                r = plan(world, library, start, goal, params, seed, reposition=False)
                assert r.status is Status.EXACT, r.message
                robust = _robust(world, library, r, 1.0)
                if zeta == 1.0:
                    assert r.params["chain_robust"] is all(robust), (seed, start)
                    rejected += r.params["chain_rejected"] > 0
                    robust_plans += all(robust)
                weak += zeta == 0.0 and not all(robust)
    assert weak > 0 and rejected > 0
    assert robust_plans == 8  # 4 seeds × 2 queries: a robust plan found for each


@pytest.mark.parametrize("improve", [0, 3000])
def test_with_no_rejection_allowed_the_plans_are_the_papers(library: Library, improve: int) -> None:
    """``chain_rejections`` 0: the search takes every plan as it comes, the very plans of
    the test from the mean alone (``chain_zeta`` 0), and records that none passed it."""
    world = load_world(MAPS / "cluttered_room.yaml")
    a = np.array([[0.05, 0.0, 0.0], [0.03, 0.07, 0.0], [0.01, 0.04, 0.05]])
    for s in library.kept:
        library = _with_cov(library, s.sequence_id, a @ a.T)
    start, goal = (1.5, 1.5, 0.0), (5.0, 5.0, 1.5)
    some_fragile = False
    for seed in range(4):
        paper = plan(world, library, start, goal, PlanParams(chain_zeta=0.0, improve=improve), seed)
        capped = PlanParams(chain_zeta=1.0, chain_rejections=0, improve=improve)
        r = plan(world, library, start, goal, capped, seed)
        assert [st.sequence_id for st in r.steps] == [st.sequence_id for st in paper.steps]
        assert r.params["chain_rejected"] == 0 and "chain_robust" not in paper.params
        assert r.params["chain_robust"] is all(_robust(world, library, r, 1.0))
        some_fragile |= not r.params["chain_robust"]
    assert some_fragile or improve > 0  # the first solutions here include fragile ones
