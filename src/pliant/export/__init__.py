"""Saved runs as 3D recordings: rerun (``.rrd``) and ROS 2 bags in MCAP (``.mcap``), ``pliant export LOG``.

Both read a :class:`~pliant.sim.log.RunLog` alone: the robot's link frames and capsule cover come from the
forward kinematics of the logged ``q`` (:mod:`pliant.export.frames`), the obstacles from the ground-truth
channels (:mod:`pliant.export.scene`). Their libraries are the optional ``export`` extra
(``pip install 'pliant[export]'``) and are imported only when an export runs.
"""

from __future__ import annotations

from pliant.export._deps import MissingDependencyError
from pliant.export.mcap_bag import export_mcap
from pliant.export.rerun_log import export_rerun

__all__ = ["MissingDependencyError", "export_mcap", "export_rerun"]
