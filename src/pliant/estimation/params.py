"""Parameters of the obstacle state estimator (docs/algorithm.md §9; the values: docs/decisions.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pliant.errors import ConfigError

#: chi^2 with 3 degrees of freedom at 0.999: a 3-D innovation beyond it is an outlier with probability 1e-3.
CHI2_3DOF_999 = 16.27


@dataclass(frozen=True, slots=True)
class EstimatorParams:
    """Constant-velocity Kalman filter per tracked point (sphere centre, capsule endpoint, box centre).

    Attributes:
        process_noise: Spectral density q of the white acceleration that drives the constant-velocity model
            [m^2/s^3] (per axis). Over a time step T it adds ``q [[T^3/3, T^2/2], [T^2/2, T]]`` to the (position,
            velocity) covariance; an acceleration of std ``sqrt(q / T)`` [m/s^2] held over one step T has the same
            velocity variance. 1e-3: smooth workcell motion (docs/decisions.md); a maneuver the model does not
            expect fails the gate and re-initialises the track (``reinit_frames``).
        measurement_std: Std of the sensor's noise on each coordinate of a measured point [m] (isotropic). In a
            scenario file left unset, it takes the simulated sensor's ``perception.noise_std`` when that is > 0.
        initial_velocity_std: Std of the velocity of a new track [m/s] (its velocity starts at 0).
        gate: Mahalanobis gate on the squared 3-D innovation ``nu^T S^-1 nu`` [-]; a measurement beyond it is an
            outlier: rejected, counted, and it does not move the estimate. 16.27 is chi^2(3) at 0.999.
        reinit_frames: After this many consecutive gate failures of one point (frames in which it was measured),
            the point is re-initialised at the newest measurement (the body really is there), integer >= 1.
        coast_time: Longest time [s] over which a point's velocity is extrapolated without a measurement;
            beyond it the position stays at the extrapolation to ``coast_time`` and the reported velocity is 0
            (the variance keeps growing).
        lost_timeout: A track whose id frames keep leaving out (or whose rows are bad) for longer than this [s],
            measured in frame time stamps, is deleted. A perception outage (no frames) deletes nothing.
    """

    process_noise: float = 1e-3
    measurement_std: float = 0.01
    initial_velocity_std: float = 1.0
    gate: float = CHI2_3DOF_999
    reinit_frames: int = 3
    coast_time: float = 0.2
    lost_timeout: float = 0.5

    def __post_init__(self) -> None:
        for name in ("process_noise", "coast_time", "lost_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name}: expected a finite value >= 0, got {value!r}")
        for name in ("measurement_std", "initial_velocity_std", "gate"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f"{name}: expected a finite value > 0, got {value!r}")
        frames = self.reinit_frames
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise ConfigError(f"reinit_frames: expected an integer >= 1, got {frames!r}")
        for name in ("process_noise", "measurement_std", "initial_velocity_std", "gate", "coast_time", "lost_timeout"):
            object.__setattr__(self, name, float(getattr(self, name)))
