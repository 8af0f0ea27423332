"""The execution monitor's tests (docs/method.md, "Execution").

After each push the observed pose x_o is tested against the expected one, μ = the step's
start (observed) ⊕ the sequence's mean, with the outcome covariance rotated into the map
(J Σ Jᵀ)::

    d² = (x_o − μ)ᵀ Σ⁻¹ (x_o − μ) ≤ χ²₃(0.95) ≈ 7.81          (the paper; ``monitor="chi2"``)

By default the threshold is the 95 % prediction region of a new outcome when μ and Σ are
estimated from the sequence's n trials (:func:`prediction_threshold`, Hotelling's T²),
which is wider than χ²₃ for few trials and tends to it as n grows.

A significant deviation, or a plan used up short of the goal, triggers a new plan from x_o.
The paper relaxes its goal tolerances by the distance to the goal (Eqs. 8–9, :func:`relaxed`;
``execute --replan-goal relaxed``)::

    δ = dist(x_o, goal) / dmax + δmax        ω = π · dist(x_o, goal) / dmax + ωmax

pushlog's default plans replans to δmax and ωmax themselves (``--replan-goal strict``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import numpy.typing as npt
from scipy.stats import chi2, f

from pushlog.geometry import se2
from pushlog.planning.params import PlanParams
from pushlog.stages.stats import pose_mahalanobis2

FloatArray = npt.NDArray[np.float64]

MIN_STD_XY = 0.01
MIN_STD_THETA = math.radians(1.0)


def prediction_threshold(n: int, level: float = 0.95, dims: int = 3) -> float:
    """Return the d² below which a new outcome falls with probability ``level``.

    With the mean and covariance estimated from ``n`` Gaussian trials, a new outcome x
    satisfies n/(n+1) · (x − x̄)ᵀ S⁻¹ (x − x̄) · (n − p)/(p(n − 1)) ~ F(p, n − p), so the
    region is d² ≤ (n+1)/n · p(n−1)/(n−p) · F⁻¹(level; p, n−p) (Hotelling's T² prediction
    region). At n = 8 it is 25.6 where χ²₃(0.95) is 7.81: the χ² test, which treats the
    estimate as the truth, flags 29 % of outcomes of a perfectly modelled 8-trial push. It
    tends to χ²₃ as n grows (8.6 at n = 100). With n ≤ p the spread cannot be estimated (the
    covariance floor governs) and χ²_p is returned.
    """
    if n <= dims:
        return float(chi2.ppf(level, dims))
    scale = (n + 1) / n * dims * (n - 1) / (n - dims)
    return scale * float(f.ppf(level, dims, n - dims))


def deviation2(observed: FloatArray, expected: FloatArray, cov_map: FloatArray) -> float:
    """Return d² of an observed pose against the expected one (heading difference wrapped).

    A covariance estimated from few trials is singular (three trials span at most a plane
    in (x, y, θ)), so a floor of (1 cm)², (1 cm)², (1°)² is added to its diagonal: the test
    never trusts a spread tighter than the robot can observe.
    """
    floor = np.diag([MIN_STD_XY**2, MIN_STD_XY**2, MIN_STD_THETA**2])
    return pose_mahalanobis2(observed, expected, cov_map + floor)


def expected_outcome(
    start: FloatArray, mean: FloatArray, covariance: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Return where a push from ``start`` should end, μ = start ⊕ mean, and Σ in the map."""
    return se2.compose(start, mean), se2.rotate_covariance(covariance, start[2])


def relaxed(
    params: PlanParams,
    observed: FloatArray,
    goal: FloatArray,
    dmax: float,
    delta: float,
    omega: float,
) -> PlanParams:
    """Return plan parameters with the goal tolerances of Eqs. 8–9 (δmax, ωmax = delta, omega)."""
    dist = math.hypot(*(observed[:2] - goal[:2]))
    return replace(params, delta=dist / dmax + delta, omega=math.pi * dist / dmax + omega)


within = se2.within  # the goal test, shared with the planner (a start inside the goal)
