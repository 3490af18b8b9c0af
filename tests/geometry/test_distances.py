"""Batched capsule distances vs MuJoCo's mj_geomDistance, vectorised brute force, and the degenerate cases."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.errors import NonFiniteError, ShapeError
from pliant.geometry.distances import capsule_capsule, capsule_plane, capsule_sphere

N_PAIRS = 1000

_XML = """<mujoco><worldbody>
<geom type="capsule" size="0.1 0.2" contype="0" conaffinity="0"/>
<geom type="capsule" size="0.1 0.2" contype="0" conaffinity="0"/>
<geom type="sphere" size="0.1" contype="0" conaffinity="0"/>
<geom type="plane" size="0 0 1" contype="0" conaffinity="0"/>
</worldbody></mujoco>"""


class _Mj:
    """Capsule, capsule, sphere and plane geoms whose poses/sizes we overwrite in MjData/MjModel."""

    def __init__(self) -> None:
        self.m = mujoco.MjModel.from_xml_string(_XML)
        self.d = mujoco.MjData(self.m)
        mujoco.mj_forward(self.m, self.d)
        self.fromto = np.zeros(6)

    def capsule(self, g: int, a: np.ndarray, b: np.ndarray, r: float) -> None:
        ax = b - a
        length = np.linalg.norm(ax)
        z = ax / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        self.d.geom_xpos[g] = 0.5 * (a + b)
        self.d.geom_xmat[g] = np.column_stack([x, np.cross(z, x), z]).ravel()
        self.m.geom_size[g, :2] = [r, 0.5 * length]
        self.m.geom_rbound[g] = r + 0.5 * length

    def sphere(self, c: np.ndarray, r: float) -> None:
        self.d.geom_xpos[2] = c
        self.m.geom_size[2, 0] = r
        self.m.geom_rbound[2] = r

    def plane(self, p0: np.ndarray, n: np.ndarray) -> None:
        x = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        self.d.geom_xpos[3] = p0
        self.d.geom_xmat[3] = np.column_stack([x, np.cross(n, x), n]).ravel()

    def distance(self, g1: int, g2: int) -> tuple[float, np.ndarray]:
        dist = mujoco.mj_geomDistance(self.m, self.d, g1, g2, 10.0, self.fromto)
        return dist, self.fromto.copy()


def _random_capsules(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = rng.uniform(-0.4, 0.4, (n, 3))
    b = a + rng.normal(0.0, 0.25, (n, 3)) + 0.02 * rng.choice([-1, 1], (n, 3))
    return a, b, rng.uniform(0.03, 0.15, n)


def _seg(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points a + t (b - a) for a (n, 3), t (n, K) -> (n, K, 3)."""
    return a[:, None, :] + t[..., None] * (b - a)[:, None, :]


def _diag(pd, name: str) -> np.ndarray:  # the i-th capsule against the i-th obstacle
    arr = getattr(pd, name)
    idx = np.arange(arr.shape[0])
    return arr[idx, idx]


