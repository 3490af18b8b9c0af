"""Capsule–oriented box distances vs MuJoCo's mj_geomDistance and a brute-force search, and degenerate cases."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.errors import NonFiniteError, ShapeError
from pliant.geometry.box import capsule_box, segment_box_witness
from pliant.geometry.quaternion import quat_exp, quat_to_rotmat

N_PAIRS = 1000

_XML = """<mujoco><worldbody>
<geom type="capsule" size="0.1 0.2" contype="0" conaffinity="0"/>
<geom type="box" size="0.1 0.2 0.3" contype="0" conaffinity="0"/>
</worldbody></mujoco>"""


def _random_pairs(rng: np.random.Generator, n: int):
    a = rng.uniform(-0.5, 0.5, (n, 3))
    b = a + rng.normal(0.0, 0.25, (n, 3)) + 0.02 * rng.choice([-1, 1], (n, 3))
    r = rng.uniform(0.02, 0.12, n)
    centers = rng.uniform(-0.2, 0.2, (n, 3))
    rot = quat_to_rotmat(quat_exp(rng.normal(0.0, 1.0, (n, 3))))
    half = rng.uniform(0.02, 0.3, (n, 3))
    return a, b, r, centers, rot, half


def _box_sdf(p: np.ndarray, c: np.ndarray, R: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Exact signed distance of points p (n, K, 3) to boxes (n,) by numpy."""
    local = np.einsum("nij,nki->nkj", R, p - c[:, None, :])  # R^T (p - c)
    q = np.abs(local) - h[:, None, :]
    return np.linalg.norm(np.maximum(q, 0.0), axis=2) + np.minimum(q.max(axis=2), 0.0)


def _diag(arr: np.ndarray) -> np.ndarray:
    idx = np.arange(arr.shape[0])
    return arr[idx, idx]


@pytest.fixture(scope="module")
def pairs():
    rng = np.random.default_rng(7)
    a, b, r, c, R, h = _random_pairs(rng, N_PAIRS)
    pd = capsule_box(a, b, r, c, R, h)
    return (a, b, r, c, R, h), {
        k: _diag(getattr(pd, k)) for k in ("distance", "point_capsule", "point_obstacle", "normal", "t")
    }


def test_capsule_box_matches_brute_force(pairs) -> None:
    (a, b, r, c, R, h), out = pairs
    d = out["distance"]
    assert 0.05 * N_PAIRS < np.sum(d < 0) < 0.95 * N_PAIRS  # separated and penetrating pairs
    # Brute force: 4001 axis samples with the exact box sdf, then 4001 around the best.
    n = N_PAIRS
    ts = np.linspace(0.0, 1.0, 4001)[None, :].repeat(n, 0)
    for _ in range(2):
        p = a[:, None, :] + ts[..., None] * (b - a)[:, None, :]
        dist = _box_sdf(p, c, R, h) - r[:, None]
        best = np.argmin(dist, axis=1)
        step = ts[:, 1] - ts[:, 0]
        t0 = ts[np.arange(n), best]
        d_bf = dist[np.arange(n), best]
        ts = np.clip(t0[:, None] + np.linspace(-1, 1, 4001)[None, :] * step[:, None], 0.0, 1.0)
    assert np.all(d <= d_bf + 1e-12)  # below every sample
    length = np.linalg.norm(b - a, axis=1)
    assert np.all(d_bf - d < 1e-9 + 1e-6 * length)  # the samples' own resolution at a kinked minimum


def test_capsule_box_witnesses_attain_the_distance(pairs) -> None:
    (a, b, r, c, R, h), out = pairs
    d, pa, pb, nrm, t = out["distance"], out["point_capsule"], out["point_obstacle"], out["normal"], out["t"]
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-12)
    on_surface = _box_sdf(pb[:, None, :], c, R, h)[:, 0]
    np.testing.assert_allclose(on_surface, 0.0, atol=1e-12)
    axis = a + t[:, None] * (b - a)
    np.testing.assert_allclose(pa, axis - r[:, None] * nrm, atol=1e-12)
    # the capsule witness is d along the normal from the box witness (signed)
    np.testing.assert_allclose(np.einsum("nj,nj->n", pa - pb, nrm), d, atol=1e-9)
    outside = d + r > 1e-9
    np.testing.assert_allclose(np.linalg.norm(axis - pb, axis=1)[outside], (d + r)[outside], atol=1e-12)


