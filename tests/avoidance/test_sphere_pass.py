"""The data-parallel sphere pass (avoidance/_sphere_pass.py) against the scalar pass it replaces from MIN_SPHERES on:
the same terms to round-off, the same closest pair, dropped rows, the normal memory, and the scalar pass itself
where coordinates are too large for it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from avoidance_chain import RandomChain

from pliant.avoidance._kernels import avoidance_kernel
from pliant.avoidance._sphere_pass import MAX_COORDINATE, MIN_SPHERES
from pliant.avoidance._structures import KernelStats
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField
from pliant.geometry.obstacles import Obstacles

_SCRATCH = 10  # Workspace.sphere_scratch


class _Paths:
    """One field, two workspaces that persist across ticks: the vector pass's, and one without its scratch (so the
    kernel takes the scalar pass)."""

    def __init__(self, vel_limits: np.ndarray, **params: Any) -> None:
        self.field = AvoidanceField(AvoidanceParams(**params), vel_limits)
        self.work: dict[str, list[np.ndarray]] = {}

    def tick(self, kin: Any, ob: Obstacles) -> dict[str, tuple[KernelStats, list[np.ndarray]]]:
        caps, obs, prm, work = self.field.kernel_args(kin, ob)
        if not self.work:
            self.work = {"vector": [w.copy() for w in work], "scalar": [w.copy() for w in work]}
            self.work["scalar"][_SCRATCH] = np.zeros((work[_SCRATCH].shape[0], 0))
        out = {}
        for name, wk in self.work.items():
            stats = KernelStats(*avoidance_kernel(caps, obs, prm, tuple(wk)))
            out[name] = (stats, [a.copy() for a in wk[3:7]])  # dm_dq, dq_obs, v_obs, capsule_min
        return out


def _dense(chain: RandomChain, q: np.ndarray, n: int, rng: np.random.Generator, spread: float = 0.3) -> Obstacles:
    """n moving spheres around the arm (some in contact, most in the influence zone), a plane and a capsule."""
    caps = chain.kin(q).capsules
    pick = rng.integers(0, caps.A.shape[0], n)
    on_axis = caps.A[pick] + rng.uniform(0, 1, (n, 1)) * (caps.B[pick] - caps.A[pick])
    return Obstacles(
        sphere_centers=on_axis + rng.normal(0.0, spread, (n, 3)),
        sphere_radii=rng.uniform(0.02, 0.1, n),
        sphere_velocities=rng.normal(0.0, 0.5, (n, 3)),
        plane_points=[[0.0, 0.0, caps.A.min(axis=0)[2] - 0.15]],
        plane_normals=[[0.0, 0.0, 1.0]],
        capsule_A=[caps.B[2] + 0.3],
        capsule_B=[caps.B[2] + [0.3, 0.2, 0.1]],
        capsule_radii=[0.05],
    )


def _assert_agree(out: dict[str, tuple[KernelStats, list[np.ndarray]]]) -> None:
    (sv, av), (ss, as_) = out["vector"], out["scalar"]
    assert (sv.best_capsule, sv.best_column, sv.dropped, sv.n_valid) == (
        ss.best_capsule, ss.best_column, ss.dropped, ss.n_valid,
    )  # fmt: skip
    assert (sv.saturated, sv.contact) == (ss.saturated, ss.contact)
    for x, y in [(sv.m, ss.m), (sv.d_min, ss.d_min), (sv.dm_dt, ss.dm_dt), (sv.denominator, ss.denominator)]:
        assert x == pytest.approx(y, rel=1e-12, abs=1e-12)
    for x, y in zip(av, as_, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(y).max())))


@pytest.mark.parametrize("n", [MIN_SPHERES, 200, 1000])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_many_spheres_give_the_scalar_pass_terms_to_round_off(chain, vel_limits, n, seed):
    rng = np.random.default_rng(seed)
    for kwargs in ({}, {"velocity_aware": True, "law": "A"}):
        paths = _Paths(vel_limits, **kwargs)
        for _ in range(3):
            q = rng.uniform(-2, 2, 7)
            _assert_agree(paths.tick(chain.kin(q), _dense(chain, q, n, rng)))


def test_the_vector_pass_runs_from_min_spheres_on(chain, vel_limits):
    """Below MIN_SPHERES the field has no scratch (the scalar pass, bit for bit as before); from it on, the vector
    pass's results differ from the scalar pass's in the last bits (the sums go in another order)."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-2, 2, 7)
    below = _Paths(vel_limits).tick(chain.kin(q), _dense(chain, q, MIN_SPHERES - 1, rng))
    assert below["vector"][0] == below["scalar"][0]
    at = _Paths(vel_limits).tick(chain.kin(q), _dense(chain, q, MIN_SPHERES, rng))
    assert at["vector"][0].m != at["scalar"][0].m or not np.array_equal(at["vector"][1][0], at["scalar"][1][0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
def test_invalid_rows_are_dropped_and_counted_as_in_the_scalar_pass(chain, vel_limits, bad):
    """One kind of bad value per case: an inf must be dropped like a NaN, not sent to the scalar pass as a large
    coordinate (which would hide a NaN row that the vector pass failed to drop)."""
    rng = np.random.default_rng(4)
    q = rng.uniform(-2, 2, 7)
    good = _dense(chain, q, 100, rng)
    c, r, v = good.sphere_centers.copy(), good.sphere_radii.copy(), good.sphere_velocities.copy()
    c[1, 0], c[40, 2], r[5], v[60, 1], r[99] = bad, bad, -0.1, bad, bad
    out = _Paths(vel_limits).tick(chain.kin(q), replace(good, sphere_centers=c, sphere_radii=r, sphere_velocities=v))
    _assert_agree(out)
    assert out["vector"][0].dropped == 5 and np.isfinite(out["vector"][1][0]).all()


def test_nan_rows_are_dropped_with_a_fresh_numba_cache(tmp_path):
    """Compiled from an empty cache, the pass's row check is built inside the kernel: it must not take the kernel's
    fast-math flags, under which LLVM folds numba's isfinite to true and a NaN row went into the sums."""
    script = textwrap.dedent(
        """
        import numpy as np
        from pliant.avoidance.params import AvoidanceParams
        from pliant.avoidance.signal import AvoidanceField
        from pliant.geometry.obstacles import Obstacles
        from pliant.robot.model import RobotModel

        robot = RobotModel()
        kin = robot.update(np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1]), np.zeros(7))
        mid = 0.5 * (kin.capsules.A + kin.capsules.B)
        centres = np.vstack([np.random.default_rng(0).uniform(4, 6, (53, 3)), mid + 0.1, [[np.nan, 0.0, 0.0]]])
        ob = Obstacles(sphere_centers=centres, sphere_radii=np.full(60, 0.05))
        s = AvoidanceField(AvoidanceParams(), robot.velocity_limit).evaluate(kin, ob)
        ref = AvoidanceField(AvoidanceParams(), robot.velocity_limit).evaluate(kin, ob.sanitized()[0])
        assert s.dropped == 1 and np.isfinite(s.dm_dq).all(), (s.dropped, s.dm_dq)
        assert abs(s.m - ref.m) < 1e-12, (s.m, ref.m)
        print("ok")
        """
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    run = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


@pytest.mark.parametrize(
    ("row", "centre", "velocity"),
    [(7, [2 * MAX_COORDINATE, 0.0, 0.0], None), (7, [1e308, 1e308, 0.0], None), (0, None, [1e308, 1e308, 0.0])],
    ids=["2e6 m", "1e308 m (its coordinates' sum overflows)", "a near sphere at 1e308 m/s"],
)
def test_values_too_large_for_it_take_the_scalar_pass_bit_for_bit(chain, vel_limits, row, centre, velocity):
    rng = np.random.default_rng(5)
    q = rng.uniform(-2, 2, 7)
    ob = _dense(chain, q, 100, rng)
    centres, velocities = ob.sphere_centers.copy(), ob.sphere_velocities.copy()
    if centre is not None:
        centres[row] = centre
    if velocity is not None:
        velocities[row] = velocity
    out = _Paths(vel_limits).tick(chain.kin(q), ob.with_spheres(centres, ob.sphere_radii, velocities))
    assert out["vector"][0] == out["scalar"][0] and out["vector"][0].dropped == 0
    for x, y in zip(out["vector"][1], out["scalar"][1], strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_tie_goes_to_the_first_sphere_row_as_in_the_scalar_pass(chain, vel_limits):
    rng = np.random.default_rng(6)
    q = rng.uniform(-2, 2, 7)
    ob = _dense(chain, q, 100, rng, spread=0.6)
    out = _Paths(vel_limits).tick(chain.kin(q), ob)
    closest = out["scalar"][0].best_column
    centres, radii = ob.sphere_centers.copy(), ob.sphere_radii.copy()
    first = min(closest, 50)
    rows = [first, first + 1, first + 30]  # the closest sphere there and two copies after it
    centres[rows], radii[rows] = centres[closest], radii[closest]
    tied = _Paths(vel_limits).tick(chain.kin(q), ob.with_spheres(centres, radii, ob.sphere_velocities))
    _assert_agree(tied)
    assert tied["vector"][0].best_column == first


def _axis_cell(chain: RandomChain) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """A pose, the mid point of capsule 3's axis, a unit direction across that axis, and MIN_SPHERES + 10 spheres'
    centres outside the influence zone (so the vector pass runs)."""
    kin = chain.kin(np.array([0.3, -0.6, 0.4, 1.1, -0.2, 0.5, 0.1]))
    c = kin.capsules
    mid = 0.5 * (c.A[3] + c.B[3])
    side = np.cross(c.B[3] - c.A[3], [0.0, 0.0, 1.0])
    far = np.random.default_rng(7).uniform(4.0, 6.0, (MIN_SPHERES + 10, 3))
    return kin, mid, side / np.linalg.norm(side), far


def test_a_centre_crossing_the_axis_keeps_its_last_normal(chain, vel_limits):
    """δ -> 0 (docs/algorithm.md §6.1) among many spheres: the pair takes its normal of the tick before, as in the
    scalar pass, over several ticks on the axis."""
    kin, mid, side, far = _axis_cell(chain)
    paths = _Paths(vel_limits)
    grads = []
    for offset in (2e-3, 1e-3, 0.0, 0.0, 0.0):
        centres = np.vstack([far, mid - offset * side])
        out = paths.tick(kin, Obstacles().with_spheres(centres, np.full(len(centres), 0.02)))
        _assert_agree(out)
        grads.append(out["vector"][1][0])
    # the push keeps the direction it had before the centre reached the axis
    g0, g_on = grads[1], grads[-1]
    assert g0 @ g_on == pytest.approx(np.linalg.norm(g0) * np.linalg.norm(g_on), rel=1e-6)


def test_a_dropped_tick_keeps_the_normal_memory(chain, vel_limits):
    """A sphere nears an axis, drops out for a tick (a NaN row: a sensor dropout), then comes back on the axis: the
    push keeps the approach direction, as in the scalar pass (the parked row's normal must not replace the memory)."""
    kin, mid, side, far = _axis_cell(chain)
    paths = _Paths(vel_limits)
    for centre in (mid - 2e-3 * side, mid - 1e-3 * side, np.full(3, np.nan), mid, mid):
        centres = np.vstack([far, centre])
        out = paths.tick(kin, Obstacles().with_spheres(centres, np.full(len(centres), 0.02)))
        _assert_agree(out)