# --------------------------------------------------------------------------------------- sphere
def test_capsule_sphere_matches_mujoco_and_brute_force() -> None:
    rng = np.random.default_rng(1)
    a, b, r = _random_capsules(rng, N_PAIRS)
    c = a + rng.uniform(-0.3, 1.3, (N_PAIRS, 1)) * (b - a) + rng.normal(0.0, 0.2, (N_PAIRS, 3))
    ro = rng.uniform(0.02, 0.2, N_PAIRS)
    pd = capsule_sphere(a, b, r, c, ro)
    d, pa, pb, t = _diag(pd, "distance"), _diag(pd, "point_capsule"), _diag(pd, "point_obstacle"), _diag(pd, "t")
    assert 0.05 * N_PAIRS < np.sum(d < 0) < 0.95 * N_PAIRS  # both separated and penetrating pairs

    # Brute force: 4001 samples of the axis, then 4001 around the best sample.
    length = np.linalg.norm(b - a, axis=1)
    ts = np.linspace(0.0, 1.0, 4001)[None, :].repeat(N_PAIRS, 0)
    for _ in range(2):
        dist = np.linalg.norm(_seg(a, b, ts) - c[:, None, :], axis=2) - (r + ro)[:, None]
        best = np.argmin(dist, axis=1)
        step = ts[:, 1] - ts[:, 0]
        t0 = ts[np.arange(N_PAIRS), best]
        d_bf = dist[np.arange(N_PAIRS), best]
        ts = np.clip(t0[:, None] + np.linspace(-1, 1, 4001)[None, :] * step[:, None], 0.0, 1.0)
    assert np.all(d <= d_bf + 1e-12)  # the minimum is below every sample
    assert np.max(d_bf - d) < 1e-9 + 1e-6 * np.max(length)
    # The witness attains it: distance recomputed at t, and both surface points |d| apart.
    p_axis = a + t[:, None] * (b - a)
    np.testing.assert_allclose(np.linalg.norm(p_axis - c, axis=1) - r - ro, d, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pa - pb, axis=1), np.abs(d), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pb - c, axis=1), ro, atol=1e-12)

    mj = _Mj()
    for k in range(N_PAIRS):
        mj.capsule(0, a[k], b[k], r[k])
        mj.sphere(c[k], ro[k])
        dist_mj, ft = mj.distance(0, 2)
        assert abs(dist_mj - d[k]) < 1e-9, k
        if d[k] > 1e-6:
            np.testing.assert_allclose(ft[:3], pa[k], atol=1e-9)
            np.testing.assert_allclose(ft[3:], pb[k], atol=1e-9)