def test_capsule_box_matches_mujoco(pairs) -> None:
    (a, b, r, c, R, h), out = pairs
    d, pa, pb = out["distance"], out["point_capsule"], out["point_obstacle"]
    m = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    fromto = np.zeros(6)
    checked = 0
    for k in range(N_PAIRS):
        axis = b[k] - a[k]
        length = np.linalg.norm(axis)
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        data.geom_xpos[0] = 0.5 * (a[k] + b[k])
        data.geom_xmat[0] = np.column_stack([x, np.cross(z, x), z]).ravel()
        m.geom_size[0, :2] = [r[k], 0.5 * length]
        m.geom_rbound[0] = r[k] + 0.5 * length
        data.geom_xpos[1] = c[k]
        data.geom_xmat[1] = R[k].ravel()
        m.geom_size[1] = h[k]
        m.geom_rbound[1] = np.linalg.norm(h[k])
        if d[k] <= 1e-4:
            continue  # MuJoCo's penetration depth is defined differently (deepest contact, not along the axis)
        dist_mj = mujoco.mj_geomDistance(m, data, 0, 1, 10.0, fromto)
        assert abs(dist_mj - d[k]) < 1e-9, (k, dist_mj, d[k])  # measured: 1.2e-15
        if d[k] > 1e-3:  # MuJoCo's fromto: capsule point first, then box point
            np.testing.assert_allclose(fromto[:3], pa[k], atol=1e-7)  # measured: 6.5e-9
            np.testing.assert_allclose(fromto[3:], pb[k], atol=1e-7)
        checked += 1
    assert checked > 0.3 * N_PAIRS


