"""The lattice search (the fewest pushes) and the planner's anytime mode (--improve)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.io.store.library import save_library
from pushlog.planning import lattice
from pushlog.planning.collision import Footprint
from pushlog.planning.index import SequenceIndex, build_index
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.rrt import achievable_from
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Plan, Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def _setup(library: Library, name: str) -> tuple[World, Footprint, Footprint, SequenceIndex]:
    world = load_world(MAPS / name)
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    return world, ob, rb, build_index(library, 3.0)


def _in_goal(pose: np.ndarray, goal: np.ndarray, p: PlanParams) -> bool:
    return bool(
        math.hypot(*(pose[:2] - goal[:2])) <= p.delta
        and abs(se2.wrap(pose[2] - goal[2])) <= p.omega
    )


def _fewest_by_brute_force(
    world: World,
    ob: Footprint,
    rb: Footprint,
    index: SequenceIndex,
    start: np.ndarray,
    goal: np.ndarray,
    p: PlanParams,
    max_depth: int,
) -> int:
    """Breadth-first over every achievable sequence, no merging: the true fewest pushes."""
    layer = [start]
    for depth in range(1, max_depth + 1):
        nxt = []
        for x in layer:
            ok = achievable_from(world, ob, rb, index, x)
            x0, y0, x1, y1 = world.bounds
            for child in se2.compose(x, index.mean[ok]):
                if not (x0 <= child[0] <= x1 and y0 <= child[1] <= y1):
                    continue
                if _in_goal(child, goal, p):
                    return depth
                nxt.append(child)
        layer = nxt
    return -1


def _assert_chain_is_achievable(
    world: World,
    ob: Footprint,
    rb: Footprint,
    index: SequenceIndex,
    poses: np.ndarray,
    seqs: list[int],
    goal: np.ndarray,
    p: PlanParams,
) -> None:
    for k, s in enumerate(seqs):
        assert achievable_from(world, ob, rb, index, poses[k])[s]
        np.testing.assert_allclose(poses[k + 1], se2.compose(poses[k], index.mean[s]), atol=1e-9)
    assert _in_goal(poses[-1], goal, p)


@pytest.mark.parametrize(
    ("start", "goal"),
    [
        ((1.2, 1.2, 0.0), (2.9, 1.6, 0.4)),
        ((1.2, 1.2, 0.0), (3.6, 2.0, 1.2)),
        ((4.5, 1.5, math.pi / 2), (4.5, 3.4, 2.0)),
    ],
)
def test_the_lattice_finds_the_fewest_pushes_a_brute_force_search_finds(
    library: Library, start: tuple[float, ...], goal: tuple[float, ...]
) -> None:
    """Weight 1 on a fine lattice: exactly the breadth-first optimum (an inadmissible bound,
    a goal test off the tolerance or merging of nodes that are not alike returns more)."""
    world, ob, rb, index = _setup(library, "small_room.yaml")
    p = PlanParams(lattice_cell=0.02, lattice_bins=180)
    s, g = np.array(start), np.array(goal)
    fewest = _fewest_by_brute_force(world, ob, rb, index, s, g, p, max_depth=4)
    assert fewest >= 2  # not a trivial query
    r = lattice.search(world, ob, rb, index, s, g, p, max_expansions=200_000)
    assert r.found and r.complete
    assert r.pushes == fewest
    _assert_chain_is_achievable(world, ob, rb, index, r.poses, r.sequences.tolist(), g, p)
    # a bound of that many pushes asks for fewer: none exists, and the search says it is sure
    none = lattice.search(world, ob, rb, index, s, g, p, max_expansions=200_000, bound=fewest)
    assert not none.found and none.complete
    # a weight above 1 may return more pushes, never fewer
    w3 = lattice.search(world, ob, rb, index, s, g, p, weight=3.0, max_expansions=200_000)
    assert w3.found and w3.pushes >= fewest


def test_a_forbidden_edge_is_not_used(library: Library) -> None:
    world, ob, rb, index = _setup(library, "small_room.yaml")
    p = PlanParams()
    s, g = np.array([1.2, 1.2, 0.0]), np.array([3.6, 2.0, 1.2])
    first = lattice.search(world, ob, rb, index, s, g, p)
    assert first.found
    edge = lattice.cell_of(s, world, p.lattice_cell, p.lattice_bins) * len(index) + int(
        first.sequences[0]
    )
    other = lattice.search(world, ob, rb, index, s, g, p, forbidden=[edge])
    assert other.found and int(other.sequences[0]) != int(first.sequences[0])
    # the anytime improvement passes the forbidden edges on to each of its searches
    best, _ = lattice.improve(world, ob, rb, index, s, g, p, math.inf, 5000)
    assert best is not None and int(best.sequences[0]) == int(first.sequences[0])
    best, _ = lattice.improve(world, ob, rb, index, s, g, p, math.inf, 5000, forbidden=[edge])
    assert best is not None and int(best.sequences[0]) != int(first.sequences[0])


def _signature(r: Plan) -> list[tuple[int, list[float]]]:
    return [(st.sequence_id, st.expected.tolist()) for st in r.steps]


def test_improve_shortens_the_first_plan_within_its_budget_deterministically(
    library: Library,
) -> None:
    """On the cluttered room the RRT's first plan is long; the anytime mode returns a plan of
    fewer pushes, every step achievable and reachable by the robot, the same every run."""
    world, ob, rb, index = _setup(library, "cluttered_room.yaml")
    s, g = (1.5, 1.5, 0.0), (8.0, 6.5, 1.5)
    p0 = PlanParams()
    first = plan(world, library, s, g, p0, seed=2, robot_start=(0.5, 0.5, 0.0))
    assert first.status is Status.EXACT, first.message
    p = replace(p0, improve=3000)
    a = plan(world, library, s, g, p, seed=2, robot_start=(0.5, 0.5, 0.0))
    b = plan(world, library, s, g, p, seed=2, robot_start=(0.5, 0.5, 0.0))
    assert a.status is Status.EXACT
    record = a.params["improve"]
    assert record["first_pushes"] == len(first.steps)
    assert record["pushes"] == len(a.steps) < len(first.steps)
    assert 0 < record["expanded"] <= 3000
    assert _signature(a) == _signature(b) and record == b.params["improve"]
    poses = np.array([st.start for st in a.steps] + [a.steps[-1].expected])
    seqs = [int(np.flatnonzero(index.ids == st.sequence_id)[0]) for st in a.steps]
    _assert_chain_is_achievable(world, ob, rb, index, poses, seqs, np.array(g), p)
    for prev, st in zip(a.steps, a.steps[1:], strict=False):
        # the robot's approach starts where the previous push left it and ends at the push
        q = index.robot_keyframes[seqs[prev.index], -1]
        np.testing.assert_allclose(st.approach[0], se2.compose(prev.start, q), atol=1e-6)
        np.testing.assert_allclose(st.approach[-1], st.robot_start, atol=1e-6)
    # the robot drives less between fewer pushes
    assert a.approach_m < first.approach_m
    # a budget of one node changes little, a budget of 0 is the first plan itself
    tiny = plan(world, library, s, g, replace(p0, improve=1), seed=2, reposition=False)
    assert tiny.params["improve"]["expanded"] == 1
    same = plan(world, library, s, g, p0, seed=2, robot_start=(0.5, 0.5, 0.0))
    assert _signature(same) == _signature(first) and "improve" not in same.params


def test_cli_plan_improve(library: Library, tmp_path: Path) -> None:
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    base = [
        sys.executable,
        "-m",
        "pushlog.cli",
        "plan",
        "--library",
        str(lib_dir),
        "--map",
        str(MAPS / "cluttered_room.yaml"),
        "--start",
        "1.5",
        "1.5",
        "0",
        "--goal",
        "8",
        "6.5",
        "1.5",
        "--seed",
        "2",
        "--json",
    ]
    out = {}
    for budget in ("0", "3000"):
        r = subprocess.run(
            [*base, "--improve", budget], capture_output=True, text=True, check=False
        )
        assert r.returncode == 0, r.stderr
        out[budget] = json.loads(r.stdout)
    assert out["0"]["improve"] is None
    assert out["3000"]["improve"]["first_pushes"] == out["0"]["pushes"]
    assert out["3000"]["pushes"] < out["0"]["pushes"]
    assert out["3000"]["approach_m"] < out["0"]["approach_m"]
    bad = subprocess.run([*base, "--improve", "-1"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and "--improve" in bad.stderr
    # a risk weight without the search it weighs is said, not silently ignored
    r = subprocess.run([*base, "--risk-weight", "1"], capture_output=True, text=True, check=False)
    assert r.returncode == 0 and "--risk-weight acts only" in r.stderr
    assert json.loads(r.stdout)["pushes"] == out["0"]["pushes"]


def test_push_risk_on_worked_numbers() -> None:
    """1 m cells, distance field 0.5 m at the query cell: clearance 0.5 − radius."""
    from pushlog.planning.lattice_kernels import push_risk

    dist = np.full((3, 3), 0.5)
    risk = [push_risk(1.5, 1.5, dist, 0.0, 0.0, 1.0, r, 2.0, 0.4) for r in (0.5, 0.3, 0.1, 0.0)]
    # clearance 0 → the whole weight; 0.2 of 0.4 → half of it; 0.4 and more → nothing
    assert risk == pytest.approx([2.0, 1.0, 0.0, 0.0])
    assert push_risk(1.5, 1.5, dist, 0.0, 0.0, 1.0, 0.5, 0.0, 0.4) == 0.0  # weight 0: off


def _rest_clearance(world: World, library: Library, r: Plan) -> np.ndarray:
    return np.array([world.clearance_of(library.object_footprint, st.expected) for st in r.steps])


def test_a_risk_weight_trades_pushes_for_clearance(library: Library) -> None:
    """With a cost on pushes that end near obstacles, the improved plan ends its pushes
    farther from them than the fewest-pushes plan, at a cost no higher than the first's."""
    world = load_world(MAPS / "cluttered_room.yaml")
    s, g = (1.5, 1.5, 0.0), (8.0, 6.5, 1.5)
    short = plan(world, library, s, g, PlanParams(improve=5000), seed=2, reposition=False)
    safe = plan(
        world, library, s, g, PlanParams(improve=5000, risk_weight=2.0), seed=2, reposition=False
    )
    assert short.status is Status.EXACT and safe.status is Status.EXACT
    rec = safe.params["improve"]
    assert (
        rec["cost"] <= rec["first_cost"]
        and rec["first_pushes"] == short.params["improve"]["first_pushes"]
    )
    near = 0.3  # the risk distance: pushes that end closer than this cost more
    c_short, c_safe = _rest_clearance(world, library, short), _rest_clearance(world, library, safe)
    assert (c_safe < near).sum() < (c_short < near).sum()
    assert len(safe.steps) >= len(short.steps)


