"""numba set up for the planner's compiled kernels (``*_kernels`` modules).

Each kernel module imports this first, so that numba's CPU target is loaded the fast way
(:func:`_load_cpu_target`) before any kernel is.
"""

from __future__ import annotations

import numba.np.linalg
import numpy as np
import numpy.typing as npt
from numba.core.registry import cpu_target

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def _load_cpu_target() -> None:
    """Set numba's CPU target up now, without its BLAS probe's import of scipy.linalg.

    The first kernel numba loads sets its target up, and that imports numba.np.arraymath,
    which probes for BLAS by importing scipy.linalg: 0.13 s of a 1 s ``pushlog plan``, for
    nothing (no kernel here calls BLAS, and scipy is a dependency of pushlog). The probe is
    answered "available" while the target loads, and numba's own check put back at once,
    so that anything compiled later that does call BLAS is checked as numba checks it.
    """
    probe = numba.np.linalg.ensure_blas
    numba.np.linalg.ensure_blas = lambda: None
    try:
        cpu_target.target_context.refresh()
    finally:
        numba.np.linalg.ensure_blas = probe


_load_cpu_target()
