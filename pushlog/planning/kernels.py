"""The planner's kernels as the planner calls them: ahead of time where built, else numba's JIT.

:mod:`pushlog.planning.aot` builds the ``*_kernels`` modules into one extension module;
where it is built for the kernels as they are now, loading it costs milliseconds and
imports neither numba nor llvmlite. Anywhere else (a fresh checkout before ``make``, a
machine with no C compiler, ``PUSHLOG_JIT=1``) the same functions run through numba's JIT
and its on-disk cache. Both compute the same thing from the same source (a test plans both
ways and compares); :data:`BACKEND` says which one this process uses.

Every call's arguments are checked against :data:`pushlog.planning.aot.SIGNATURES` first:
an ahead-of-time kernel reads an array's memory as the type it was compiled for, so an
array of another dtype, rank or layout is refused with a ``TypeError`` naming the kernel
and the argument, on both paths alike.
"""

from __future__ import annotations

import importlib
import importlib.util
import operator
import os
import re
from collections.abc import Callable
from typing import Any

import numpy as np

from pushlog.planning.aot import SIGNATURES, module_name, module_path

_DTYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64), "i1": np.dtype(np.int8),
           "b1": np.dtype(np.bool_)}  # fmt: skip
_ARRAY = re.compile(r"^(\w\w)\[([:, 1]*)\]$")


def _checker(spec: str) -> Callable[[Any], Any]:
    """Return the check of one argument of numba type ``spec`` (e.g. ``f8[:, ::1]``, ``i8``)."""
    if spec == "f8":
        return float
    if spec == "i8":
        return operator.index
    match = _ARRAY.match(spec)
    if match is None:  # pragma: no cover - SIGNATURES is written by hand
        raise ValueError(f"kernel argument type {spec!r} is not one this module checks")
    dtype, ndim, contiguous = _DTYPES[match[1]], match[2].count(",") + 1, "::1" in match[2]

    def check(value: Any) -> Any:  # noqa: ANN401 - any argument, checked here
        if not (
            isinstance(value, np.ndarray)
            and value.dtype == dtype
            and value.ndim == ndim
            and (value.flags.c_contiguous or not contiguous)
        ):
            got = getattr(value, "dtype", type(value).__name__), getattr(value, "ndim", "-")
            raise TypeError(f"needs a {'C-contiguous ' * contiguous}{dtype} array of rank "
                            f"{ndim}, got {got[0]} of rank {got[1]}")  # fmt: skip
        return value

    return check


def _wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    """Return ``fn`` behind the argument checks of kernel ``name``."""
    checks = tuple(_checker(spec) for spec in SIGNATURES[name][2])

    def kernel(*args: Any) -> Any:  # noqa: ANN401 - numba's kernels are untyped
        if len(args) != len(checks):
            raise TypeError(f"kernel {name} takes {len(checks)} arguments, got {len(args)}")
        try:
            checked = [check(a) for check, a in zip(checks, args, strict=True)]
        except TypeError as err:
            raise TypeError(f"kernel {name}: {err}") from None
        return fn(*checked)

    kernel.__name__ = kernel.__qualname__ = name
    kernel.__doc__ = fn.__doc__
    return kernel


def _ahead_of_time() -> Any | None:  # noqa: ANN401 - an extension module, untyped
    """Return the extension module built for these sources, or None where there is none."""
    if os.environ.get("PUSHLOG_JIT", "") not in ("", "0"):
        return None
    path = module_path()
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location(module_name(), path)
    if spec is None or spec.loader is None:  # pragma: no cover - an extension path always has one
        return None
    try:
        module = importlib.util.module_from_spec(spec)  # an extension is loaded here
        spec.loader.exec_module(module)
    except (
        ImportError,
        OSError,
    ):  # built for another interpreter or a damaged file: the JIT serves
        return None
    return module


def _load() -> tuple[str, dict[str, Callable[..., Any]]]:
    """Return the backend's name and every kernel of SIGNATURES, wrapped."""
    aot = _ahead_of_time()
    fns: dict[str, Callable[..., Any]] = {}
    for name, (module, _, _) in SIGNATURES.items():
        if aot is not None:
            fns[name] = getattr(aot, name)
        else:
            fns[name] = getattr(importlib.import_module(f"pushlog.planning.{module}"), name)
    return ("aot" if aot is not None else "jit"), {n: _wrap(n, f) for n, f in fns.items()}


BACKEND, _KERNELS = _load()
free_poses = _KERNELS["free_poses"]
farthest_from = _KERNELS["farthest_from"]
achievable = _KERNELS["achievable"]
outcomes = _KERNELS["outcomes"]
bucket_insert = _KERNELS["bucket_insert"]
grow = _KERNELS["grow"]
lattice_key = _KERNELS["lattice_key"]
push_risk = _KERNELS["push_risk"]
lattice_search = _KERNELS["lattice_search"]
grid_astar = _KERNELS["grid_astar"]
se2_astar = _KERNELS["se2_astar"]
