"""numba kernels of the simulator layer: helpers that read MuJoCo's data layout (flat row-major 3x3 frames)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pliant.geometry.distances import capsule_sphere_witness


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


@njit(cache=True)
def _min_into(x, m):  # pragma: no cover - jitted
    """``min(m, x)`` as numpy's ``min`` reduces: a NaN wins."""
    if x != x or x < m:
        return x
    return m


@njit(cache=True)
def record_truth(
    j,
    centers,
    radii,
    has_plane,
    forces,
    floor,
    geom_xpos,
    geom_xmat,
    xpos,
    qpos,
    mocap_pos,
    mocap_quat,
    ids,
    capsules,
    ends,
    dist,
    rows,
    cols,
):  # pragma: no cover - jitted
    """One tick of the ground truth's sphere-only measurement, written into row ``j`` of ``rows``.

    The arithmetic of :meth:`pliant.sim.ground_truth.GroundTruth.measure` for spheres (and the workbench), in
    one call instead of a dozen numpy operations: the capsule endpoints from MuJoCo's geom frames, the sphere
    centres (a physical body's where its springs carried it), the signed capsule-sphere distances of
    :func:`pliant.geometry.distances.capsule_sphere_distance_unchecked` (``capsule_sphere_witness`` with no
    previous normal), their minima per capsule and per obstacle, the table clearance (``has_plane``), the elbow,
    the contact forces ``forces`` (P,) and ``floor`` computed by the caller, and the scene's pose. The tick's
    values come first, the arrays that stay the same for a run after them (the caller passes those as one tuple);
    each numba argument costs about 0.1 us a call, so the run's constants come packed in few arrays.

    Args:
        ids: int64 (C + 2P + 1,): the capsule geoms (C), the physical bodies' truth slots (P) and MuJoCo bodies
            (P), the elbow body.
        capsules: (2, C): the capsules' half lengths and radii [m].
        ends: (2, C, 3) and dist (C, N): work arrays (capsule endpoints A, B [m]; distances [m]).
        rows: (R, W): a row per tick; the channels true_clearance (C), obstacle_clearance (N), table_clearance,
            obstacle_centers (N, 3), obstacle_radii (N), elbow (3), contact_force (P), table_contact_force,
            sim_qpos, mocap_pos, mocap_quat flattened in that order, channel ``c`` from column ``cols[c]`` on.
    """
    n_c, n_s = capsules.shape[1], centers.shape[0]
    n_p = (ids.shape[0] - n_c - 1) // 2
    cap, radius = ids[:n_c], capsules[1]
    A, B = ends[0], ends[1]
    geom_capsule_endpoints(geom_xpos, geom_xmat, cap, capsules[0], A, B)
    row = rows[j]
    o_true, o_obst, o_table, o_centers, o_radii, o_elbow = cols[0], cols[1], cols[2], cols[3], cols[4], cols[5]
    if n_s and n_c:
        for s in range(n_s):
            for r in range(3):
                row[o_centers + 3 * s + r] = centers[s, r]
            row[o_radii + s] = radii[s]
        for p in range(n_p):
            slot, body = ids[n_c + p], ids[n_c + n_p + p]
            for r in range(3):
                row[o_centers + 3 * slot + r] = xpos[body, r]
        for a in range(n_c):
            for s in range(n_s):
                c = o_centers + 3 * s
                _, delta, _, _, _ = capsule_sphere_witness(
                    A[a, 0], A[a, 1], A[a, 2], B[a, 0], B[a, 1], B[a, 2], row[c], row[c + 1], row[c + 2], 0.0, 0.0, 0.0
                )
                dist[a, s] = delta - radius[a] - radii[s]
        for a in range(n_c):
            m = dist[a, 0]
            for s in range(1, n_s):
                m = _min_into(dist[a, s], m)
            row[o_true + a] = m
        for s in range(n_s):
            m = dist[0, s]
            for a in range(1, n_c):
                m = _min_into(dist[a, s], m)
            row[o_obst + s] = m
    if has_plane and n_c:
        m = _min_into(B[0, 2], A[0, 2]) - radius[0]  # np.minimum(A, B): a NaN wins
        for a in range(1, n_c):
            m = _min_into(_min_into(B[a, 2], A[a, 2]) - radius[a], m)
        row[o_table] = m
    elbow = ids[ids.shape[0] - 1]
    for r in range(3):
        row[o_elbow + r] = xpos[elbow, r]
    for p in range(forces.shape[0]):
        row[cols[6] + p] = forces[p]
    row[cols[7]] = floor
    o = cols[8]
    for r in range(qpos.shape[0]):
        row[o + r] = qpos[r]
    o = cols[9]
    for b in range(mocap_pos.shape[0]):
        for r in range(3):
            row[o + 3 * b + r] = mocap_pos[b, r]
    o = cols[10]
    for b in range(mocap_quat.shape[0]):
        for r in range(4):
            row[o + 4 * b + r] = mocap_quat[b, r]


@njit(cache=True)
def tissue_clear(
    geom_xpos, geom_xmat, cap, half, rc, sphere_geoms, rs, prev, margin, xfrc, cap_body, body_ids, forces, links
):  # pragma: no cover - jitted
    """The tissue contact's step when no body sphere is near a robot capsule (``TissueContact.apply``'s no-hit case).

    Returns False, changing nothing, when a sphere overlaps a capsule or comes within ``margin`` [m] of one (the
    overlap is computed here with other rounding than numpy's, so only a clear gap decides), or when an overlap
    of the previous step is remembered: the caller then runs the full contact model. Otherwise it does what the
    full model does without a hit: zero the bodies' and the capsules' links' applied wrenches, the forces and
    the contact links, and forget the previous overlaps (NaN); returns True.
    """
    for i in range(sphere_geoms.shape[0]):
        for k in range(cap.shape[0]):
            if prev[i, k] == prev[i, k]:
                return False
        g = sphere_geoms[i]
        for k in range(cap.shape[0]):
            c = cap[k]
            ab2, dot = 0.0, 0.0
            for r in range(3):
                axis = geom_xmat[c, 3 * r + 2] * half[k]
                a = geom_xpos[c, r] - axis
                ab = 2.0 * axis
                ab2 += ab * ab
                dot += (geom_xpos[g, r] - a) * ab
            s = dot / ab2 if ab2 > 0.0 else 0.0
            s = min(max(s, 0.0), 1.0)
            d2 = 0.0
            for r in range(3):
                axis = geom_xmat[c, 3 * r + 2] * half[k]
                a = geom_xpos[c, r] - axis
                v = geom_xpos[g, r] - (a + s * 2.0 * axis)
                d2 += v * v
            if rs[i] + rc[k] - math.sqrt(d2) > -margin:
                return False
    for k in range(cap_body.shape[0]):
        xfrc[cap_body[k], :] = 0.0
    for i in range(body_ids.shape[0]):
        xfrc[body_ids[i], :] = 0.0
        forces[i] = 0.0
        links[i] = -1
        for k in range(cap.shape[0]):
            prev[i, k] = np.nan
    return True
