"""Cell furniture that is drawn but takes no part in the physics: a conveyor belt, a stack of boards, the bench
top and the shop floor a worker stands on.

Fixtures are static world geoms without contact (``contype = conaffinity = 0``) and without mass, so neither
the plant, the true clearance nor the controller sees them; they make a video of a cell read as the cell
(paper Sec. V-C, Fig. 9). The moving chassis is not furniture: it is a mocap box of the ground truth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant.errors import ConfigError

#: Prefix of every fixture geom's name.
FIXTURE_PREFIX = "fixture_"
BELT_RGBA = (0.12, 0.12, 0.13, 1.0)
BELT_FRAME_RGBA = (0.45, 0.47, 0.5, 1.0)
BOARD_RGBA = (0.78, 0.62, 0.4, 1.0)
PEDESTAL_RGBA = (0.5, 0.5, 0.52, 1.0)
SHOP_FLOOR_RGBA = (0.42, 0.45, 0.48, 1.0)
#: Thickness [m] of a drawn board and its footprint (x, y) [m].
BOARD_THICKNESS = 0.02
BOARD_FOOTPRINT = (0.10, 0.10)


@dataclass(frozen=True, slots=True)
class Fixture:
    """One drawn box or plane of the cell.

    Attributes:
        name: Geom name without :data:`FIXTURE_PREFIX`.
        pos: Centre in the world frame [m].
        size: Half sizes (x, y, z) of a box [m]; for a plane (x, y) half extent [m] and grid spacing.
        rgba: Colour.
        plane: A plane (drawn from above only) instead of a box.
    """

    name: str
    pos: tuple[float, float, float]
    size: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    plane: bool = False


@dataclass(frozen=True, slots=True)
class Furniture:
    """What :func:`add_furniture` draws.

    Attributes:
        fixtures: The boxes and planes.
        bench: The drawn extent (x_min, x_max, y_min, y_max) [m] of the workbench plane z = 0 (its contact
            plane stays unbounded), or ``None`` to keep the scene's default.
    """

    fixtures: tuple[Fixture, ...] = field(default_factory=tuple)
    bench: tuple[float, float, float, float] | None = None


def _box(name: str, lo: ArrayLike, hi: ArrayLike, rgba: tuple[float, float, float, float]) -> Fixture:
    a, b = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if a.shape != (3,) or b.shape != (3,) or not np.all(b > a):
        raise ConfigError(f"fixture {name!r}: expected hi > lo in x, y, z, got {a.tolist()} and {b.tolist()}")
    c, h = (a + b) / 2.0, (b - a) / 2.0
    return Fixture(name, (float(c[0]), float(c[1]), float(c[2])), (float(h[0]), float(h[1]), float(h[2])), rgba)


def conveyor_belt(start: ArrayLike, velocity: ArrayLike, size: ArrayLike, duration: float) -> list[Fixture]:
    """The belt under a chassis that starts at ``start`` [m] and moves at ``velocity`` [m/s] for ``duration`` [s].

    The belt runs along the chassis path (plus 5 cm at each end) from the workbench z = 0 up to the chassis
    bottom, 4 cm wider than the chassis, with a grey side frame. Nothing is drawn when the chassis sits on the
    bench (its bottom below 1 cm).

    Args:
        start: Chassis centre at t = 0 [m], shape (3,).
        velocity: Belt velocity [m/s], shape (3,) (its z part is ignored).
        size: Chassis full size (x, y, z) [m].
        duration: Run duration [s].
    """
    p0, v, s = (np.asarray(a, dtype=float) for a in (start, velocity, size))
    bottom = p0[2] - s[2] / 2.0
    if bottom < 0.01:
        return []
    p1 = p0 + v * duration
    lo = np.minimum(p0, p1)[:2] - s[:2] / 2.0
    hi = np.maximum(p0, p1)[:2] + s[:2] / 2.0
    along = np.abs(v[:2]) > 1e-9
    margin = np.where(along, 0.05, 0.02)
    lo, hi = lo - margin, hi + margin
    frame = 0.012  # side rails, 1 cm above the belt
    out = [_box("belt", [lo[0], lo[1], 0.0], [hi[0], hi[1], bottom], BELT_RGBA)]
    side = 0 if not along[0] else 1  # the rails run along the motion, on the other axis' sides
    for k, edge in enumerate((lo[side], hi[side] - frame)):
        a, b = lo.copy(), hi.copy()
        a[side], b[side] = edge, edge + frame
        out.append(_box(f"belt_rail_{k}", [a[0], a[1], 0.0], [b[0], b[1], bottom + 0.01], BELT_FRAME_RGBA))
    return out


def board_stack(pick: ArrayLike, n_boards: int) -> list[Fixture]:
    """``n_boards`` boards stacked under a pick point ``pick`` [m] (the flange's goal), on a grey pedestal.

    The top board's upper face is 5 mm below the pick point; the pedestal stands on the workbench z = 0.
    """
    p = np.asarray(pick, dtype=float)
    if n_boards < 1 or p.shape != (3,):
        return []
    half = np.array(BOARD_FOOTPRINT) / 2.0
    top = p[2] - 0.005
    out = []
    for k in range(n_boards):
        z1 = top - k * BOARD_THICKNESS
        lo, hi = [*(p[:2] - half), z1 - BOARD_THICKNESS + 0.002], [*(p[:2] + half), z1]  # 2 mm seam
        out.append(_box(f"board_{k}", lo, hi, BOARD_RGBA))
    base = top - n_boards * BOARD_THICKNESS
    if base > 0.01:
        out.append(_box("board_pedestal", [*(p[:2] - 0.8 * half), 0.0], [*(p[:2] + 0.8 * half), base], PEDESTAL_RGBA))
    return out


def shop_floor(z: float, bench: tuple[float, float, float, float]) -> list[Fixture]:
    """The floor a worker stands on, ``z`` [m] below the bench, and the bench as a 4 cm slab of extent ``bench``."""
    x0, x1, y0, y1 = bench
    slab = _box("bench_slab", [x0, y0, -0.04], [x1, y1, -0.001], (0.6, 0.6, 0.58, 1.0))
    floor = Fixture("shop_floor", (0.0, 0.0, float(z)), (3.0, 3.0, 0.1), SHOP_FLOOR_RGBA, plane=True)
    return [slab, floor]


def add_furniture(spec: mujoco.MjSpec, furniture: Furniture, bench_geom: str = "workbench") -> None:
    """Add the fixtures to ``spec``'s world body and set the drawn extent of the bench plane ``bench_geom``."""
    for f in furniture.fixtures:
        spec.worldbody.add_geom(
            name=FIXTURE_PREFIX + f.name,
            type=mujoco.mjtGeom.mjGEOM_PLANE if f.plane else mujoco.mjtGeom.mjGEOM_BOX,
            pos=list(f.pos),
            size=list(f.size),
            rgba=list(f.rgba),
            contype=0,
            conaffinity=0,
            mass=0.0,
        )
    if furniture.bench is not None:
        bench = spec.geom(bench_geom)
        if bench is None:
            raise ConfigError(f"furniture: the scene has no {bench_geom!r} plane to bound")
        x0, x1, y0, y1 = furniture.bench
        bench.pos = [(x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0]
        bench.size = [(x1 - x0) / 2.0, (y1 - y0) / 2.0, 0.05]


def fixture_names(fixtures: Sequence[Fixture]) -> list[str]:
    """The geom names of ``fixtures`` in the compiled scene."""
    return [FIXTURE_PREFIX + f.name for f in fixtures]
