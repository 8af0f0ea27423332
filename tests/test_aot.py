"""The planner's kernels compiled ahead of time (pushlog.planning.aot): the same plans as
numba's JIT, loaded without numba, never a stale or damaged build, arguments checked."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlog.io.store.library import save_library
from pushlog.planning import aot, kernels
from pushlog.types.library import Library

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"

# Plans in the small room with everything the kernels serve: the sequence-RRT (grow,
# achievable, bucket_insert, free_poses), --improve (lattice_search, lattice_key, push_risk),
# robot repositioning (grid_astar, se2_astar), a predicted execution (the executor's robot
# planner) and the baseline (outcomes). Prints what was computed, and which modules loaded.
_PLAN = """
import json, sys
from pathlib import Path
from pushlog import api
from pushlog.planning import kernels
from pushlog.planning.baseline import baseline_plan
from pushlog.planning.params import PlanParams
service = api.PlanService(Path(sys.argv[1]), Path(sys.argv[2]))
plans = [service.plan((1.5, 1.5, 0.0), (4.2, 2.0, 1.0), PlanParams(improve=3000), seed=s,
                      predict=3) for s in (0, 1)]
base = baseline_plan(service.world, service.library, (1.5, 1.5, 0.0), (4.2, 2.0, 1.0),
                     PlanParams())
def steps(p):
    return [[s.sequence_id, s.start.tolist(), s.expected.tolist(), s.approach.tolist()]
            for s in p.steps]
print(json.dumps({
    "backend": kernels.BACKEND,
    "numba": "numba" in sys.modules, "llvmlite": "llvmlite" in sys.modules,
    "plans": [[p.status.value, p.nodes, steps(p), p.params.get("prediction")] for p in plans],
    "baseline": [base.status.value, steps(base)],
}))
"""


@pytest.fixture(scope="module")
def built() -> Path:
    """The extension for the kernels as they are: ``make``'s build, or one built now."""
    if not aot.module_path().is_file():
        aot.build()
    return aot.module_path()


