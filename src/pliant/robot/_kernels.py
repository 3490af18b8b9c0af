"""numba kernel: forward kinematics, flange Jacobian and capsule-endpoint Jacobians of a serial chain.

The joint placements are constants read once from Pinocchio's model of the URDF; per tick the
kernel does the whole chain in one call (a Python loop over frames would cost ~20 us of glue,
measured when the kernel was written). Checked against Pinocchio and MuJoCo in the tests.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _rot(R_links, i, r, c):
    """Entry (r, c) of link i's world rotation; the identity for i = -1 (the base)."""
    if i < 0:
        return 1.0 if r == c else 0.0
    return R_links[i, r, c]


@njit(cache=True, fastmath=False)
def chain_kinematics(
    q,  # (n,)
    place_R,  # (n, 3, 3) rotation of joint i's frame in its parent's, at q_i = 0
    place_p,  # (n, 3) translation of joint i's frame in its parent's
    flange,  # (3,) flange origin in the last link frame
    cap_link,  # (C,) int64, 1-based carrying link
    cap_a,  # (C, 3) endpoints in link frames
    cap_b,  # (C, 3)
    origins,  # out (n+1, 3): joint origins, then the flange
    R_ee,  # out (3, 3)
    J,  # out (6, n)
    cap_A,  # out (C, 3)
    cap_B,  # out (C, 3)
    J_A,  # out (C, 3, n)
    J_B,  # out (C, 3, n)
    R_links,  # out (n, 3, 3) world rotation of each link frame
):
    n = q.shape[0]
    # No temporaries (an allocation costs ~25 ns): the running rotation is the last link's row of R_links (the
    # identity before the first), the running position three scalars, a joint's axis column 2 of its rotation.
    p0 = p1 = p2 = 0.0
    for i in range(n):
        # T <- T * placement_i * Rz(q_i)
        acc0 = acc1 = acc2 = 0.0
        for c in range(3):
            acc0 += _rot(R_links, i - 1, 0, c) * place_p[i, c]
        for c in range(3):
            acc1 += _rot(R_links, i - 1, 1, c) * place_p[i, c]
        for c in range(3):
            acc2 += _rot(R_links, i - 1, 2, c) * place_p[i, c]
        p0 += acc0
        p1 += acc1
        p2 += acc2
        cq = np.cos(q[i])
        sq = np.sin(q[i])
        for r in range(3):
            x = y = z = 0.0  # row r of R * place_R[i]
            for k in range(3):
                x += _rot(R_links, i - 1, r, k) * place_R[i, k, 0]
            for k in range(3):
                y += _rot(R_links, i - 1, r, k) * place_R[i, k, 1]
            for k in range(3):
                z += _rot(R_links, i - 1, r, k) * place_R[i, k, 2]
            R_links[i, r, 0] = cq * x + sq * y
            R_links[i, r, 1] = -sq * x + cq * y
            R_links[i, r, 2] = z
        origins[i, 0], origins[i, 1], origins[i, 2] = p0, p1, p2
    p_last = (p0, p1, p2)
    for r in range(3):
        acc = p_last[r]
        for c in range(3):
            acc += R_links[n - 1, r, c] * flange[c]
        origins[n, r] = acc
        for c in range(3):
            R_ee[r, c] = R_links[n - 1, r, c]
    pe = origins[n]
    for k in range(n):
        z0 = R_links[k, 0, 2]
        z1 = R_links[k, 1, 2]
        z2 = R_links[k, 2, 2]
        d0 = pe[0] - origins[k, 0]
        d1 = pe[1] - origins[k, 1]
        d2 = pe[2] - origins[k, 2]
        J[0, k] = z1 * d2 - z2 * d1
        J[1, k] = z2 * d0 - z0 * d2
        J[2, k] = z0 * d1 - z1 * d0
        J[3, k] = z0
        J[4, k] = z1
        J[5, k] = z2
    for ci in range(cap_link.shape[0]):
        li = cap_link[ci] - 1
        for r in range(3):
            accA = origins[li, r]
            accB = origins[li, r]
            for c in range(3):
                accA += R_links[li, r, c] * cap_a[ci, c]
                accB += R_links[li, r, c] * cap_b[ci, c]
            cap_A[ci, r] = accA
            cap_B[ci, r] = accB
        for k in range(n):
            if k > li:
                for r in range(3):
                    J_A[ci, r, k] = 0.0
                    J_B[ci, r, k] = 0.0
                continue
            z0 = R_links[k, 0, 2]
            z1 = R_links[k, 1, 2]
            z2 = R_links[k, 2, 2]
            for which in range(2):
                P = cap_A[ci] if which == 0 else cap_B[ci]
                d0 = P[0] - origins[k, 0]
                d1 = P[1] - origins[k, 1]
                d2 = P[2] - origins[k, 2]
                out = J_A if which == 0 else J_B
                out[ci, 0, k] = z1 * d2 - z2 * d1
                out[ci, 1, k] = z2 * d0 - z0 * d2
                out[ci, 2, k] = z0 * d1 - z1 * d0


@njit(cache=True)
def rotation_to_quaternion(R, out):
    """Rotation matrix -> unit quaternion [w, x, y, z] with w >= 0 (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        w = 0.25 * s
        x = (R[2, 1] - R[1, 2]) / s
        y = (R[0, 2] - R[2, 0]) / s
        z = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w = (R[2, 1] - R[1, 2]) / s
        x = 0.25 * s
        y = (R[0, 1] + R[1, 0]) / s
        z = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w = (R[0, 2] - R[2, 0]) / s
        x = (R[0, 1] + R[1, 0]) / s
        y = 0.25 * s
        z = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w = (R[1, 0] - R[0, 1]) / s
        x = (R[0, 2] + R[2, 0]) / s
        y = (R[1, 2] + R[2, 1]) / s
        z = 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    nrm = np.sqrt(w * w + x * x + y * y + z * z)
    out[0] = w / nrm
    out[1] = x / nrm
    out[2] = y / nrm
    out[3] = z / nrm


@njit(cache=True)
def all_finite(q, dq):
    """True when every entry of q and dq is finite (one pass, no temporaries)."""
    for k in range(q.shape[0]):
        if not (np.isfinite(q[k]) and np.isfinite(dq[k])):
            return False
    return True