def test_a_start_inside_the_goal_is_a_plan_of_no_push(library: Library, tmp_path: Path) -> None:
    """Start 5 cm from the goal (inside its 0.2 m): EXACT with no push, with and without
    --improve (before, the tree searched its way back into the goal: 15 pushes from a
    pose to itself); the file reads back with no step."""
    from pushlog.io.store.plan import read_plan, write_plan

    world = load_world(MAPS / "empty_15x15.yaml")
    s, g = (7.5, 7.5, 0.0), (7.55, 7.5, 0.0)
    for p in (PlanParams(), PlanParams(improve=3000)):
        r = plan(world, library, s, g, p, seed=0)
        assert r.status is Status.EXACT and r.steps == () and r.nodes == 0  # no search
    out = tmp_path / "plan.mcap"
    write_plan(out, r, library, world, {})
    assert read_plan(out).steps == ()
    # just outside the goal (0.21 m, or 0.1 rad beyond π/9): pushes to make
    far = plan(world, library, s, (7.71, 7.5, 0.0), PlanParams(), seed=0)
    turned = plan(world, library, s, (7.5, 7.5, math.pi / 9 + 0.1), PlanParams(), seed=0)
    assert far.steps and turned.steps
    edge = plan(world, library, (8.0, 7.5, 0.3), (8.2, 7.5, 0.0), PlanParams(), seed=0)
    assert edge.steps == ()  # 0.2 m (in floats just under) and 0.3 rad < π/9: inside


