"""numba kernels of the simulator layer: helpers that read MuJoCo's data layout (flat row-major 3x3 frames)."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def geom_capsule_endpoints(geom_xpos, geom_xmat, geom_ids, half_lengths, A, B):  # pragma: no cover - jitted
    """Endpoints of MuJoCo capsule geoms (centre +- half length along the geom z axis), into A and B.

    Args:
        geom_xpos: ``MjData.geom_xpos`` (ngeom, 3) [m].
        geom_xmat: ``MjData.geom_xmat`` (ngeom, 9), each row a row-major rotation matrix.
        geom_ids: The capsule geoms (C,) (int64).
        half_lengths: Their half lengths ``geom_size[:, 1]`` (C,) [m].
        A, B: Outputs (C, 3) [m]: the lower and upper endpoints along each geom's z axis.
    """
    for i in range(geom_ids.shape[0]):
        g = geom_ids[i]
        h = half_lengths[i]
        for r in range(3):
            axis = geom_xmat[g, 3 * r + 2]
            A[i, r] = geom_xpos[g, r] - h * axis
            B[i, r] = geom_xpos[g, r] + h * axis
