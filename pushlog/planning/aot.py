"""The planner's kernels compiled ahead of time: one extension module, loaded without numba.

numba compiles the ``*_kernels`` modules at run time and caches them on disk, but every
process still imports numba and sets up its CPU target before the first cached kernel
loads: about 0.4 s of a 1 s ``pushlog plan``. numba's ``pycc`` compiles the same Python
functions into a CPython extension module that needs neither numba nor llvmlite to load,
so a command that plans pays none of that.

The extension is built per source: its name carries a hash of the kernel modules and of
this file (:data:`SIGNATURES` included), so an edited kernel is never served by a stale
build (:func:`module_path` then names a file that does not exist yet, and the planner uses
numba's JIT until ``python -m pushlog.planning.aot`` builds it again; ``make`` does).
The extension is compiled for this machine's CPU (its instruction set extensions: a build
for a generic x86-64 ran the long lattice and A* searches up to 1.4x slower than the JIT,
which targets the host), so its name also carries a fingerprint of the CPU it was built on
(:func:`cpu_fingerprint`, read from ``/proc/cpuinfo``): a checkout moved to another CPU
never loads an extension built for instructions it may lack. Where the CPU cannot be read
the build targets a generic CPU. ``PUSHLOG_JIT=1`` in the environment makes
:mod:`pushlog.planning.kernels` use the JIT even where the extension is built (the tests
compare the two).

numba's ``pycc`` is deprecated in favour of a successor that is not released yet; it is
the one tool that compiles these functions as they are (no second implementation in C to
keep in step with the JIT's), and a build that fails only leaves the JIT in use.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.machinery
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
CPUINFO = Path("/proc/cpuinfo")
SOURCES = ("jit.py", "collision_kernels.py", "rrt_kernels.py", "lattice_kernels.py",
           "robot_kernels.py", "aot.py")  # fmt: skip

# The kernels the planner calls from Python: name → (module, return type, argument types),
# in numba's notation. These are the types of the planner's real calls (one each); the
# wrapper of :mod:`pushlog.planning.kernels` refuses any other, on either path, because an
# ahead-of-time kernel given an int64 array where it expects float64 would read its bits
# as floats.
SIGNATURES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "free_poses": ("collision_kernels", "b1[::1]",
                   ("f8[:, ::1]", "f8", "f8[:, ::1]", "f8[:, ::1]", "f8", "f8", "f8", "f8")),
    "farthest_from": ("collision_kernels", "f8", ("f8[:, ::1]", "f8[:, ::1]")),
    "achievable": ("collision_kernels", "b1[::1]",
                   ("f8[::1]", "i8[::1]", "f8[:, :, ::1]", "f8[:, :, ::1]", "f8", "f8[:, ::1]",
                    "f8", "f8", "f8[:, ::1]", "f8", "f8[:, ::1]", "f8", "f8", "f8")),
    "outcomes": ("rrt_kernels", "Tuple((f8[:, ::1], f8[::1], b1[::1]))",
                 ("f8[::1]", "f8[:, ::1]", "i8[::1]", "f8", "f8", "f8", "f8", "f8", "f8", "f8",
                  "f8", "f8")),
    "bucket_insert": ("rrt_kernels", "none",
                      ("i8[:, ::1]", "i8[::1]", "i8", "f8", "f8", "f8", "f8", "f8")),
    "grow": ("rrt_kernels", "UniTuple(i8, 3)",
             ("f8[:, ::1]", "f8[::1]", "f8[::1]", "f8[::1]", "f8[:, ::1]", "i8[::1]", "i8[::1]",
              "b1[::1]", "i8[::1]", "i8[:, ::1]", "i8[::1]", "f8", "b1[:, ::1]", "i1[:, ::1]",
              "f8[:, ::1]", "f8[:, :, ::1]", "f8[:, :, ::1]", "f8[::1]", "f8[:, ::1]",
              "f8[:, ::1]", "f8[:, ::1]", "f8[::1]", "f8")),
    "lattice_key": ("lattice_kernels", "i8",
                    ("f8", "f8", "f8", "f8", "f8", "f8", "i8", "i8", "i8")),
    "push_risk": ("lattice_kernels", "f8",
                  ("f8", "f8", "f8[:, ::1]", "f8", "f8", "f8", "f8", "f8", "f8")),
    "lattice_search": ("lattice_kernels",
                       "Tuple((i8, f8[:, ::1], i8[::1], i8[::1], i8, i8, i8, f8))",
                       ("f8[::1]", "f8[::1]", "f8[::1]", "f8[::1]", "f8[:, ::1]",
                        "f8[:, :, ::1]", "f8[:, :, ::1]", "f8[::1]", "f8[:, ::1]", "f8[:, ::1]",
                        "f8[:, ::1]", "f8[::1]", "f8", "i8[::1]")),
    "grid_astar": ("robot_kernels", "i8[:, :]", ("b1[:, :]", "i8", "i8", "i8", "i8", "i8")),
    "se2_astar": ("robot_kernels", "i8[:, ::1]",
                  ("f8[:, ::1]", "f8[::1]", "f8[::1]", "f8[:, ::1]", "f8[:, ::1]", "i8[::1]",
                   "i8[::1]", "i8[::1]", "i8")),
}  # fmt: skip


def source_hash() -> str:
    """Return the first 16 hex digits of the SHA-256 of the kernels' sources and this file."""
    digest = hashlib.sha256()
    for name in SOURCES:
        digest.update((HERE / name).read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def cpu_fingerprint() -> str:
    """Return 16 hex digits naming this machine's CPU model and features, or ``generic``.

    From the first processor's ``model name`` and ``flags`` in ``/proc/cpuinfo`` (Linux); a
    system without it gets ``generic``, and its extension targets a generic CPU.
    """
    try:
        text = CPUINFO.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return "generic"
    fields = {}
    for line in text.splitlines():
        if not line.strip():
            break  # the first processor only
        key, _, value = line.partition(":")
        fields[key.strip()] = value.strip()
    model, flags = fields.get("model name", ""), fields.get("flags", "")
    if not (model or flags):
        return "generic"
    return hashlib.sha256(f"{model}|{flags}".encode()).hexdigest()[:16]


def module_name() -> str:
    """Return the extension's module name for the kernels as they are now, on this CPU."""
    return f"pushlog_kernels_{source_hash()}_{cpu_fingerprint()[:8]}"


def module_path() -> Path:
    """Return where the extension for the kernels as they are now is (or would be) built."""
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return HERE / "__pycache__" / f"{module_name()}{suffix}"


def build(path: Path | None = None) -> Path:
    """Compile every kernel of :data:`SIGNATURES` into one extension at ``path``; return it.

    Compiled in a scratch directory and moved into place, so a reader never sees half a
    module. Takes about 15 s on this project's 2-core machine; needs a C compiler.
    """
    with warnings.catch_warnings():  # pycc's pending deprecation: see the module's docstring
        warnings.simplefilter("ignore")
        from numba.pycc import CC  # type: ignore[attr-defined]  # noqa: PLC0415 - only to build

    target = path or module_path()
    name = target.name.split(".", 1)[0]
    cc = CC(name)  # type: ignore[no-untyped-call]
    if cpu_fingerprint() != "generic":  # this CPU's instructions: see the module's docstring
        import llvmlite.binding as llvm  # type: ignore[import-untyped]  # noqa: PLC0415

        cc.target_cpu = llvm.get_host_cpu_name()
    for kernel, (module, ret, args) in SIGNATURES.items():
        fn = getattr(importlib.import_module(f"pushlog.planning.{module}"), kernel)
        cc.export(kernel, f"{ret}({', '.join(args)})")(fn.py_func)  # type: ignore[no-untyped-call]
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        cc.output_dir = tmp
        cc.output_file = target.name
        cc.compile()
        (Path(tmp) / target.name).replace(target)
    return target


def _say(line: str) -> None:
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


def main() -> None:
    """``python -m pushlog.planning.aot [--force]``: build the extension unless it is there.

    Builds of earlier sources are removed. A build that fails (no C compiler, no Python
    headers) says so in one line and exits 0: the planner then runs on numba's JIT, as fast
    once warm, only slower to start.
    """
    path = module_path()
    if path.is_file() and "--force" not in sys.argv[1:]:
        _say(f"pushlog kernels: compiled ahead of time, up to date ({path.name})")
        return
    _say(f"pushlog kernels: compiling ahead of time into {path.name} (15-60 s)")
    try:
        build(path)
    except Exception as err:  # noqa: BLE001 - any failure leaves the JIT serving; say why
        reason = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
        _say(f"pushlog kernels: not compiled ahead of time ({reason}); numba's JIT is used")
        return
    for old in path.parent.glob("pushlog_kernels_*"):
        if old != path:
            old.unlink(missing_ok=True)
    _say(f"pushlog kernels: built {path}")


if __name__ == "__main__":
    main()