def test_the_lattice_bound_is_admissible_and_tight_on_a_straight_run(library: Library) -> None:
    """Three of the longest straight pushes in open space: no two pushes get there (each moves
    the object at most the library's longest displacement), so three is the fewest (brute
    force agrees). The bound there is exactly 3, and a search asked for fewer than 4 pushes
    finds the 3-push plan: a bound that over-estimates (twice it, say) prunes it away."""
    from pushlog.planning.lattice_kernels import _pushes_left

    world, ob, rb, index = _setup(library, "empty_15x15.yaml")
    p = PlanParams()
    k = max(
        (
            k
            for k in range(len(index))
            if abs(index.mean[k, 1]) < 1e-6 and abs(index.mean[k, 2]) < 1e-6
        ),
        key=lambda k: index.mean[k, 0],
    )
    start = np.array([4.0, 7.5, 0.0])
    goal = se2.compose(se2.compose(se2.compose(start, index.mean[k]), index.mean[k]), index.mean[k])
    longest = float(np.hypot(index.mean[:, 0], index.mean[:, 1]).max())
    turn = float(np.abs(index.mean[:, 2]).max())
    assert 2 * longest < math.hypot(*(goal[:2] - start[:2])) - p.delta  # two cannot reach it
    assert _fewest_by_brute_force(world, ob, rb, index, start, goal, p, max_depth=3) == 3
    # the documented bound, max(⌈(d − δ) / d_max⌉, ⌈(|Δθ| − ω) / θ_max⌉), at the start
    d = math.hypot(*(goal[:2] - start[:2]))
    assert _pushes_left(*start, *goal, p.delta, p.omega, longest, turn) == math.ceil(
        (d - p.delta) / longest
    )
    assert math.ceil((d - p.delta) / longest) == 3
    r = lattice.search(world, ob, rb, index, start, goal, p, max_expansions=50_000, bound=4.0)
    assert r.found and r.pushes == 3
    _assert_chain_is_achievable(world, ob, rb, index, r.poses, r.sequences.tolist(), goal, p)


