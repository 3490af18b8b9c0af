"""Scripted motions: exact velocities (vs central differences), turning points, waypoints, conveyor, park."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pliant.errors import ConfigError, PliantError
from pliant.perception.motion import Conveyor, Park, Sinusoid, Static, Waypoints

H = 1e-6


def fd_velocity(motion, t):
    return (motion.position(t + H) - motion.position(t - H)) / (2.0 * H)


def motions():
    sin = Sinusoid(a=[0.5, 0.1, 0.2], b=[0.6, -0.3, 0.9], frequency=0.7, phase=0.3)
    way = Waypoints(times=[0.0, 1.0, 2.5, 4.0], points=[[0, 0, 0], [1, 0, 0.5], [1, 1, 0.5], [0.2, 0.4, 1.0]])
    return {
        "static": Static([0.1, 0.2, 0.3]),
        "sinusoid": sin,
        "waypoints": way,
        "conveyor": Conveyor(start=[0, 0, 1], belt_velocity=[0.3, -0.2, 0.0], t_start=1.0, t_stop=3.0),
        "park_smooth": Park(sin, after=2.0, to=[5.0, 5.0, 5.0], duration=0.8),
        "park_waypoints": way.parked(after=3.0, to=[0.0, 9.0, 0.0], duration=0.5),
    }


# Times away from the kinks of Conveyor (1, 3 s); min-jerk joins are C2, so FD is fine across them.
TIMES = np.array([-0.5, 0.0, 0.37, 0.99, 1.2, 1.77, 2.0, 2.5, 2.61, 2.9, 3.3, 4.0, 6.0])


@pytest.mark.parametrize("name", list(motions()))
def test_velocity_equals_central_difference(name):
    m = motions()[name]
    for t in TIMES:
        assert np.abs(m.velocity(t) - fd_velocity(m, t)).max() < 1e-6, (name, t)


@pytest.mark.parametrize("name", list(motions()))
def test_vectorised_equals_scalar(name):
    m = motions()[name]
    p, v = m.state(TIMES)
    assert p.shape == (TIMES.size, 3) and v.shape == (TIMES.size, 3)
    for i, t in enumerate(TIMES):
        assert np.abs(p[i] - m.position(t)).max() < 1e-13 and np.abs(v[i] - m.velocity(t)).max() < 1e-12


@settings(max_examples=100, deadline=None, derandomize=True)
@given(
    t=st.floats(-5, 20),
    f=st.floats(0.01, 3.0),
    phase=st.floats(-math.pi, math.pi),
)
def test_sinusoid_velocity_property(t, f, phase):
    m = Sinusoid(a=[0.0, 0.0, 0.0], b=[0.3, -0.1, 0.5], frequency=f, phase=phase)
    assert np.abs(m.velocity(t) - fd_velocity(m, t)).max() < 1e-6


def test_sinusoid_passes_through_a_and_b():
    a, b, f = np.array([0.5, 0.1, 0.2]), np.array([0.6, -0.3, 0.9]), 0.25
    m = Sinusoid(a=a, b=b, frequency=f)
    for k in range(4):
        assert np.abs(m.position(k / f) - a).max() < 1e-12
        assert np.abs(m.position((k + 0.5) / f) - b).max() < 1e-12
    # The velocity is zero at the turning points and the motion stays on the segment a-b.
    assert np.abs(m.velocity(0.5 / f)).max() < 1e-12
    p = m.position(np.linspace(0, 10, 501))
    s = (p - a) @ (b - a) / np.dot(b - a, b - a)
    assert np.abs(p - (a + s[:, None] * (b - a))).max() < 1e-12
    assert s.min() >= -1e-12 and s.max() <= 1 + 1e-12


def test_sinusoid_centered_is_the_feasibility_form():
    # S1's sphere 1 (docs/algorithm.md §8.2): c(t) = P - a u cos(2 pi f t), a = 0.5 m, u = -z, f = 1/(4*3.3) Hz.
    P, a, u, f = np.array([0.585, 0.091, 0.448]), 0.5, np.array([0.0, 0.0, -1.0]), 1.0 / (4 * 3.3)
    m = Sinusoid.centered(P, a, u, f)
    for t in (0.0, 1.3, 3.3, 5.0):
        assert np.abs(m.position(t) - (P - a * u * math.cos(2 * math.pi * f * t))).max() < 1e-12
    # Reaches P (the nominal flange point) at t_c = 3.3 s with peak speed 2 pi f a = 0.238 m/s.
    assert np.abs(m.position(3.3) - P).max() < 1e-12
    assert np.linalg.norm(m.velocity(3.3)) == pytest.approx(2 * math.pi * f * a, rel=1e-12)


def test_waypoints_hit_each_point_at_its_time_and_hold():
    times = np.array([0.5, 1.0, 2.5, 4.0])
    pts = np.array([[0, 0, 0], [1, 0, 0.5], [1, 1, 0.5], [0.2, 0.4, 1.0]], dtype=float)
    m = Waypoints(times, pts)
    for t, p in zip(times, pts, strict=True):
        assert np.abs(m.position(t) - p).max() < 1e-12
        assert np.abs(m.velocity(t)).max() < 1e-12
    assert np.abs(m.position(-3.0) - pts[0]).max() == 0.0
    assert np.abs(m.position(100.0) - pts[-1]).max() < 1e-15
    # Min-jerk peak speed is 1.875 x the mean speed of the segment, at its middle.
    v_mid = np.linalg.norm(m.velocity(1.75))
    assert v_mid == pytest.approx(1.875 * 1.0 / 1.5, rel=1e-12)


def test_conveyor_speed_is_exact_and_holds_outside_its_window():
    v = np.array([0.3, -0.2, 0.05])
    m = Conveyor(start=[0, 0, 1], belt_velocity=v, t_start=1.0, t_stop=3.0)
    ts = np.linspace(1.0, 2.999, 50)
    assert np.abs(m.velocity(ts) - v).max() == 0.0
    assert np.abs(m.position(2.0) - (np.array([0, 0, 1]) + v)).max() < 1e-15
    assert np.abs(m.position(0.0) - [0, 0, 1]).max() == 0.0
    assert np.abs(m.position(10.0) - (np.array([0, 0, 1]) + 2.0 * v)).max() < 1e-15
    assert np.abs(m.velocity(10.0)).max() == 0.0
    endless = Conveyor(start=[0, 0, 0], belt_velocity=v)
    assert np.abs(endless.position(100.0) - 100.0 * v).max() < 1e-12


def test_park_jump_and_smooth_exit():
    base = Sinusoid(a=[0, 0, 0], b=[1, 0, 0], frequency=0.5)
    far = np.array([10.0, 10.0, 10.0])
    jump = Park(base, after=7.0, to=far)
    assert np.array_equal(jump.position(6.99), base.position(6.99))
    assert np.array_equal(jump.position(7.0), far) and np.array_equal(jump.velocity(8.0), np.zeros(3))
    smooth = base.parked(after=7.0, to=far, duration=1.0)
    assert np.array_equal(smooth.position(6.5), base.position(6.5))
    assert np.abs(smooth.position(8.0) - far).max() < 1e-12
    # Continuous at both ends of the exit (position and velocity).
    for t in (7.0, 8.0):
        assert np.abs(smooth.position(t + 1e-7) - smooth.position(t - 1e-7)).max() < 1e-6
        assert np.abs(smooth.velocity(t + 1e-7) - smooth.velocity(t - 1e-7)).max() < 1e-5


@pytest.mark.parametrize(
    "make",
    [
        lambda: Waypoints(times=[0.0, 2.0, 1.0], points=np.zeros((3, 3))),
        lambda: Waypoints(times=[0.0, 0.0], points=np.zeros((2, 3))),
        lambda: Waypoints(times=[0.0], points=np.zeros((1, 3))),
        lambda: Sinusoid(a=[0, 0, 0], b=[1, 0, 0], frequency=0.0),
        lambda: Sinusoid(a=[0, 0, 0], b=[1, 0, 0], frequency=-1.0),
        lambda: Sinusoid.centered([0, 0, 0], 0.5, [0, 0, 0], 1.0),
        lambda: Sinusoid.centered([0, 0, 0], -0.5, [0, 0, 1], 1.0),
        lambda: Conveyor(start=[0, 0, 0], belt_velocity=[1, 0, 0], t_start=2.0, t_stop=1.0),
        lambda: Park(Static([0, 0, 0]), after=1.0, to=[1, 1, 1], duration=-1.0),
        lambda: Park("not a motion", after=1.0, to=[1, 1, 1]),  # type: ignore[arg-type]
    ],
)
def test_bad_parameters_raise_config_error(make):
    with pytest.raises(ConfigError, match="expected"):
        make()


def test_bad_shapes_raise_pliant_errors():
    with pytest.raises(PliantError):
        Static([0.0, 1.0])
    with pytest.raises(PliantError):
        Waypoints(times=[0.0, 1.0], points=np.zeros((3, 3)))
    with pytest.raises(ConfigError):
        Static([0, 0, 0]).position(np.zeros((2, 2)))
