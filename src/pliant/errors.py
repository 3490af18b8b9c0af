"""Error classes of pliant.

Every input check raises a subclass of :class:`PliantError` with a message that says what was expected
and what was received. Each subclass also derives from the closest built-in exception so that callers
who catch ``ValueError`` keep working.
"""

from __future__ import annotations


class PliantError(Exception):
    """Base class of every error raised by pliant on purpose."""


class ShapeError(PliantError, ValueError):
    """An array has the wrong shape (the message names the expected shape)."""


class NonFiniteError(PliantError, ValueError):
    """An array that must be finite holds NaN or inf."""


class ConfigError(PliantError, ValueError):
    """A parameter or configuration value is invalid or unknown."""


class DemonstrationError(PliantError, ValueError):
    """A demonstration cannot be learned from (empty, non-monotonic time, too few samples, ...)."""


class QuaternionError(PliantError, ValueError):
    """A quaternion is not (close enough to) unit norm."""


class ModelError(PliantError, RuntimeError):
    """The robot model file is missing, inconsistent or cannot be loaded."""


class RunTimeout(PliantError, TimeoutError):
    """A simulation ran past its wall-clock deadline (a campaign's per-trial limit)."""


class ScenarioError(PliantError, KeyError):
    """An unknown scenario name or an invalid scenario config."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""