# ---------------------------------------------------------------------------------------- plane
def test_capsule_plane_matches_mujoco_and_brute_force() -> None:
    rng = np.random.default_rng(2)
    a, b, r = _random_capsules(rng, N_PAIRS)
    n = rng.normal(size=(N_PAIRS, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    p0 = rng.uniform(-0.4, 0.4, (N_PAIRS, 3))
    pd = capsule_plane(a, b, r, p0, n * rng.uniform(0.5, 2.0, (N_PAIRS, 1)))  # normals get normalised
    d, pa, pb = _diag(pd, "distance"), _diag(pd, "point_capsule"), _diag(pd, "point_obstacle")
    assert 0.05 * N_PAIRS < np.sum(d < 0) < 0.95 * N_PAIRS

    ts = np.linspace(0.0, 1.0, 2001)[None, :].repeat(N_PAIRS, 0)
    height = np.einsum("nkj,nj->nk", _seg(a, b, ts) - p0[:, None, :], n) - r[:, None]
    np.testing.assert_allclose(d, height.min(axis=1), atol=1e-12)  # linear: the min is at a sample (an end)
    np.testing.assert_allclose(np.einsum("nj,nj->n", pb - p0, n), 0.0, atol=1e-12)  # on the plane
    np.testing.assert_allclose(np.einsum("nj,nj->n", pa - pb, n), d, atol=1e-12)

    mj = _Mj()
    for k in range(N_PAIRS):
        mj.capsule(0, a[k], b[k], r[k])
        mj.plane(p0[k], n[k])
        dist_mj, ft = mj.distance(3, 0)
        assert abs(dist_mj - d[k]) < 1e-9, k
        if d[k] > 1e-6:
            np.testing.assert_allclose(ft[3:], pa[k], atol=1e-9)
            np.testing.assert_allclose(ft[:3], pb[k], atol=1e-9)


# -------------------------------------------------------------------------------------- capsule
def test_capsule_capsule_matches_mujoco_and_brute_force() -> None:
    rng = np.random.default_rng(3)
    a1, b1, r1 = _random_capsules(rng, N_PAIRS)
    a2, b2, r2 = _random_capsules(rng, N_PAIRS)
    pd = capsule_capsule(a1, b1, r1, a2, b2, r2)
    d, pa, pb = _diag(pd, "distance"), _diag(pd, "point_capsule"), _diag(pd, "point_obstacle")
    s, t = _diag(pd, "t"), _diag(pd, "s")
    assert 0.05 * N_PAIRS < np.sum(d < 0) < 0.95 * N_PAIRS

    # Brute force on a 201 x 201 grid of (s, t); the distance of the axes is 1-Lipschitz in each point.
    g = np.linspace(0.0, 1.0, 201)
    best = np.full(N_PAIRS, np.inf)
    for lo in range(0, N_PAIRS, 100):
        sl = slice(lo, lo + 100)
        p1 = _seg(a1[sl], b1[sl], np.broadcast_to(g, (100, 201)))
        p2 = _seg(a2[sl], b2[sl], np.broadcast_to(g, (100, 201)))
        dist = np.linalg.norm(p1[:, :, None, :] - p2[:, None, :, :], axis=3)
        best[sl] = dist.reshape(100, -1).min(axis=1) - r1[sl] - r2[sl]
    lip = 0.5 * (np.linalg.norm(b1 - a1, axis=1) + np.linalg.norm(b2 - a2, axis=1)) * (g[1] - g[0])
    assert np.all(d <= best + 1e-12)
    assert np.all(best - d <= lip + 1e-12)
    p1 = a1 + s[:, None] * (b1 - a1)
    p2 = a2 + t[:, None] * (b2 - a2)
    np.testing.assert_allclose(np.linalg.norm(p1 - p2, axis=1) - r1 - r2, d, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pa - pb, axis=1), np.abs(d), atol=1e-12)

    mj = _Mj()
    for k in range(N_PAIRS):
        mj.capsule(0, a1[k], b1[k], r1[k])
        mj.capsule(1, a2[k], b2[k], r2[k])
        dist_mj, ft = mj.distance(0, 1)
        assert abs(dist_mj - d[k]) < 1e-9, k
        if d[k] > 1e-6:
            np.testing.assert_allclose(ft[:3], pa[k], atol=1e-8)
            np.testing.assert_allclose(ft[3:], pb[k], atol=1e-8)


def test_batched_shapes_are_all_pairs() -> None:
    rng = np.random.default_rng(4)
    a, b, r = _random_capsules(rng, 6)
    c = rng.uniform(-0.5, 0.5, (5, 3))
    ro = rng.uniform(0.02, 0.2, 5)
    pd = capsule_sphere(a, b, r, c, ro)
    assert pd.distance.shape == (6, 5) and pd.normal.shape == (6, 5, 3)
    one = capsule_sphere(a[3:4], b[3:4], r[3:4], c[2:3], ro[2:3])
    assert one.distance[0, 0] == pd.distance[3, 2]
    cc = capsule_capsule(a, b, r, a[:2], b[:2], r[:2])
    assert cc.distance.shape == (6, 2)
    np.testing.assert_allclose(cc.distance[0, 0], -2 * r[0])  # a capsule against itself
    empty = capsule_sphere(a, b, r, np.zeros((0, 3)), np.zeros(0))
    assert empty.distance.shape == (6, 0)


# ------------------------------------------------------------------------------ degenerate cases
def test_centre_on_axis_gives_unit_normal_perpendicular_or_previous() -> None:
    a, b = np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0]])
    pd = capsule_sphere(a, b, [0.1], [[0.0, 0.0, 0.4]], [0.05])
    n = pd.normal[0, 0]
    assert pd.distance[0, 0] == pytest.approx(-0.15)
    assert np.linalg.norm(n) == pytest.approx(1.0) and abs(n[2]) < 1e-12
    prev = np.array([[[0.6, 0.8, 0.0]]])
    np.testing.assert_allclose(capsule_sphere(a, b, [0.1], [[0.0, 0.0, 0.4]], [0.05], prev).normal[0, 0], prev[0, 0])
    # A far-from-axis centre ignores the previous normal.
    far = capsule_sphere(a, b, [0.1], [[1.0, 0.0, 0.4]], [0.05], prev)
    np.testing.assert_allclose(far.normal[0, 0], [-1.0, 0.0, 0.0])


