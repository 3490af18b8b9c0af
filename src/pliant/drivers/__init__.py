"""Drivers for real robots: :class:`~pliant.drivers.franka.FrankaDriver` (libfranka) and the franka-sim launcher.

Import the submodules directly (``from pliant.drivers.franka import FrankaDriver``): ``pylibfranka`` is an optional
extra, imported only when a driver is made.
"""
