"""Fixtures of the avoidance tests (the random serial chain lives in avoidance_chain.py)."""

from avoidance_chain import chain, vel_limits

__all__ = ["chain", "vel_limits"]
