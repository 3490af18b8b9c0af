"""The constant-velocity Kalman filter per tracked point: latency compensation, consistency, the outlier gate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_stream import fed_ticks
from scipy.stats import chi2

from pliant.errors import ConfigError
from pliant.estimation import EstimatorParams, ObstacleEstimator
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel

DT = 1e-3
SPEED = 0.5  # [m/s]
DIRECTION = np.array([0.6, 0.8, 0.0])
START = np.array([0.4, -0.3, 0.5])


def _truth(t: float) -> Obstacles:
    return Obstacles(
        sphere_centers=[START + SPEED * DIRECTION * t], sphere_radii=[0.1], sphere_velocities=[SPEED * DIRECTION]
    )


def _track(latency: float, seed: int = 0, duration: float = 13.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 0.5 m/s constant-velocity sphere seen by a 30 Hz sensor with 1 cm noise and ``latency``; the estimate is
    predicted to every 1 kHz control tick. Returns (t, predicted centre - true centre, predicted sigma)."""
    sensor = Perception(PerceptionModel(rate=30.0, latency=latency, noise_std=0.01, seed=seed))
    est = ObstacleEstimator(EstimatorParams(measurement_std=0.01))
    ts, errs, sig = [], [], []
    for t, truth in fed_ticks(sensor, est, _truth, duration, DT):
        out = est.predict(t)
        ts.append(t)
        errs.append(out.obstacles.sphere_centers[0] - truth.sphere_centers[0])
        sig.append(out.sphere_sigma[0])
    return np.array(ts), np.array(errs), np.array(sig)


@pytest.mark.parametrize("latency", [0.0, 0.05, 0.1, 0.15])
def test_steady_state_error_under_latency_is_below_a_centimetre(latency, record_property):
    """Prediction to the control time cancels the latency: RMS error < 1 cm (seed 0, steady part t >= 3 s)."""
    t, err, sigma = _track(latency)
    steady = t >= 3.0
    norm = np.linalg.norm(err[steady], axis=1)
    rms = float(np.sqrt(np.mean(norm**2)))
    bias = float(np.linalg.norm(err[steady].mean(axis=0)))
    record_property("rms_error_m", rms)
    record_property("bias_m", bias)
    assert rms < 0.01  # measured 6.9 / 7.6 / 8.2 / 8.9 mm for L = 0, 50, 100, 150 ms (3-D norm of 1 cm noise)
    # no lag: without prediction the error would be 0.5 m/s x (L + up to 33 ms) = 25-92 mm; what is left is the
    # slow part of the noise (measured 1.7 mm for seed 0, 1.2-1.7 mm for seeds 1-3)
    assert bias < 0.003
    # the reported std covers the error: per axis, |e| <= 3 sigma on >= 98 % of the ticks
    assert np.mean(np.abs(err[steady]) <= 3.0 * sigma[steady, None]) >= 0.98