def test_zero_length_capsule_is_a_sphere() -> None:
    p = np.array([[0.1, 0.2, 0.3]])
    cs = capsule_sphere(p, p, [0.1], [[0.5, 0.2, 0.3]], [0.1])
    assert cs.distance[0, 0] == pytest.approx(0.2) and cs.t[0, 0] == 0.0
    cc = capsule_capsule(p, p, [0.1], [[0.1, 0.2, 1.0]], [[0.1, 0.2, 0.6]], [0.1])
    assert cc.distance[0, 0] == pytest.approx(0.1)
    pp = capsule_capsule(p, p, [0.1], p + 0.3, p + 0.3, [0.1])
    assert pp.distance[0, 0] == pytest.approx(np.sqrt(3) * 0.3 - 0.2)
    same = capsule_capsule(p, p, [0.1], p, p, [0.1])  # coincident points: finite, unit normal
    assert same.distance[0, 0] == pytest.approx(-0.2)
    assert np.linalg.norm(same.normal[0, 0]) == pytest.approx(1.0)
    sph = capsule_sphere(p, p, [0.1], p, [0.1])
    assert np.all(np.isfinite(sph.normal)) and np.linalg.norm(sph.normal[0, 0]) == pytest.approx(1.0)


@pytest.mark.parametrize("eps", [0.0, 1e-8])
def test_parallel_segments_use_midpoint_of_overlap(eps: float) -> None:
    a1, b1 = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    a2, b2 = np.array([[0.4, 0.5, 0.0]]), np.array([[1.6, 0.5 + eps, 0.0]])  # overlap x in [0.4, 1]
    pd = capsule_capsule(a1, b1, [0.1], a2, b2, [0.1])
    assert pd.distance[0, 0] == pytest.approx(0.3, abs=1e-7)
    assert pd.t[0, 0] == pytest.approx(0.7, abs=1e-6)
    np.testing.assert_allclose(pd.normal[0, 0], [0.0, -1.0, 0.0], atol=1e-7)
    anti = capsule_capsule(a1, b1, [0.1], b2, a2, [0.1])  # anti-parallel: same answer
    assert anti.t[0, 0] == pytest.approx(0.7, abs=1e-6)
    apart = capsule_capsule(a1, b1, [0.1], a2 + np.array([1.0, 0, 0]), b2 + np.array([1.0, 0, 0]), [0.1])  # no overlap
    assert apart.t[0, 0] == 1.0 and apart.s[0, 0] == 0.0
    assert apart.distance[0, 0] == pytest.approx(np.hypot(0.4, 0.5) - 0.2, abs=1e-7)


def test_intersecting_axes_give_common_perpendicular() -> None:
    pd = capsule_capsule([[-1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], [0.1], [[0.0, -1.0, 0.0]], [[0.0, 1.0, 0.0]], [0.1])
    assert pd.distance[0, 0] == pytest.approx(-0.2)
    assert abs(abs(pd.normal[0, 0, 2]) - 1.0) < 1e-12


def test_contact_is_zero_and_plane_parallel_segment_uses_midpoint() -> None:
    pd = capsule_sphere([[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], [0.1], [[0.5, 0.3, 0.0]], [0.2])
    assert pd.distance[0, 0] == pytest.approx(0.0, abs=1e-15)
    pl = capsule_plane([[0.0, 0.0, 0.5]], [[1.0, 0.0, 0.5]], [0.1], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
    assert pl.distance[0, 0] == pytest.approx(0.4) and pl.t[0, 0] == 0.5
    np.testing.assert_allclose(pl.point_obstacle[0, 0], [0.5, 0.0, 0.0])


def test_invalid_inputs_raise() -> None:
    with pytest.raises(ShapeError):
        capsule_sphere(np.zeros((2, 3)), np.zeros((3, 3)), [0.1, 0.1], np.zeros((1, 3)), [0.1])
    with pytest.raises(NonFiniteError):
        capsule_sphere(np.zeros((1, 3)), np.ones((1, 3)), [0.1], [[np.nan, 0, 0]], [0.1])
    with pytest.raises(ShapeError, match="non-zero"):
        capsule_plane(np.zeros((1, 3)), np.ones((1, 3)), [0.1], np.zeros((1, 3)), np.zeros((1, 3)))
