"""pliant.avoidance: the harmonic-mean metric (paper eqs. 11-13) and the avoidance law (eq. 14)."""

from pliant.avoidance.law import avoidance_velocity
from pliant.avoidance.metric import harmonic_metric
from pliant.avoidance.params import AvoidanceParams
from pliant.avoidance.signal import AvoidanceField, AvoidanceSignal, PairTable

__all__ = [
    "AvoidanceField",
    "AvoidanceParams",
    "AvoidanceSignal",
    "PairTable",
    "avoidance_velocity",
    "harmonic_metric",
]
