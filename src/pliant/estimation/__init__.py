"""pliant.estimation: obstacle state estimation (a constant-velocity Kalman filter per tracked point, §9)."""

from pliant.estimation.estimate import EstimatedObstacles
from pliant.estimation.estimator import ObstacleEstimator
from pliant.estimation.params import EstimatorParams

__all__ = ["EstimatedObstacles", "EstimatorParams", "ObstacleEstimator"]