@pytest.mark.parametrize(
    ("earlier", "kept"), [(None, True), (3.0, True), (2.0, False), (1.0, False)]
)
def test_a_child_merges_into_its_cell_only_when_it_brings_no_fewer_pushes(
    library: Library, earlier: float | None, kept: bool
) -> None:
    """The merge rule on a hand-built pair: a node at 1 push expands a child costing 2 into a
    cell already reached at ``earlier`` pushes; the child is kept only if it is cheaper."""
    from numba import types
    from numba.typed import Dict

    from pushlog.planning.lattice_kernels import _children, _largest_outcome, lattice_key
    from pushlog.planning.rrt import thresholds

    world, ob, rb, index = _setup(library, "empty_15x15.yaml")
    p = PlanParams()
    x = np.array([5.0, 7.5, 0.0])
    goal = np.array([12.0, 7.5, 0.0])
    bounds = np.array(world.bounds, dtype=np.float64)
    x0, y0, x1, y1 = world.bounds
    nx, ny = math.ceil((x1 - x0) / p.lattice_cell) + 1, math.ceil((y1 - y0) / p.lattice_cell) + 1
    s = 0
    child = se2.compose(x, index.mean[s])
    cell = lattice_key(*child, x0, y0, p.lattice_cell, nx, ny, p.lattice_bins)
    best_g = Dict.empty(key_type=types.int64, value_type=types.float64)
    if earlier is not None:
        best_g[cell] = earlier
    search = np.array(
        [p.delta, p.omega, p.lattice_cell, p.lattice_bins, 1.0, 1e5, math.inf, 0.0, p.risk_distance]
    )
    out = np.empty((len(index), 7))
    n = _children(
        x,
        1.0,
        math.inf,
        lattice_key(*x, x0, y0, p.lattice_cell, nx, ny, p.lattice_bins),
        goal,
        bounds,
        search,
        index.mean[s : s + 1].copy(),
        best_g,
        np.zeros(0, dtype=np.int64),
        index.object_checks[s : s + 1].copy(),
        index.robot_keyframes[s : s + 1].copy(),
        thresholds(world.grid.resolution, ob, rb, 0.0),
        ob.points,
        rb.points,
        world.grid.dist,
        np.array(world.grid.origin),
        world.grid.resolution,
        np.array(_largest_outcome(index.mean)),
        out,
    )
    assert n == int(kept)
    if kept:
        np.testing.assert_allclose(out[0, :3], child, atol=1e-12)
        assert out[0, 4] == cell and out[0, 6] == 2.0


