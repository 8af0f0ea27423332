"""Mutation testing of the method's modules: ``make mutants``.

docs/method.md, "Which test pins each mechanism", gives the score and how to read it.

Two parts, each run in a scratch copy of the working tree (never in the checkout):

1. **mutmut** (PyPI) over the modules that ``[tool.mutmut]`` in pyproject.toml names, with
   the tests of their areas. mutmut leaves decorated functions alone, so it cannot reach
   the numba kernels.
2. **Our own list of edits** (:data:`EDITS`): one deliberate mistake each, the kind a
   refactor makes, in a kernel or in a mechanism the method rests on; each is applied
   alone, the area's tests run, and the file is put back. A mistake the tests do not
   notice is a survivor.

Writes a Markdown report (``mutants/report.md`` by default): the score of each part, every
surviving mutant with its diff, and the equivalent mutants listed in :data:`EQUIVALENT`
with why they cannot be told apart from the original.

Usage::

    python tools/mutants.py                # both parts (about an hour on 2 cores)
    python tools/mutants.py --edits-only   # the edit list alone (about 20 minutes)
    python tools/mutants.py --mutmut-only --children 2
    python tools/mutants.py --mutmut-only --modules pushlog/library/build.py  # one module
    python tools/mutants.py --mutmut-only --modules pushlog/execution/policy.py \
        --tests tests/test_execution.py tests/test_predict.py --keep  # fast tests: a lower bound
    python tools/mutants.py --report /tmp/pushlog-mutants-*/tree  # report kept trees, stopped too

The whole mutmut part is several hours on 2 cores (about 0.3–1 mutant a second: every
surviving mutant runs all the tests that reach its function); ``--modules`` runs a subset.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SKIP = {".git", ".venv", "mutants", ".mypy_cache", ".ruff_cache", ".pytest_cache", "pushlog-demo"}

EXECUTION = ("tests/test_execution.py",)
PLANNING = ("tests/test_planning.py", "tests/test_lattice.py")
LIBRARY = ("tests/test_stats.py", "tests/test_library.py")


@dataclass(frozen=True, slots=True)
class Edit:
    """One deliberate mistake: ``old`` (found exactly once in ``path``) becomes ``new``."""

    mechanism: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


EDITS: tuple[Edit, ...] = (
    # the twelve mistakes that once passed every test
    Edit(
        "sigma points in the achievability test: the mean only",
        "pushlog/planning/index.py",
        "np.concatenate([object_keyframes[:, 1:], sigma], axis=1)",
        "np.concatenate([object_keyframes[:, 1:], sigma[:, :1]], axis=1)",
        PLANNING,
    ),
    Edit(
        "sigma points: rows of the Cholesky factor (one by one)",
        "pushlog/planning/index.py",
        "cols = zeta * root.T",
        "cols = zeta * root",
        PLANNING,
    ),
    Edit(
        "sigma points: rows of the Cholesky factor (batched)",
        "pushlog/planning/index.py",
        "cols = zeta * np.swapaxes(roots, 1, 2)",
        "cols = zeta * roots",
        PLANNING,
    ),
    Edit(
        "the re-test before each push always passes",
        "pushlog/execution/policy.py",
        "if not loop.checks.still_achievable(loop, q, observed, params):",
        "if False:",
        EXECUTION,
    ),
    Edit(
        "monitor threshold doubled",
        "pushlog/execution/policy.py",
        "deviated = (not rested) or d2 > threshold",
        "deviated = (not rested) or d2 > 2 * threshold",
        EXECUTION,
    ),
    Edit(
        "the n ≤ 3 rule: χ² up to n = 4",
        "pushlog/execution/monitor.py",
        "    if n <= dims:",
        "    if n <= dims + 1:",
        EXECUTION,
    ),
    Edit(
        "an object that never comes to rest is ignored",
        "pushlog/execution/policy.py",
        "deviated = (not rested) or d2 > threshold",
        "deviated = d2 > threshold",
        EXECUTION,
    ),
    Edit(
        "libraries keep only the first and the last frame",
        "pushlog/library/build.py",
        "keyframes=keyframe_indices(len(trial), every),",
        "keyframes=keyframe_indices(len(trial), len(trial)),",
        PLANNING + LIBRARY,
    ),
    Edit(
        "collision margin 0 (kernel and numpy paths)",
        "pushlog/planning/collision.py",
        "self.margin = grid.resolution * math.sqrt(2.0)",
        "self.margin = 0.0",
        PLANNING,
    ),
    Edit(
        "collision margin 0 (the planner's thresholds)",
        "pushlog/planning/rrt.py",
        "    margin = resolution * math.sqrt(2.0)",
        "    margin = 0.0",
        PLANNING,
    ),
    Edit(
        "lattice bound doubled",
        "pushlog/planning/lattice_kernels.py",
        "    return n\n\n\n@njit(cache=True)\ndef lattice_key(",
        "    return 2 * n\n\n\n@njit(cache=True)\ndef lattice_key(",
        PLANNING,
    ),
    Edit(
        "lattice merging one push too loosely",
        "pushlog/planning/lattice_kernels.py",
        "if best_g.get(kc, np.inf) <= cost:",
        "if best_g.get(kc, np.inf) <= cost + 1.0:",
        PLANNING,
    ),
    Edit(
        "reliability filter: y not checked",
        "pushlog/stages/stats.py",
        "if sx > params.max_std_xy or sy > params.max_std_xy:",
        "if sx > params.max_std_xy:",
        LIBRARY,
    ),
    Edit(
        "merging a later session: the Mahalanobis rejection dropped",
        "pushlog/library/build.py",
        "            out = out | far",
        "            out = out",
        LIBRARY,
    ),
    # the kernels, which mutmut cannot reach
    Edit(
        "kernel footprint check: a sample point exactly at the threshold passes",
        "pushlog/planning/collision_kernels.py",
        "        if dist[i, j] <= threshold:",
        "        if dist[i, j] < threshold - 0.01:",
        PLANNING,
    ),
    Edit(
        "kernel footprint check: the centre disk without its cell diagonal",
        "pushlog/planning/collision_kernels.py",
        "    if dist[i, j] - res * math.sqrt(2.0) > radius:\n        return True\n    c, s",
        "    if dist[i, j] > radius:\n        return True\n    c, s",
        PLANNING,
    ),
    Edit(
        "kernel achievability: the object's checks skipped",
        "pushlog/planning/collision_kernels.py",
        ") and _all_free(\n            x, object_poses[sq]",
        ") or _all_free(\n            x, object_poses[sq]",
        PLANNING,
    ),
    Edit(
        "kernel achievability: the last pose of each list skipped",
        "pushlog/planning/collision_kernels.py",
        "    for k in range(poses.shape[0]):\n        a, b, c = _compose(",
        "    for k in range(poses.shape[0] - 1):\n        a, b, c = _compose(",
        PLANNING,
    ),
    Edit(
        "kernel composition: the rotation's sign flipped",
        "pushlog/planning/collision_kernels.py",
        "    c, s = math.cos(x[2]), math.sin(x[2])\n    return x[0] + c * px",
        "    c, s = math.cos(x[2]), -math.sin(x[2])\n    return x[0] + c * px",
        PLANNING,
    ),
    Edit(
        "RRT similarity: dist / dmax instead of dmax / dist",
        "pushlog/planning/rrt_kernels.py",
        "            sim[t] = dmax / d * cs",
        "            sim[t] = d / dmax * cs",
        PLANNING,
    ),
    Edit(
        "RRT goal test: the heading ignored",
        "pushlog/planning/rrt_kernels.py",
        "        hit[t] = math.hypot(a - gx, b - gy) <= delta and abs(dg) <= omega",
        "        hit[t] = math.hypot(a - gx, b - gy) <= delta",
        PLANNING,
    ),
    Edit(
        "lattice bound: the goal tolerance not subtracted",
        "pushlog/planning/lattice_kernels.py",
        "    d = math.hypot(x - gx, y - gy) - delta\n",
        "    d = math.hypot(x - gx, y - gy)\n",
        PLANNING,
    ),
    Edit(
        "lattice bound: the shortest instead of the longest push",
        "pushlog/planning/lattice_kernels.py",
        "        step_xy = max(step_xy, math.hypot(means[s, 0], means[s, 1]))",
        "        step_xy = max(step_xy, 0.5 * math.hypot(means[s, 0], means[s, 1]))",
        PLANNING,
    ),
    Edit(
        "lattice: a child is not checked for achievability",
        "pushlog/planning/lattice_kernels.py",
        "        if _is_forbidden(forbidden, parent_cell * n_seq + s) or not _edge_free(",
        "        if _is_forbidden(forbidden, parent_cell * n_seq + s) or False and not _edge_free(",
        PLANNING,
    ),
    Edit(
        "lattice: forbidden edges allowed",
        "pushlog/planning/lattice_kernels.py",
        "    return bool(p < forbidden.size and forbidden[p] == edge)",
        "    return False",
        PLANNING,
    ),
    Edit(
        "lattice risk cost: sign of the clearance flipped",
        "pushlog/planning/lattice_kernels.py",
        "    return weight * max(0.0, 1.0 - c / reference)",
        "    return weight * max(0.0, 1.0 + c / reference)",
        PLANNING,
    ),
    # learning inside the run, no motion, no move, library gaps, the prediction's model
    Edit(
        "learning inside the run: the outcome in the wrong frame",
        "pushlog/execution/policy.py",
        "merge_executed_push(q, se2.relative(observed, seen), BuildParams())",
        "merge_executed_push(q, se2.relative(seen, observed), BuildParams())",
        EXECUTION,
    ),
    Edit(
        "learning inside the run: the monitor keeps the recorded n",
        "pushlog/execution/policy.py",
        "    loop.by_id[q.sequence_id] = learned",
        "    pass",
        EXECUTION,
    ),
    Edit(
        "learning inside the run: the filter drops a learned sequence",
        "pushlog/execution/policy.py",
        "    learned = replace(learned, kept=q.kept, reason=q.reason)",
        "    pass",
        EXECUTION,
    ),
    Edit(
        "an executed push's outlier rule skipped",
        "pushlog/library/build.py",
        "    out = _executed_outliers(old, finals, params)\n    f = finals[0]",
        "    out = np.zeros(1, dtype=bool)\n    f = finals[0]",
        EXECUTION,
    ),
    Edit(
        "no motion: never detected",
        "pushlog/execution/policy.py",
        "        return ReplanCause.NO_MOTION",
        "        return ReplanCause.PLAN_USED_UP",
        EXECUTION,
    ),
    Edit(
        "no move: a push dropped when either bound is not reached",
        "pushlog/stages/stats.py",
        "if moved < params.min_motion_xy and turned < params.min_motion_theta:",
        "if moved < params.min_motion_xy or turned < params.min_motion_theta:",
        LIBRARY,
    ),
    Edit(
        "library gaps: twice the drift tolerance",
        "pushlog/library/gaps.py",
        "DRIFT_M = 0.1",
        "DRIFT_M = 0.2",
        ("tests/test_gaps.py",),
    ),
    Edit(
        "library gaps: a mirror image taken as the same side",
        "pushlog/library/gaps.py",
        "abs(yb + ya)",
        "abs(yb - ya)",
        ("tests/test_gaps.py",),
    ),
    Edit(
        "prediction: the mean instead of the recorded trials",
        "pushlog/execution/predict.py",
        "finals = [t.final for t in q.trials if t.used]",
        "finals = [tuple(q.stats.mean) for t in q.trials if t.used]",
        ("tests/test_predict.py",),
    ),
    Edit(
        "prediction: pushes go through walls",
        "pushlog/execution/predict.py",
        "if self.world.clearance_of(self.lib.object_footprint, pose[None]) <= 0.0:",
        "if False:",
        ("tests/test_predict.py",),
    ),
)

# mutmut's mutants that cannot change what the code computes, and why (by mutant name)
EQUIVALENT: dict[str, str] = {
    "pushlog.io.store.x__canonical__mutmut_6": (
        "allow_nan=None is falsy: json refuses NaN as with False"
    ),
    "pushlog.io.store.x_described__mutmut_3": (
        "an empty metadata dict on a column without unit or frame reads as none"
    ),
    "pushlog.io.store.library.x_save_library__mutmut_23": (
        "pyarrow takes compression names in either case: the same ZSTD tables"
    ),
    "pushlog.io.store.library.x__sequences_table__mutmut_69": (
        "zip's strict flag: the nine m2 names and the nine m2 values always match"
    ),
    "pushlog.io.store.library.x__sequences_table__mutmut_72": (
        "zip's strict flag: the nine m2 names and the nine m2 values always match"
    ),
    "pushlog.io.store.library.x__sequences_table__mutmut_75": (
        "zip's strict flag: the nine m2 names and the nine m2 values always match"
    ),
    "pushlog.io.store.library.x__library_sequence__mutmut_23": (
        "t_ns not cast to int64 here: Sequence validates it to int64 itself"
    ),
    "pushlog.io.store.library.x_load_library_snapshot__mutmut_2": (
        "the identity of a path that is no directory is only compared with itself; the "
        "hash returned is taken only after a directory loaded"
    ),
    "pushlog.io.store.library.x_load_library_snapshot__mutmut_4": (
        "another constant for a path that is no directory: compared only with itself"
    ),
    "pushlog.io.store.library.x_load_library_snapshot__mutmut_5": (
        "another constant for an unreadable path: compared only with itself"
    ),
    "pushlog.io.store.library.x__library__mutmut_61": (
        "sequence ids compared as int32 (the column's type) or int64: the same matches"
    ),
    "pushlog.io.store.library.x__library__mutmut_63": (
        "sequence ids compared as int32 (the column's type) or int64: the same matches"
    ),
    "pushlog.io.store.library.x__sequences_table__mutmut_5": (
        "OutcomeStats.std is NaN itself while n < 2"
    ),
    "pushlog.io.store.library.x__sequences_table__mutmut_12": ("a fourth NaN that no column reads"),
    "pushlog.io.store.x__decode__mutmut_1": (
        "use_threads only changes Arrow's thread pool, not the table read"
    ),
    "pushlog.io.store.x__decode__mutmut_2": (
        "use_threads only changes Arrow's thread pool, not the table read"
    ),
    "pushlog.io.store.x_content_hash__mutmut_17": ("the read block's size: the same digest"),
    "pushlog.io.store.x_content_hash__mutmut_19": ("the read block's size: the same digest"),
    "pushlog.io.store.x_content_hash__mutmut_20": ("the read block's size: the same digest"),
    "pushlog.io.store.x_read_manifest__mutmut_22": (
        "reads a manifest whole instead of one byte past the limit: the same check after "
        "(only the memory of a file that grows past 8 MiB between stat and read differs)"
    ),
    "pushlog.io.store.x_read_manifest__mutmut_24": (
        "one byte more read past the limit: the same check after"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_3": (
        "the first row of the first two reflected rows is the first row reflected"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_30": (
        "`>=` for `>` on a float distance: equal to 5 cm to the last bit is not reached"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_31": (
        "`>=` for `>` on a float turn: equal to 10° to the last bit is not reached"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_47": (
        "`<` for `<=` on a float mean command: equal to 5 cm/s to the last bit is not reached"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_50": (
        "`<` for `<=` on a float mean command: equal to 5 cm/s to the last bit is not reached"
    ),
    "pushlog.library.mirror.x__has_twin__mutmut_53": (
        "`<` for `<=` on a float mean turn rate: equal to 0.1 rad/s to the last bit is not reached"
    ),
    "pushlog.library.mirror.x__mirrored__mutmut_3": (
        "dtype not forced: poses are float64 arrays already (the types validate them)"
    ),
    "pushlog.library.mirror.x__mirrored__mutmut_5": (
        "dtype not forced: poses are float64 arrays already (the types validate them)"
    ),
    "pushlog.library.mirror.x_symmetric_object__mutmut_14": (
        "`<=` for `<` on a float area: equal to the bound to the last bit is not reached"
    ),
    "pushlog.io.store.plan.x__values__mutmut_14": (
        "dtype not forced on three message floats: numpy makes them float64 anyway"
    ),
    "pushlog.io.store.plan.x__values__mutmut_16": (
        "dtype not forced on three message floats: numpy makes them float64 anyway"
    ),
    "pushlog.io.store.plan.x__values__mutmut_24": (
        "dtype not forced on three message floats: numpy makes them float64 anyway"
    ),
    "pushlog.io.store.plan.x__values__mutmut_26": (
        "dtype not forced on three message floats: numpy makes them float64 anyway"
    ),
    "pushlog.io.store.plan.x__values__mutmut_28": (
        "dtype not forced on a deserialized float64[] field: rosbags gives a float64 array"
    ),
    "pushlog.io.store.plan.x__values__mutmut_30": (
        "dtype not forced on a deserialized float64[] field: rosbags gives a float64 array"
    ),
    "pushlog.io.store.trials.x__trials_table__mutmut_100": ("float('NAN') is float('nan')"),
    "pushlog.io.store.trials.x__trials_table__mutmut_105": ("float('NAN') is float('nan')"),
    "pushlog.execution.policy.x__way_out__mutmut_1": (
        "result = '' for None: every ladder passed in has a rung (_rungs keeps at least two, "
        "first_plan drops one), so result is a Plan before it is read"
    ),
    "pushlog.execution.policy.x__way_out__mutmut_11": (
        "check_start=None for check_start: the planner only tests its truth, and the ladder "
        "is reached from a start already checked or deliberately not"
    ),
    "pushlog.execution.policy.x_first_plan__mutmut_59": (
        "check_start=None for check_start: the ladder is reached only from a hemmed-in start, "
        "one the planner accepted (checking it again or not gives the same answer)"
    ),
    "pushlog.execution.policy.x_replan__mutmut_94": (
        "check_start=None for check_start=False: the planner only tests its truth"
    ),
    "pushlog.execution.policy.x__attribute__mutmut_2": (
        "< for <= before the early return: with no new onset the comprehension is empty "
        "anyway (only the clearance is computed for nothing)"
    ),
    "pushlog.execution.policy.x__planned_clearance__mutmut_15": (
        "`or True` on `if paths`: approach() returns None or a non-empty list of paths, never []"
    ),
    "pushlog.execution.policy.x__planned_clearance__mutmut_21": (
        "float(None) in the branch for no paths, which approach() never returns"
    ),
    "pushlog.execution.policy.x__planned_clearance__mutmut_22": (
        "float('XXnanXX') in the branch for no paths, which approach() never returns"
    ),
    "pushlog.execution.policy.x__planned_clearance__mutmut_23": ("float('NAN') is float('nan')"),
    "pushlog.execution.policy.x__replan_step__mutmut_55": (
        "the first two steps' ids for the first one's: only again[0] and whether it is empty "
        "are read"
    ),
    "pushlog.execution.policy.x__replan_step__mutmut_63": (
        "avoid = None for avoid = []: it is only read as a truth value after"
    ),
    "pushlog.io.store.trials.x__frames_table__mutmut_129": (
        "an empty (0, 4) array for an empty (0, 3) one: only its first three columns are "
        "written, and an empty column is empty either way"
    ),
    "pushlog.io.store.trials.x__frames_table__mutmut_148": (
        "an empty (0, 4) array for an empty (0, 3) one: only its first three columns are "
        "written, and an empty column is empty either way"
    ),
    "pushlog.io.store.plan.x__located__mutmut_4": (
        "an absolute path also joined to the plan's directory: the join gives the path itself"
    ),
    "pushlog.io.store.plan.x__write_tree__mutmut_75": (
        "scale.y of a LINE_LIST: unused (visualization_msgs/Marker: only scale.x, the width)"
    ),
    "pushlog.io.store.plan.x__write_tree__mutmut_76": (
        "scale.z of a LINE_LIST: unused (visualization_msgs/Marker: only scale.x, the width)"
    ),
    "pushlog.io.store.plan.x__write_tree__mutmut_12": (
        "z=0.0 dropped from a Point: rosbags' default message fills it with 0.0"
    ),
    "pushlog.io.store.plan.x__write_tree__mutmut_39": (
        "id=0 dropped from the Marker: the default message's id is 0"
    ),
    "pushlog.execution.policy.x_approach__mutmut_16": (
        "planners[+1] for planners[-1]: approach_planners returns two, so both name the second"
    ),
    "pushlog.io.store.trials.x__frames_table__mutmut_22": (
        "zip strictness: a dataset holds one configuration per trial by construction"
    ),
    "pushlog.io.store.trials.x__frames_table__mutmut_25": (
        "zip strictness: a dataset holds one configuration per trial by construction"
    ),
    "pushlog.io.store.trials.x__frames_table__mutmut_26": (
        "zip strictness: a dataset holds one configuration per trial by construction"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_101": (
        "the trial column's dtype not forced: it is read from an int64 parquet column"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_103": (
        "the trial column's dtype not forced: it is read from an int64 parquet column"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_108": (
        "argsort without kind='stable': save_trials writes the frames grouped by trial in "
        "time order, and numpy's sort leaves an already sorted int64 column in place"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_110": (
        "argsort without kind='stable': save_trials writes the frames grouped by trial in "
        "time order, and numpy's sort leaves an already sorted int64 column in place"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_112": (
        "argsort without kind='stable': save_trials writes the frames grouped by trial in "
        "time order, and numpy's sort leaves an already sorted int64 column in place"
    ),
    "pushlog.io.store.trials.x__dataset__mutmut_120": (
        "one more bound past the last trial: the loop reads bounds[k + 1] for k < len(kept)"
    ),
    "pushlog.io.store.plan.x_write_plan__mutmut_10": (
        "the explicit pushlog_version key renamed: plan.to_json(), merged just before it, "
        "carries pushlog_version already"
    ),
    "pushlog.planning.lattice.x_cell_of__mutmut_4": (
        "dtype=None in np.asarray(pose): each value goes through float() next"
    ),
    "pushlog.planning.lattice.x_cell_of__mutmut_6": (
        "dtype dropped from np.asarray(pose): each value goes through float() next"
    ),
    "pushlog.io.store.plan.x__write_step__mutmut_96": (
        "1000000001 for 1e9 in the replay tick: int() of the two quotients is the same tick "
        "for every rate a recording has (10 or 30 Hz: 100000000 and 33333333 ns either way)"
    ),
    "pushlog.planning.lattice.x_improve__mutmut_6": (
        "left < 0 for left <= 0: with no budget left the next searches get max_expansions=0, "
        "expand nothing, find nothing and are not complete, so best and used are the same"
    ),
    "pushlog.planning.lattice.x_cell_of__mutmut_19": (
        "ny + 2 for ny + 1: the clamp only binds beyond the map, and every lattice pose is in it"
    ),
    "pushlog.execution.policy.x__replan_step__mutmut_12": (
        "dtype=None in np.asarray(last.start): a StepOutcome's start is a list of floats"
    ),
    "pushlog.execution.policy.x__replan_step__mutmut_14": (
        "dtype dropped from np.asarray(last.start): a StepOutcome's start is a list of floats"
    ),
    "pushlog.execution.policy.x_without_sequences__mutmut_15": (
        "kept=None for kept=False: the replan's library is only read through `if s.kept`, "
        "and it is never saved"
    ),
    "pushlog.execution.policy.xǁExecutionǁto_json__mutmut_9": (
        "library not blanked before asdict: deep-copied, then deleted (slower, same output)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_5": (
        "dtype dropped from np.asarray(outline): shapely converts the coordinates to float64 itself"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_7": (
        "dtype dropped from np.asarray(outline): shapely converts the coordinates to float64 itself"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_10": (
        "area <= 0 to area < 0: a valid polygon has a positive area, and an invalid one is "
        "refused by the first term"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_59": (
        "endpoint=False to endpoint=None: None is false for numpy.linspace"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_68": (
        "`interior.size or True`: np.vstack with an empty (0, 2) interior gives the boundary itself"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_83": (
        "the fine measuring grid one row or column shorter: those points lie within the fine "
        "step of the outline, whose dense points remain, and the cover radius adds the fine "
        "step as slack for exactly this discretisation; the cover stays an upper bound within"
        " the tested 8 mm (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_90": (
        "the fine measuring grid one row or column shorter: those points lie within the fine "
        "step of the outline, whose dense points remain, and the cover radius adds the fine "
        "step as slack for exactly this discretisation; the cover stays an upper bound within"
        " the tested 8 mm (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_102": (
        "fewer, more or shifted dense outline points for measuring the cover radius: the "
        "interior fine grid and the remaining outline points bound it the same within the "
        "fine step's slack (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_103": (
        "fewer, more or shifted dense outline points for measuring the cover radius: the "
        "interior fine grid and the remaining outline points bound it the same within the "
        "fine step's slack (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_104": (
        "fewer, more or shifted dense outline points for measuring the cover radius: the "
        "interior fine grid and the remaining outline points bound it the same within the "
        "fine step's slack (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_105": (
        "fewer, more or shifted dense outline points for measuring the cover radius: the "
        "interior fine grid and the remaining outline points bound it the same within the "
        "fine step's slack (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_107": (
        "fewer, more or shifted dense outline points for measuring the cover radius: the "
        "interior fine grid and the remaining outline points bound it the same within the "
        "fine step's slack (equivalent under the specification, not bit for bit)"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_122": (
        "dtype dropped from the ring's coordinates: shapely returns float64"
    ),
    "pushlog.planning.collision.xǁFootprintǁsample__mutmut_124": (
        "dtype dropped from the ring's coordinates: shapely returns float64"
    ),
    "pushlog.planning.collision.x__farthest_from__mutmut_13": (
        "a block one point longer than the step: blocks overlap by one point, and the maximum"
        " is the same"
    ),
    "pushlog.planning.collision.x_inflated__mutmut_8": (
        "dtype dropped: shapely's coordinates are float64 either way"
    ),
    "pushlog.planning.collision.x_inflated__mutmut_10": (
        "dtype dropped: shapely's coordinates are float64 either way"
    ),
    "pushlog.planning.collision.x_inflated__mutmut_14": (
        "dtype dropped: shapely's coordinates are float64 either way"
    ),
    "pushlog.planning.collision.x_inflated__mutmut_16": (
        "dtype dropped: shapely's coordinates are float64 either way"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree__mutmut_3": (
        "dtype dropped from the poses: the compiled kernel computes the same for integer or "
        "float poses"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree_numpy__mutmut_3": (
        "dtype dropped from the poses: numpy promotes them to float64 in the first product"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree__mutmut_5": (
        "dtype dropped from the poses: the compiled kernel computes the same for integer or "
        "float poses"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree_numpy__mutmut_5": (
        "dtype dropped from the poses: numpy promotes them to float64 in the first product"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree__mutmut_32": (
        "reshape(-2, 3): numpy reads any negative size as 'infer', like -1"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree_numpy__mutmut_15": (
        "reshape(-2, 3): numpy reads any negative size as 'infer', like -1"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree_numpy__mutmut_19": (
        "flat[:, :3] for flat[:, :2]: Grid.clearance reads only the x and y of its argument"
    ),
    "pushlog.planning.collision.xǁCheckerǁfree_numpy__mutmut_20": (
        ">= for > against the circumradius: a distance-field value (res·√k less res·√2) equal"
        " to a circumradius to the last bit does not occur; the compiled path uses >"
    ),
    "pushlog.planning.collision.xǁCheckerǁ_points_ok__mutmut_31": (
        ">= for > against cover + margin: a distance-field value equal to cover + res·√2 to "
        "the last bit does not occur (cover is measured on a 5 mm grid)"
    ),
    "pushlog.library.build.x__merged_into__mutmut_12": (
        "dtype dropped from the used finals: they are float64 already"
    ),
    "pushlog.library.build.x__merged_into__mutmut_14": (
        "dtype dropped from the used finals: they are float64 already"
    ),
    "pushlog.library.build.x__merged_into__mutmut_16": (
        "reshape(-2, 3): numpy reads any negative size as 'infer', like -1"
    ),
    "pushlog.library.build.x__merged_into__mutmut_35": (
        ">= for > at chi2_max: a Mahalanobis d² of real outcomes equal to the threshold to "
        "the last bit does not occur"
    ),
    "pushlog.library.build.x__merged_into__mutmut_44": (
        "`(~out).any() or True`: welford of no finals is EMPTY, the else branch's value"
    ),
    "pushlog.library.build.x__outcomes__mutmut_29": (
        "zip(..., strict=None) for strict=True: the outlier mask is computed from these "
        "trials' finals, one entry per trial, so the lengths are equal by construction"
    ),
    "pushlog.library.build.x__outcomes__mutmut_32": (
        "zip without strict: the outlier mask has one entry per trial by construction"
    ),
    "pushlog.library.build.x__outcomes__mutmut_33": (
        "zip(..., strict=False): the outlier mask has one entry per trial by construction"
    ),
    "pushlog.execution.policy.xǁExecutionǁto_json__mutmut_4": (
        "expected=None for expected=[] in the copy: the field is deleted from the summary "
        "right after, so only the cost of converting it changes"
    ),
    "pushlog.execution.policy.xǁExecutionǁto_json__mutmut_5": (
        "plans=None for plans=[]: the field is deleted from the summary right after"
    ),
    "pushlog.execution.policy.xǁExecutionǁto_json__mutmut_7": (
        "expected kept in the copy: converted, then deleted from the summary (cost only)"
    ),
    "pushlog.execution.policy.xǁExecutionǁto_json__mutmut_8": (
        "plans kept in the copy: converted, then deleted from the summary (cost only)"
    ),
    "pushlog.execution.policy.x_look_again__mutmut_9": (
        "`or 2.0` for `or 1.0`: it is used only when the robot stands where the object was, "
        "where the offset it divides is zero, so the spot is the same"
    ),
    "pushlog.execution.policy.x_first_plan__mutmut_39": (
        "check_start=None for check_start=False: the planner only tests its truth "
        "(`if check_start:`)"
    ),
    "pushlog.planning.lattice.x_plan_cost__mutmut_6": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_plan_cost__mutmut_8": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_47": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_49": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_51": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_53": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_55": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_57": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_59": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_61": (
        "dtype dropped: a pose, a goal or the map's bounds and origin are floats already"
    ),
    "pushlog.planning.lattice.x_search__mutmut_2": (
        "a default cap of 100 001 expansions for 100 000: only a search needing exactly "
        "that many tells them apart (every caller passes its own cap)"
    ),
    "pushlog.io.tablecache.x__prune__mutmut_6": (
        "only another pushlog pruning or locking the same file meanwhile reaches it (a race)"
    ),
    "pushlog.io.tablecache.x__prune__mutmut_12": (
        "only another pushlog pruning or locking the same file meanwhile reaches it (a race)"
    ),
    "pushlog.io.tablecache.x__prune__mutmut_13": (
        "only another pushlog pruning or locking the same file meanwhile reaches it (a race)"
    ),
    "pushlog.io.tablecache.x__prune__mutmut_14": (
        "only another pushlog pruning or locking the same file meanwhile reaches it (a race)"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_1": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_2": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_3": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_4": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_5": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x__stamp__mutmut_6": (
        "the stamp's key names are compared only with the stamps this same code writes"
    ),
    "pushlog.io.tablecache.x_load__mutmut_14": (
        "read whole, then refused by the same size check (memory only)"
    ),
    "pushlog.io.tablecache.x_load__mutmut_16": (
        "one byte more read: the size check refuses the same files"
    ),
    "pushlog.io.tablecache.x_save__mutmut_29": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_30": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_32": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_33": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_34": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_35": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_36": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_37": (
        "the temporary's name: it is renamed into place or removed, whatever it is called"
    ),
    "pushlog.io.tablecache.x_save__mutmut_42": (
        "the JSON text is ASCII (json.dumps escapes the rest): any encoding writes the same bytes"
    ),
    "pushlog.io.tablecache.x_save__mutmut_45": (
        "the JSON text is ASCII (json.dumps escapes the rest): any encoding writes the same bytes"
    ),
    "pushlog.io.tablecache.x_save__mutmut_49": (
        "the JSON text is ASCII (json.dumps escapes the rest): any encoding writes the same bytes"
    ),
    "pushlog.io.tablecache.x_save__mutmut_59": (
        "the temporary exists when it is removed after a failed write (mkstemp made it)"
    ),
    "pushlog.io.tablecache.x_save__mutmut_60": (
        "the temporary exists when it is removed after a failed write (mkstemp made it)"
    ),
    "pushlog.stages.stats.x__delta__mutmut_4": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x__delta__mutmut_6": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_welford_update__mutmut_2": (
        "reshape(None) keeps the shape: the pose is (3,) already"
    ),
    "pushlog.stages.stats.x_welford_update__mutmut_4": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_welford_update__mutmut_6": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_welford__mutmut_7": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_welford__mutmut_9": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_welford__mutmut_11": "numpy reads reshape(-2, 3) as reshape(-1, 3)",
    "pushlog.stages.stats.x_mad_outliers__mutmut_7": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_9": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_11": (
        "numpy reads reshape(-2, 3) as reshape(-1, 3)"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_21": (
        "the first unwrap's reference only places the branch cut for the median; the second "
        "unwrap re-centres every heading on that median (≡ mod 2π), whichever trial it was"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_24": (
        "headings mirrored about the reference: the median mirrors with them, every |z| the same"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_29": (
        "headings mirrored about the median: every |deviation| from it is the same"
    ),
    "pushlog.stages.stats.x_mad_outliers__mutmut_70": (
        "z ≥ z_max for z > z_max: a robust z exactly 3.5 (a float ratio) does not occur"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_6": "reshape(None) keeps the (3,) pose",
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_8": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_10": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_13": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_15": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_22": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.stages.stats.x_pose_mahalanobis2__mutmut_24": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.planning.index.x_sigma_points__mutmut_3": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.planning.index.x_sigma_points__mutmut_5": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.planning.index.x_sigma_points__mutmut_8": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.planning.index.x_sigma_points__mutmut_10": (
        "dtype dropped: every caller passes float64 arrays (outcome poses, means, covariances)"
    ),
    "pushlog.planning.index.x__sigma_all__mutmut_2": (
        "cholesky(None) raises LinAlgError: the fallback computes the same points one by one"
    ),
    "pushlog.planning.index.x__sigma_all__mutmut_12": "zip's strict: one mean per covariance",
    "pushlog.planning.index.x__sigma_all__mutmut_15": "zip's strict: one mean per covariance",
    "pushlog.planning.index.x__sigma_all__mutmut_16": "zip's strict: one mean per covariance",
    "pushlog.planning.index.x_build_index__mutmut_10": "dtype dropped: the σ are floats",
    "pushlog.planning.index.x_build_index__mutmut_12": "dtype dropped: the σ are floats",
    "pushlog.planning.index.x_build_index__mutmut_68": (
        "dtype dropped: numpy's default integer on 64-bit Linux is int64 (the test checks it)"
    ),
    "pushlog.planning.index.x_build_index__mutmut_66": (
        "dtype dropped: numpy's default integer on 64-bit Linux is int64 (the test checks it)"
    ),
}


def scratch_copy(dst: Path) -> Path:
    """Copy the working tree (uncommitted changes included) to ``dst``; return it."""

    def ignore(folder: str, names: list[str]) -> set[str]:
        del folder
        return {n for n in names if n in SKIP or n == "__pycache__"}

    shutil.copytree(ROOT, dst, ignore=ignore, symlinks=True)
    return dst


def run_edit(root: Path, edit: Edit, python: str) -> tuple[bool, float]:
    """Apply ``edit`` in ``root``, run its tests, restore; return (killed, seconds)."""
    path = root / edit.path
    text = path.read_text()
    if text.count(edit.old) != 1:
        raise SystemExit(
            f"mutants: {edit.path}: the edit {edit.mechanism!r} no longer matches the code "
            f"exactly once ({text.count(edit.old)} times); update tools/mutants.py"
        )
    path.write_text(text.replace(edit.old, edit.new))
    env = {**os.environ, "PYTHONPATH": str(root)}
    t0 = time.monotonic()
    try:
        run = subprocess.run(
            [python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *edit.tests],
            cwd=root,
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
    finally:
        path.write_text(text)
    return run.returncode != 0, time.monotonic() - t0


def restrict_modules(root: Path, modules: list[str]) -> None:
    """Mutate only ``modules`` in the scratch copy (``[tool.mutmut] only_mutate``)."""
    pyproject = root / "pyproject.toml"
    text = pyproject.read_text()
    start = text.index("only_mutate = [")
    end = text.index("]", start) + 1
    listed = "".join(f'    "{m}",\n' for m in modules)
    pyproject.write_text(text[:start] + f"only_mutate = [\n{listed}]" + text[end:])


def restrict_tests(root: Path, tests: list[str]) -> None:
    """Run only ``tests`` against each mutant (``pytest_add_cli_args_test_selection``).

    Fewer tests can only kill fewer mutants, so a score measured this way is a lower bound:
    the way to measure a module whose full test selection is slow (the policy's, through
    pybullet) with its fast tests alone.
    """
    pyproject = root / "pyproject.toml"
    text = pyproject.read_text()
    start = text.index("pytest_add_cli_args_test_selection = [")
    end = text.index("]", start) + 1
    listed = "".join(f'    "{t}",\n' for t in tests)
    pyproject.write_text(
        text[:start] + f"pytest_add_cli_args_test_selection = [\n{listed}]" + text[end:]
    )


def run_mutmut(root: Path, python: str, children: int) -> dict[str, str]:
    """Run mutmut in ``root``; return every mutant's status by name."""
    mutmut = str(Path(python).with_name("mutmut"))
    subprocess.run(
        [mutmut, "run", "--max-children", str(children)],
        cwd=root,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return read_status(root, python)


def read_status(root: Path, python: str) -> dict[str, str]:
    """Return every mutant's status in a mutmut tree (a stopped run's too: "not checked")."""
    mutmut = str(Path(python).with_name("mutmut"))
    listing = subprocess.run(
        [mutmut, "results", "--all", "true"], cwd=root, capture_output=True, text=True, check=True
    ).stdout
    status = {}
    for line in listing.splitlines():
        name, _, state = line.strip().rpartition(": ")
        if name:
            status[name] = state
    return status


def mutmut_diff(root: Path, python: str, name: str) -> str:
    """Return the diff lines of one mutmut mutant."""
    mutmut = str(Path(python).with_name("mutmut"))
    shown = subprocess.run(
        [mutmut, "show", name], cwd=root, capture_output=True, text=True, check=False
    ).stdout
    return "\n".join(
        ln for ln in shown.splitlines() if ln[:1] in "+-" and not ln.startswith(("+++", "---"))
    )


def module_of(name: str) -> str:
    """Return the module of a mutmut mutant name (``pushlog.a.b.x_func__mutmut_3``)."""
    return name.split(".x_", maxsplit=1)[0].split(".xǁ", maxsplit=1)[0]


def report_mutmut(
    root: Path, python: str, status: dict[str, str], where: dict[str, Path] | None = None
) -> list[str]:
    """Return the report's mutmut section (each diff from its tree in ``where``, else root)."""
    lines = ["## mutmut", "", "| module | mutants | killed | survived | equivalent | score |"]
    lines.append("|---|---|---|---|---|---|")
    by_module: dict[str, list[str]] = {}
    for name in status:
        by_module.setdefault(module_of(name), []).append(name)
    total = [0, 0, 0, 0]
    for module, names in sorted(by_module.items()):
        killed = sum(status[n] in ("killed", "timeout") for n in names)
        equivalent = sum(status[n] == "survived" and n in EQUIVALENT for n in names)
        # a mutant no test reaches ("no tests") is one the tests let through
        survived = sum(status[n] in ("survived", "no tests") for n in names) - equivalent
        counted = killed + survived
        score = f"{100 * killed / counted:.1f} %" if counted else "–"
        lines.append(
            f"| {module} | {len(names)} | {killed} | {survived} | {equivalent} | {score} |"
        )
        for k, v in enumerate((len(names), killed, survived, equivalent)):
            total[k] += v
    counted = total[1] + total[2]
    score = f"{100 * total[1] / counted:.1f} %" if counted else "–"
    lines.append(f"| **all** | {total[0]} | {total[1]} | {total[2]} | {total[3]} | **{score}** |")
    others = sorted(set(status.values()) - {"killed", "timeout", "survived", "no tests"})
    lines += [f"\n{sum(v == state for v in status.values())} mutants {state}." for state in others]
    lines += ["", "### Surviving mutants", ""]
    let_through = ("survived", "no tests")
    for name in sorted(n for n, s in status.items() if s in let_through and n not in EQUIVALENT):
        diff = mutmut_diff((where or {}).get(name, root), python, name)
        lines += [f"- `{name}`", "", "```diff", diff, "```", ""]
    if EQUIVALENT:
        lines += ["### Equivalent mutants", ""]
        lines += [f"- `{n}`: {why}" for n, why in sorted(EQUIVALENT.items())]
    return lines


def report_edits(results: list[tuple[Edit, bool, float]]) -> list[str]:
    """Return the report's section of the edit list."""
    killed = sum(k for _, k, _ in results)
    lines = [
        "## The edit list (tools/mutants.py)",
        "",
        f"**{killed} of {len(results)} killed.**",
        "",
        "| mechanism | file | tests | caught | s |",
        "|---|---|---|---|---|",
    ]
    for e, k, s in results:
        tests = ", ".join(Path(t).stem for t in e.tests)
        lines.append(
            f"| {e.mechanism} | {e.path} | {tests} | {'yes' if k else '**no**'} | {s:.0f} |"
        )
    return lines


def report_trees(trees: list[Path], python: str, out: Path) -> int:
    """Write the report of kept scratch trees' mutmut results (runs stopped early too)."""
    status: dict[str, str] = {}
    where: dict[str, Path] = {}  # each mutant's tree, for its diff
    for tree in trees:
        got = read_status(tree, python)
        status.update(got)
        where.update(dict.fromkeys(got, tree))
    lines = ["# Mutation testing of the method's modules", ""]
    lines.append(f"From the kept trees {', '.join(map(str, trees))}.")
    lines += ["", *report_mutmut(trees[0], python, status, where)]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    counts = {s: sum(v == s for v in status.values()) for s in set(status.values())}
    print(f"mutants: wrote {out}: {json.dumps(counts)}")
    return 0


def main() -> int:
    """Run the parts asked for and write the report."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    part = ap.add_mutually_exclusive_group()
    part.add_argument("--edits-only", action="store_true", help="only the edit list")
    part.add_argument("--mutmut-only", action="store_true", help="only mutmut")
    part.add_argument(
        "--report",
        nargs="+",
        type=Path,
        metavar="TREE",
        help="report the mutmut results of kept scratch trees (--keep), runs stopped early too",
    )
    ap.add_argument("--children", type=int, default=2, help="mutmut's parallel workers (2)")
    ap.add_argument(
        "--modules", nargs="+", default=None, help="mutate only these files (default: all named)"
    )
    ap.add_argument(
        "--tests", nargs="+", default=None, help="run only these test files (a lower bound)"
    )
    ap.add_argument("--out", type=Path, default=ROOT / "mutants" / "report.md")
    ap.add_argument("--keep", action="store_true", help="keep the scratch copy (to browse it)")
    args = ap.parse_args()
    python = sys.executable
    if args.report:
        return report_trees(args.report, python, args.out)
    scratch = Path(tempfile.mkdtemp(prefix="pushlog-mutants-"))
    lines = ["# Mutation testing of the method's modules", ""]
    lines.append(f"Made by `python tools/mutants.py` on {time.strftime('%Y-%m-%d %H:%M')}.")
    summary: dict[str, object] = {}
    try:
        root = scratch_copy(scratch / "tree")
        if args.modules:
            restrict_modules(root, args.modules)
        if args.tests:
            restrict_tests(root, args.tests)
        if not args.mutmut_only:
            results = []
            for k, edit in enumerate(EDITS, 1):
                killed, seconds = run_edit(root, edit, python)
                print(
                    f"[{k}/{len(EDITS)}] {'killed  ' if killed else 'SURVIVED'} {edit.mechanism}",
                    flush=True,
                )
                results.append((edit, killed, seconds))
            lines += ["", *report_edits(results)]
            summary["edits"] = {"killed": sum(k for _, k, _ in results), "total": len(results)}
        if not args.edits_only:
            status = run_mutmut(root, python, args.children)
            lines += ["", *report_mutmut(root, python, status)]
            summary["mutmut"] = {
                s: sum(v == s for v in status.values()) for s in set(status.values())
            }
    finally:
        if args.keep:
            print(f"mutants: the scratch copy is {scratch}")
        else:
            shutil.rmtree(scratch, ignore_errors=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"mutants: wrote {args.out}: {json.dumps(summary)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