def test_nees_is_inside_its_95_percent_band():
    """Normalised estimation error squared over 1000 frames of a target that moves as the model says (white
    acceleration with the filter's q): the mean position NEES at each update and 100 ms ahead is chi^2-consistent."""
    q, r, rate, horizon, frames = 0.1, 0.01, 30.0, 0.1, 1000
    prm = EstimatorParams(process_noise=q, measurement_std=r, initial_velocity_std=1.0)
    rng = np.random.default_rng(7)
    est = ObstacleEstimator(prm)
    T = 1.0 / rate

    def step(x: np.ndarray, v: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact sample of the white-acceleration process over d (per axis, Q = q [[d^3/3, d^2/2], [d^2/2, d]])."""
        cov = q * np.array([[d**3 / 3, d**2 / 2], [d**2 / 2, d]])
        w = rng.multivariate_normal(np.zeros(2), cov, size=3)
        return x + d * v + w[:, 0], v + w[:, 1]

    x, v = np.array([0.5, 0.0, 0.5]), rng.standard_normal(3) * prm.initial_velocity_std
    nees_now, nees_ahead = [], []
    for k in range(frames):
        t = k * T
        if k:
            x, v = step(x, v, T)
        z = x + rng.standard_normal(3) * r
        assert est.update(Obstacles(sphere_centers=[z], sphere_radii=[0.1], timestamp=t))
        out = est.predict(t)
        e = out.obstacles.sphere_centers[0] - x
        nees_now.append(float(e @ e) / out.sphere_sigma[0] ** 2)
        xa, _ = step(x, v, horizon)  # where the target will be 100 ms later (the truth is not advanced)
        out = est.predict(t + horizon)
        e = out.obstacles.sphere_centers[0] - xa
        nees_ahead.append(float(e @ e) / out.sphere_sigma[0] ** 2)
    assert est.outliers <= 3  # the gate (chi^2 at 0.999) rejects ~1e-3 of the frames
    lo, hi = chi2.ppf([0.025, 0.975], 3 * frames) / frames  # 3 dof per frame
    assert lo <= np.mean(nees_now) <= hi
    assert lo <= np.mean(nees_ahead) <= hi


def _steady(est: ObstacleEstimator, frames: int = 90, rate: float = 30.0, seed: int = 0) -> float:
    """Feed ``frames`` noisy frames of the constant-velocity sphere; return the last stamp."""
    rng = np.random.default_rng(seed)
    t = 0.0
    for k in range(frames):
        t = k / rate
        z = _truth(t).sphere_centers + rng.standard_normal(3) * 0.005
        est.update(Obstacles(sphere_centers=z, sphere_radii=[0.1], timestamp=t))
    return t


def _jump(t: float, size: float = 0.3) -> Obstacles:
    return Obstacles(
        sphere_centers=_truth(t).sphere_centers + np.array([0.0, 0.0, size]), sphere_radii=[0.1], timestamp=t
    )


def test_a_one_frame_outlier_is_rejected_and_counted():
    est, ref = ObstacleEstimator(), ObstacleEstimator()
    t = _steady(est)
    _steady(ref)
    t1 = t + 1 / 30
    assert est.update(_jump(t1))  # a skeleton joint 30 cm off for one frame
    assert est.outliers == 1 and est.reinitialised == 0
    moved = est.predict(t1).obstacles.sphere_centers[0] - ref.predict(t1).obstacles.sphere_centers[0]
    assert np.linalg.norm(moved) < 0.01  # measured 0: the estimate is left as it was
    # the next good frame is taken as usual
    t2 = t1 + 1 / 30
    assert est.update(Obstacles(sphere_centers=_truth(t2).sphere_centers, sphere_radii=[0.1], timestamp=t2))
    assert est.outliers == 1
    err = est.predict(t2).obstacles.sphere_centers[0] - _truth(t2).sphere_centers[0]
    assert np.linalg.norm(err) < 0.01


def test_without_the_gate_the_outlier_moves_the_estimate():
    """The mutation of the test above: a gate that accepts everything lets the 30 cm jump pull the estimate."""
    est, ref = ObstacleEstimator(EstimatorParams(gate=1e300)), ObstacleEstimator()
    t = _steady(est)
    _steady(ref)
    est.update(_jump(t + 1 / 30))
    moved = est.predict(t + 1 / 30).obstacles.sphere_centers[0] - ref.predict(t + 1 / 30).obstacles.sphere_centers[0]
    assert est.outliers == 0 and np.linalg.norm(moved) > 0.01


def test_a_persistent_jump_reinitialises_the_track():
    prm = EstimatorParams()
    est = ObstacleEstimator(prm)
    t = _steady(est)
    for i in range(1, prm.reinit_frames + 1):
        t_i = t + i / 30
        est.update(_jump(t_i))
    assert est.outliers == prm.reinit_frames and est.reinitialised == 1
    out = est.predict(t_i)
    np.testing.assert_allclose(out.obstacles.sphere_centers[0], _jump(t_i).sphere_centers[0], atol=1e-12)
    np.testing.assert_array_equal(out.obstacles.sphere_velocities[0], 0.0)  # restarted: velocity unknown
    assert out.sphere_sigma[0] == pytest.approx(prm.measurement_std)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("process_noise", -1.0),
        ("measurement_std", 0.0),
        ("initial_velocity_std", math.nan),
        ("gate", -2.0),
        ("reinit_frames", 0),
        ("reinit_frames", 1.5),
        ("coast_time", math.inf),
        ("lost_timeout", -0.1),
    ],
)
def test_bad_parameters_are_config_errors(field, value):
    with pytest.raises(ConfigError, match=field):
        EstimatorParams(**{field: value})