def test_a_forbidden_edge_mid_plan_is_not_used_on_a_map_off_the_origin(
    library: Library, tmp_path: Path
) -> None:
    """cell_of must give the search's own key of a pose anywhere on the map. On a ROS map
    whose origin is (-3, -2) (bounds -3..3 × -2..4) the edge of the first plan's second push,
    from y > 0, is forbidden: the next search must not take that sequence from that pose
    (a key computed with the wrong row length or number of rows points elsewhere)."""
    from PIL import Image

    img = np.full((120, 120), 254, dtype=np.uint8)  # 6 m × 6 m at 5 cm, free
    Image.fromarray(img).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [-3.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    world = load_world(tmp_path / "m.yaml")
    assert world.bounds[:2] == pytest.approx((-3.0, -2.0))
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    index = build_index(library, 3.0)
    p = PlanParams()
    s, g = np.array([-1.5, 0.5, 0.0]), np.array([1.8, 2.8, 1.2])
    first = lattice.search(world, ob, rb, index, s, g, p)
    assert first.found and first.pushes >= 2
    k = 1  # the second push starts from the first one's outcome
    at, seq = np.asarray(first.poses[k]), int(first.sequences[k])
    assert at[1] > 0.0  # in the upper half of the map: rows beyond a 2 m-high grid
    edge = lattice.cell_of(at, world, p.lattice_cell, p.lattice_bins) * len(index) + seq
    other = lattice.search(world, ob, rb, index, s, g, p, forbidden=[edge])
    assert other.found
    used = [
        (np.asarray(other.poses[j]), int(other.sequences[j])) for j in range(len(other.sequences))
    ]
    assert not any(q == seq and np.allclose(x, at) for x, q in used)


# a query of the cluttered room where the fastest weight (3) finds 13 pushes and the exact
# search (weight 1) 12, found by drawing queries until one differed
_LOOSE_FIRST = (np.array([5.4, 1.5, -2.2]), np.array([1.1, 8.6, 0.7]))


def test_improve_goes_on_to_the_exact_search_and_spends_its_budget_exactly(
    library: Library,
) -> None:
    """``improve`` does not stop at a weighted search sure of its own (looser) answer: it
    returns the exact search's pushes. Its budget is a count of expansions, spent exactly:
    given just the expansions with which the weight-3 search first finds a plan, it finds
    that plan; one fewer, nothing; ten more are spent too (the next weight searches with
    them)."""
    world, ob, rb, index = _setup(library, "cluttered_room.yaml")
    p = PlanParams()
    s, g = _LOOSE_FIRST
    w3 = lattice.search(world, ob, rb, index, s, g, p, weight=3.0, max_expansions=100_000)
    w1 = lattice.search(world, ob, rb, index, s, g, p, weight=1.0, max_expansions=100_000)
    assert w3.found and w1.found and w1.complete and w3.pushes > w1.pushes  # the premise
    assert (w3.weight, w1.weight) == (3.0, 1.0) and w1.generated >= w1.expanded > 0
    # the search's own default is the exact one (weight 2 finds 13 here too)
    plain = lattice.search(world, ob, rb, index, s, g, p, max_expansions=100_000)
    assert plain.pushes == w1.pushes and plain.weight == 1.0
    best, used = lattice.improve(world, ob, rb, index, s, g, p, math.inf, 200_000)
    assert best is not None and best.pushes == w1.pushes and w3.expanded < used <= 200_000
    lo, need = 0, w3.expanded  # the fewest expansions with which weight 3 finds its plan
    while need - lo > 1:
        mid = (lo + need) // 2
        hit = lattice.search(world, ob, rb, index, s, g, p, weight=3.0, max_expansions=mid)
        lo, need = (lo, mid) if hit.found else (mid, need)
    cut = lattice.search(world, ob, rb, index, s, g, p, weight=3.0, max_expansions=need)
    assert cut.found and not cut.complete  # cut short: a plan, but not sure it is the best
    exact, used = lattice.improve(world, ob, rb, index, s, g, p, math.inf, need)
    assert exact is not None and exact.pushes == cut.pushes and used == need
    short, used = lattice.improve(world, ob, rb, index, s, g, p, math.inf, need - 1)
    assert short is None and used == need - 1
    miss = lattice.search(world, ob, rb, index, s, g, p, weight=3.0, max_expansions=need - 1)
    assert not miss.found and not miss.complete and miss.weight == 3.0  # an empty result
    assert miss.poses.shape == (0, 3) and miss.sequences.shape == (0,)
    assert miss.sequences.dtype == np.int64 and miss.generated >= miss.expanded == need - 1
    more, used = lattice.improve(world, ob, rb, index, s, g, p, math.inf, need + 10)
    assert more is not None and need < used <= need + 10


def test_cell_of_tells_the_top_rows_of_the_map_apart(library: Library) -> None:
    """The lattice has a row for every cell of the map's height, the top one included: two
    poses a cell apart just under the upper bound are in different cells, as are two poses
    a cell apart just inside the right bound."""
    world = load_world(MAPS / "small_room.yaml")
    p = PlanParams()
    x0, _, x1, y1 = world.bounds
    cell, bins = p.lattice_cell, p.lattice_bins
    top = [lattice.cell_of((3.0, y1 - 0.01 - k * cell, 0.0), world, cell, bins) for k in (0, 1)]
    right = [lattice.cell_of((x1 - 0.01 - k * cell, 2.0, 0.0), world, cell, bins) for k in (0, 1)]
    assert top[0] != top[1] and right[0] != right[1]
    # a row is a row of the map: one cell up is one row length (columns × bins) further
    nx = math.ceil((x1 - x0) / cell) + 1
    up = lattice.cell_of((3.0, 2.0 + cell, 0.0), world, cell, bins)
    assert up - lattice.cell_of((3.0, 2.0, 0.0), world, cell, bins) == nx * bins


def test_plan_cost_is_pushes_plus_each_rest_s_risk_by_the_distance_field(
    library: Library, tmp_path: Path
) -> None:
    """On a map off the origin with two walls, a chain of rests near them costs one per
    push plus w · max(0, 1 − c / reference), c the rest's distance-field value less the
    object's radius and clearance; the start itself costs nothing."""
    from PIL import Image

    img = np.full((120, 120), 254, dtype=np.uint8)  # 6 m × 6 m at 5 cm, free
    img[:, 80:84] = 0  # a wall at x 1.0–1.2 m (origin -3)
    img[6:10, :60] = 0  # and one at y 3.5–3.7 m (origin -2; row 0 is the top), x < 0
    Image.fromarray(img).save(tmp_path / "w.pgm")
    (tmp_path / "w.yaml").write_text(
        "image: w.pgm\nresolution: 0.05\norigin: [-3.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    world = load_world(tmp_path / "w.yaml")
    ob = Footprint.of(library.object_footprint)
    p = PlanParams(risk_weight=2.0, risk_distance=0.3, clearance=0.04)
    radius = ob.radius + p.clearance
    # rests 0.05, 0.15 and 0.5 m from the x wall (at y well below the other), then 0.1 m
    # under the y wall far from the x wall
    rests = [
        (1.0 - radius - 0.05, -1.2, 0.3),
        (1.0 - radius - 0.15, 0.4, 0.3),
        (1.0 - radius - 0.5, -0.6, 0.3),
        (-1.5, 3.5 - radius - 0.1, 0.3),
    ]
    chain = np.array([(1.0 - radius - 0.02, 0.0, 0.0), *rests])  # the start: at the wall
    g = world.grid

    def field(x: float, y: float) -> float:
        row, col = int((y - g.origin[1]) / g.resolution), int((x - g.origin[0]) / g.resolution)
        return float(g.dist[row, col])

    assert abs(field(*rests[0][:2]) - (1.0 - rests[0][0])) < 0.06  # the field is the wall's
    assert abs(field(*rests[3][:2]) - (3.5 - rests[3][1])) < 0.06
    want = sum(
        1.0 + p.risk_weight * max(0.0, 1.0 - (field(x, y) - radius) / p.risk_distance)
        for x, y, _ in rests
    )
    assert want > 4.0 + 2.0  # the risk is not idle here
    assert lattice.plan_cost(world, ob, chain, p) == pytest.approx(want, abs=1e-9)
    assert lattice.plan_cost(world, ob, chain, replace(p, risk_weight=0.0)) == 4.0
