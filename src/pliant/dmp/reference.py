"""The reference that the virtual DMP hands to the impedance controller each tick."""

from __future__ import annotations

from dataclasses import dataclass

from pliant._types import FloatArray


@dataclass(frozen=True, slots=True)
class Reference:
    """Virtual-DMP output for one control tick (paper Fig. 1; eqs. 1–4).

    The arrays are read-only views of one private buffer per tick, so a Reference never changes after
    it was returned.

    Attributes:
        y: Reference position (3,) [m].
        dy: Reference velocity (3,) [m/s].
        ddy: Reference acceleration (3,) [m/s²].
        Q_d: Reference orientation (4,) wxyz, unit norm.
        w_d: Reference angular velocity (3,) [rad/s], base frame.
        dw_d: Reference angular acceleration (3,) [rad/s²], base frame.
        time_scale: The time scaling τ used for this tick [s] (eq. 4).
        x: Phase (eq. 3) [-].
    """

    y: FloatArray
    dy: FloatArray
    ddy: FloatArray
    Q_d: FloatArray
    w_d: FloatArray
    dw_d: FloatArray
    time_scale: float
    x: float
