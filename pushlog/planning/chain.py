"""Plans whose pushes survive where the push before them may leave the object.

The planner tests a plan's step k ≥ 1 from the pose the plan expects, X_k = X_{k−1} ⊕ μ,
but the object comes to rest anywhere in that push's spread, and the executor tests the
step again from there (docs/method.md, "Execution"). A plan threaded through clutter at
the mean then failed that re-test push after push: each replan's next step again
achievable only from its mean ("not achievable" storms, the object edging into a corner
until hemmed in). So a step is *robust* when its sequence passes the same achievability
test from each of the 6 sigma points of step k − 1's outcome,

    X_{k−1} ⊕ χᵢ,  χᵢ = μ ± ζ_c (√Σ)ᵢ,  √Σ the lower Cholesky factor of step k − 1's Σ,

with ζ_c = ``PlanParams.chain_zeta`` (1, where the pushes mostly land, is the measured
setting; 0, the default, turns the test off; the step itself is still tested at the
planner's ζ from each). The planner keeps searching past a plan with
a step that is not (:mod:`pushlog.planning.planner`). *Deviation:* the paper tests each
step from the mean only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.planning.collision import Footprint
from pushlog.planning.index import SequenceIndex, sigma_points
from pushlog.planning.params import PlanParams
from pushlog.planning.rrt import achievable_from
from pushlog.planning.world import World

FloatArray = npt.NDArray[np.float64]


def landings(index: SequenceIndex, at: npt.ArrayLike, si: int, params: PlanParams) -> FloatArray:
    """Return the 6 poses (6, 3) where sequence ``si`` of ``index`` pushed from ``at`` may rest.

    Its sigma points at ``params.chain_zeta`` without the mean, with the plan's execution
    noise (``params.extra_std``) in the covariance as in the planner's own sigma points.
    """
    extra = np.diag(np.square(np.asarray(params.extra_std, dtype=np.float64)))
    points = sigma_points(index.mean[si], index.cov[si] + extra, params.chain_zeta)[1:]
    return se2.compose(np.asarray(at, dtype=np.float64), points)


def fragile_step(
    world: World,
    object_fp: Footprint,
    robot_fp: Footprint,
    index: SequenceIndex,
    poses: FloatArray,
    sequences: Sequence[int],
    params: PlanParams,
) -> int | None:
    """Return the first step k ≥ 1 of a chain that is not robust, or None.

    ``poses`` (P + 1, 3): the chain's rest poses, start first; ``sequences`` (P): indices
    into ``index``. None also when ``params.chain_zeta`` is 0 (the paper's test).
    """
    if params.chain_zeta <= 0:
        return None
    for k in range(1, len(sequences)):
        for x in landings(index, poses[k - 1], int(sequences[k - 1]), params):
            ok = achievable_from(
                world, object_fp, robot_fp, index, x, params.clearance, [int(sequences[k])]
            )
            if not ok[0]:
                return k
    return None