def test_degenerate_cases_are_finite_and_exact() -> None:
    eye = np.eye(3)[None]
    h = np.array([[0.1, 0.2, 0.3]])
    # a segment parallel to the top face, 0.05 m above it: a flat minimum
    pd = capsule_box([[-0.5, 0.0, 0.35]], [[0.5, 0.0, 0.35]], [0.01], [[0.0, 0.0, 0.0]], eye, h)
    assert pd.distance[0, 0] == pytest.approx(0.04, abs=1e-12)
    np.testing.assert_allclose(pd.normal[0, 0], [0.0, 0.0, 1.0], atol=1e-12)
    # a zero-length segment (a sphere) beside a corner
    pd = capsule_box([[0.2, 0.3, 0.4]], [[0.2, 0.3, 0.4]], [0.05], [[0.0, 0.0, 0.0]], eye, h)
    assert pd.distance[0, 0] == pytest.approx(np.sqrt(3 * 0.1**2) - 0.05, abs=1e-12)
    # an axis through the centre: the deepest point is the centre, depth = the smallest half extent
    pd = capsule_box([[0.0, 0.0, -1.0]], [[0.0, 0.0, 1.0]], [0.02], [[0.0, 0.0, 0.0]], eye, h)
    assert pd.distance[0, 0] == pytest.approx(-0.1 - 0.02, abs=1e-12)
    assert np.all(np.isfinite(pd.normal)) and abs(np.linalg.norm(pd.normal[0, 0]) - 1.0) < 1e-12
    # touching: distance 0
    pd = capsule_box([[0.15, -1.0, 0.0]], [[0.15, 1.0, 0.0]], [0.05], [[0.0, 0.0, 0.0]], eye, h)
    assert pd.distance[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_capsule_box_bad_input_raises() -> None:
    eye = np.eye(3)[None]
    ok = dict(
        A=[[0.0, 0, 1]],
        B=[[0.0, 0, 2]],
        radius=[0.1],
        centers=[[0.0, 0, 0]],
        rotations=eye,
        half_extents=[[0.1, 0.1, 0.1]],
    )
    capsule_box(**ok)
    with pytest.raises(ShapeError, match="rotations"):
        capsule_box(**{**ok, "rotations": 2 * eye})
    with pytest.raises(ShapeError, match="rotations"):
        capsule_box(**{**ok, "rotations": np.diag([1.0, 1.0, -1.0])[None]})
    with pytest.raises(ShapeError, match="half_extents"):
        capsule_box(**{**ok, "half_extents": [[0.1, -0.1, 0.1]]})
    with pytest.raises(ShapeError):
        capsule_box(**{**ok, "half_extents": [[0.1, 0.1]]})
    with pytest.raises(NonFiniteError):
        capsule_box(**{**ok, "centers": [[np.nan, 0.0, 0.0]]})


def _exact(a: np.ndarray, b: np.ndarray, c: np.ndarray, R: np.ndarray, h: np.ndarray) -> np.ndarray:
    """segment_box_witness on each pair (box frame in, world normal out): (n, 5) of t, sdf, normal."""
    out = np.zeros((a.shape[0], 5))
    for k in range(a.shape[0]):
        loc_a, loc_u = R[k].T @ (a[k] - c[k]), R[k].T @ (b[k] - a[k])
        t, f, nx, ny, nz = segment_box_witness(*loc_a, *loc_u, *h[k])
        out[k] = [t, f, *(R[k] @ np.array([nx, ny, nz]))]
    return out


def test_exact_segment_box_witness_matches_golden_section_and_mujoco(pairs) -> None:
    """The kernel's exact axis minimum equals capsule_box (itself checked against MuJoCo and brute force)."""
    (a, b, r, c, R, h), out = pairs
    ex = _exact(a, b, c, R, h)
    np.testing.assert_allclose(ex[:, 1] - r, out["distance"], rtol=0, atol=1e-14)
    # the distance of the axis point at its t is the distance itself (the witness attains it)
    p = a + ex[:, :1] * (b - a)
    np.testing.assert_allclose(_box_sdf(p[:, None, :], c, R, h)[:, 0], ex[:, 1], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(ex[:, 2:], axis=1), 1.0, atol=1e-12)
    outside = out["distance"] + r > 1e-9
    np.testing.assert_allclose(ex[outside, 2:], out["normal"][outside], atol=1e-6)  # smooth: one normal
    # inside, at a crossing of two faces' depths the normal is either face's (a kink); it still is a face normal
    inside = ~outside
    local = np.einsum("nji,nj->ni", R[inside], ex[inside, 2:])
    np.testing.assert_allclose(np.sort(np.abs(local), axis=1), np.tile([0.0, 0.0, 1.0], (inside.sum(), 1)), atol=1e-12)


def test_exact_segment_box_witness_degenerate_cases() -> None:
    h = (0.1, 0.2, 0.3)
    # parallel to the top face, 0.05 m above: a flat minimum, normal +z
    t, f, *n = segment_box_witness(-0.5, 0.0, 0.35, 1.0, 0.0, 0.0, *h)
    assert f == pytest.approx(0.05, abs=1e-15) and n == pytest.approx([0.0, 0.0, 1.0]) and -0.4 <= t - 0.5 <= 0.4
    # a point beside a corner
    t, f, *n = segment_box_witness(0.2, 0.3, 0.4, 0.0, 0.0, 0.0, *h)
    assert f == pytest.approx(np.sqrt(3 * 0.1**2), abs=1e-15) and t == 0.0
    np.testing.assert_allclose(n, np.ones(3) / np.sqrt(3), atol=1e-15)
    # through the centre along z: depth the smallest half extent, normal ±x (the lowest axis on ties)
    t, f, *n = segment_box_witness(0.0, 0.0, -1.0, 0.0, 0.0, 2.0, *h)
    assert f == pytest.approx(-0.1, abs=1e-15) and abs(n[0]) == 1.0 and 0.2 / 2 <= t <= 1 - 0.2 / 2
    # an end inside, the other far out: the deepest point is inside
    t, f, *n = segment_box_witness(0.0, 0.0, 0.25, 0.0, 0.0, 5.0, *h)
    assert f == pytest.approx(-0.05, abs=1e-15) and t == 0.0 and n == pytest.approx([0.0, 0.0, 1.0])
    # past an edge, 0.05 m out in x: near the y-z edge sdf² = 0.05² + (0.8 - 2t)² + (0.4t - 0.1)², vertex t = 3.28/8.32
    t, f, *n = segment_box_witness(0.15, -1.0, 0.2, 0.0, 2.0, 0.4, *h)
    t_ref = 3.28 / 8.32
    assert t == pytest.approx(t_ref, abs=1e-7)  # a golden section: t to ~sqrt(eps) where f is flat
    assert f == pytest.approx(np.sqrt(0.05**2 + (0.8 - 2 * t_ref) ** 2 + (0.4 * t_ref - 0.1) ** 2), abs=1e-15)
    # touching a face: 0
    t, f, *n = segment_box_witness(0.1, -1.0, 0.0, 0.0, 2.0, 0.0, *h)
    assert f == pytest.approx(0.0, abs=1e-15)
