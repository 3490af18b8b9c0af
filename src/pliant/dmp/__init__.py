"""pliant.dmp: the virtual DMP (paper eqs. 1–4, 15–17) that produces the controller's reference.

Typical use::

    dmp = VirtualDMP.learn(demo, DMPParams())
    dmp.reset(p0, Q0)
    ref = dmp.reference                    # torque from this one, then
    ref = dmp.step(dt, e_p, de_p, v_obs)   # the reference for the next tick
"""

from pliant.dmp.basis import basis, forcing, kernel_centres, kernel_widths, lwr_weights, ridge_weights
from pliant.dmp.demonstration import Demonstration, differentiate
from pliant.dmp.params import DMPParams
from pliant.dmp.phase import phase, time_scale, time_scale_rate
from pliant.dmp.reference import Reference
from pliant.dmp.scaling import rotation_between, spatial_scaling
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP

__all__ = [
    "DMPParams",
    "Demonstration",
    "Reference",
    "VirtualDMP",
    "basis",
    "differentiate",
    "forcing",
    "kernel_centres",
    "kernel_widths",
    "lwr_weights",
    "min_jerk_demo",
    "phase",
    "ridge_weights",
    "rotation_between",
    "spatial_scaling",
    "time_scale",
    "time_scale_rate",
]