def _plan_with(backend_env: dict[str, str], lib_dir: Path) -> dict[str, object]:
    env = {**os.environ, **backend_env}
    out = subprocess.run(
        [sys.executable, "-c", _PLAN, str(lib_dir), str(MAPS / "small_room.yaml")],
        capture_output=True, text=True, check=False, env=env,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    result: dict[str, object] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def test_ahead_of_time_kernels_plan_exactly_as_the_jit_without_loading_numba(
    built: Path, chair: Library, tmp_path: Path
) -> None:
    """The same plans, nodes, approach paths, predictions and baseline, bit for bit; the
    ahead-of-time process never imports numba or llvmlite, the JIT one does."""
    save_library(chair, tmp_path / "lib")
    fast = _plan_with({"PUSHLOG_JIT": "0"}, tmp_path / "lib")
    jit = _plan_with({"PUSHLOG_JIT": "1"}, tmp_path / "lib")
    assert (fast["backend"], fast["numba"], fast["llvmlite"]) == ("aot", False, False)
    assert (jit["backend"], jit["numba"]) == ("jit", True)
    plans = fast["plans"]
    assert isinstance(plans, list)
    assert [p[0] for p in plans] == ["EXACT", "EXACT"]
    assert all(p[2] for p in plans)  # pushes planned
    assert any(len(step[3]) > 2 for p in plans for step in p[2])  # a repositioning path
    assert all(p[3] is not None for p in plans)  # a prediction
    assert fast["baseline"][0] == "EXACT" and fast["baseline"][1]  # type: ignore[index]
    assert fast["plans"] == jit["plans"]
    assert fast["baseline"] == jit["baseline"]


def test_a_kernel_edit_names_another_build_and_a_damaged_build_leaves_the_jit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The build's name hashes every kernel source (one byte changed in any of them names
    another file, so a stale build is never loaded); a damaged file there is not loaded."""
    for name in aot.SOURCES:
        shutil.copy(aot.HERE / name, tmp_path / name)
    monkeypatch.setattr(aot, "HERE", tmp_path)
    first = aot.module_name()
    assert first.startswith("pushlog_kernels_")
    seen = {first}
    for name in aot.SOURCES:
        text = (tmp_path / name).read_bytes()
        (tmp_path / name).write_bytes(text + b"\n")
        seen.add(aot.module_name())
        (tmp_path / name).write_bytes(text)
    assert len(seen) == len(aot.SOURCES) + 1
    assert aot.module_name() == first
    assert kernels._ahead_of_time() is None  # nothing built in tmp_path
    aot.module_path().parent.mkdir()
    aot.module_path().write_bytes(b"\x7fELF not a module")
    assert kernels._ahead_of_time() is None


def test_a_kernel_given_another_array_type_is_refused_naming_it(built: Path) -> None:
    """An int64 array where a float64 one is compiled for (whose bits an ahead-of-time
    kernel would read as floats), a wrong rank, a non-contiguous array, a float for an
    integer: each a TypeError naming the kernel and what it needs, on both backends."""
    good = (0.5, 0.5, np.zeros((10, 10)), 0.0, 0.0, 0.1, 0.3, 0.0, 0.0)
    assert kernels.push_risk(*good) >= 0.0
    ints = np.zeros((10, 10), dtype=np.int64)
    with pytest.raises(TypeError, match=r"kernel push_risk: .*float64 array of rank 2, got int64"):
        kernels.push_risk(*good[:2], ints, *good[3:])
    with pytest.raises(TypeError, match=r"push_risk: .*rank 2, got float64 of rank 1"):
        kernels.push_risk(*good[:2], np.zeros(10), *good[3:])
    with pytest.raises(TypeError, match=r"push_risk: needs a C-contiguous"):
        kernels.push_risk(*good[:2], np.zeros((10, 20))[:, ::2], *good[3:])
    with pytest.raises(TypeError, match=r"kernel lattice_key: "):
        kernels.lattice_key(0.1, 0.1, 0.0, 0.0, 0.0, 0.1, 10.0, 10, 8)
    with pytest.raises(TypeError, match=r"push_risk takes 9 arguments, got 8"):
        kernels.push_risk(*good[:8])
    # grid_astar is compiled for any layout: a strided view is served
    grid = np.ones((8, 16), dtype=bool)[:, ::2]  # all open
    assert len(kernels.grid_astar(grid, 0, 0, 7, 7, 1000)) > 0


def test_the_build_is_named_for_the_cpu_it_was_compiled_for(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The extension targets this CPU's instructions, so its name carries the CPU's model and
    flags (the first processor of /proc/cpuinfo): other flags, another name; no cpuinfo,
    the generic build."""
    from pushlog.planning import aot

    info = tmp_path / "cpuinfo"
    first = "processor\t: 0\nmodel name\t: Some CPU\nflags\t\t: fpu sse2 avx2\n\n"
    second = "processor\t: 1\nmodel name\t: Other CPU\nflags\t\t: fpu\n"
    monkeypatch.setattr(aot, "CPUINFO", info)
    names = {}
    for label, text in [
        ("avx2", first + second),
        ("again", first),
        ("sse2", first.replace(" avx2", "")),
    ]:
        info.write_text(text)
        aot.cpu_fingerprint.cache_clear()
        names[label] = (aot.cpu_fingerprint(), aot.module_name())
    info.unlink()
    aot.cpu_fingerprint.cache_clear()
    names["none"] = (aot.cpu_fingerprint(), aot.module_name())
    monkeypatch.undo()
    aot.cpu_fingerprint.cache_clear()
    assert names["avx2"] == names["again"]  # the first processor only
    assert names["sse2"][0] != names["avx2"][0] and names["sse2"][1] != names["avx2"][1]
    assert names["none"][0] == "generic" and names["none"][1].endswith("_generic")
    assert aot.module_name().startswith(f"pushlog_kernels_{aot.source_hash()}_")
