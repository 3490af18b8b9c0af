"""Column names of a demonstration CSV: the common spellings, an explicit mapping, and the error that lists them.

A header name matches after normalisation: lower case, a trailing unit in brackets set aside (``x [m]``, ``t(s)``),
and the separators ``_ . - /`` and spaces removed, so ``pos_x``, ``Pos.X`` and ``position x [m]`` all read as
position x. The quaternion is read by component name, so its columns may come in any order (``qw,qx,qy,qz`` or
``qx,qy,qz,qw``).

A unit in brackets is honoured, not dropped: :func:`column_scale` converts the common non-SI ones (``ms``, ``mm``,
``deg/s`` ...) to SI and rejects any other, so ``t [ms]`` cannot load as a demonstration 1000x too slow.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from pliant.errors import DemonstrationError

#: Canonical column keys (the header that :meth:`Demonstration.to_csv` writes).
TIME = "t"
POSITION = ("px", "py", "pz")
QUATERNION = ("qw", "qx", "qy", "qz")
OPTIONAL = {
    "velocity": ("vx", "vy", "vz"),
    "acceleration": ("ax", "ay", "az"),
    "angular_velocity": ("wx", "wy", "wz"),
    "angular_acceleration": ("dwx", "dwy", "dwz"),
}
CANONICAL: tuple[str, ...] = (TIME, *POSITION, *QUATERNION, *(k for ks in OPTIONAL.values() for k in ks))

_TIME_ALIASES = ("t", "time", "timestamp", "stamp", "times", "ts")
_POSITION_PREFIXES = ("", "p", "pos", "position")
_QUATERNION_PREFIXES = ("q", "quat", "quaternion", "orientation", "ori")
_OPTIONAL_PREFIXES = {
    "velocity": ("v", "vel", "velocity", "linvel"),
    "acceleration": ("a", "acc", "accel", "acceleration", "linacc"),
    "angular_velocity": ("w", "omega", "angvel", "angularvelocity"),
    "angular_acceleration": ("dw", "domega", "angacc", "angularacceleration"),
}


def _aliases() -> dict[str, tuple[str, ...]]:
    out: dict[str, tuple[str, ...]] = {TIME: _TIME_ALIASES}
    for key in POSITION:
        out[key] = tuple(p + key[1] for p in _POSITION_PREFIXES)
    for key in QUATERNION:
        out[key] = tuple(p + key[1] for p in _QUATERNION_PREFIXES)
    for group, keys in OPTIONAL.items():
        for key in keys:
            out[key] = tuple(p + key[-1] for p in _OPTIONAL_PREFIXES[group])
    return out


#: Accepted normalised spellings of each canonical key.
ALIASES: dict[str, tuple[str, ...]] = _aliases()

_UNIT = re.compile(r"\s*[\[(][^\])]*[\])]\s*$")
_SEPARATORS = re.compile(r"[\s_.\-/]+")


#: Unit (lower case, spaces removed) -> factor to SI, per kind of column.
_UNIT_SCALES: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9},
    "position": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "quaternion": {"": 1.0, "-": 1.0, "1": 1.0},
    "velocity": {"m/s": 1.0, "mm/s": 1e-3},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "mm/s^2": 1e-3, "mm/s2": 1e-3},
    "angular_velocity": {"rad/s": 1.0, "deg/s": 0.017453292519943295},
    "angular_acceleration": {"rad/s^2": 1.0, "rad/s2": 1.0, "rad/s²": 1.0, "deg/s^2": 0.017453292519943295},
}


def _kind(key: str) -> str:
    if key == TIME:
        return "time"
    if key in POSITION:
        return "position"
    if key in QUATERNION:
        return "quaternion"
    return next(group for group, keys in OPTIONAL.items() if key in keys)


def column_scale(where: str, key: str, name: str) -> float:
    """Factor that converts the column ``name`` (a header cell, with an optional ``[unit]``) of ``key`` to SI.

    Raises:
        DemonstrationError: for a unit this kind of column cannot have (e.g. ``t [min]``, ``x [in]``, ``qw [m]``).
    """
    m = _UNIT.search(name.strip())
    unit = "" if m is None else m.group(0).strip()[1:-1].strip().lower().replace(" ", "")
    kind = _kind(key)
    scales = _UNIT_SCALES[kind]
    if unit == "" and kind != "quaternion":
        return 1.0
    if unit not in scales:
        allowed = ", ".join(u for u in scales if u) or "none"
        raise DemonstrationError(f"{where}: column {name!r}: unit {unit!r} for {kind}; expected one of {allowed}")
    return scales[unit]


def normalize(name: str) -> str:
    """Lower case, trailing ``[unit]`` / ``(unit)`` dropped, separators and spaces removed."""
    return _SEPARATORS.sub("", _UNIT.sub("", name.strip().lower()))


def accepted_names() -> str:
    """A readable list of the accepted header names, for error messages."""
    return (
        f"time: {' | '.join(_TIME_ALIASES)}; "
        "position: x,y,z | px,py,pz | pos_x,pos_y,pos_z | position_x,position_y,position_z; "
        "quaternion (any column order): qw,qx,qy,qz | quat_w,.. | quaternion_w,.. | orientation_w,.. | ori_w,..; "
        "optional: vx,vy,vz (vel_x, velocity_x), ax,ay,az (acc_x), wx,wy,wz (omega_x, angvel_x), "
        "dwx,dwy,dwz (domega_x, angacc_x); or columns={canonical key: header name or column index} with keys "
        f"{', '.join(CANONICAL)}"
    )


def resolve_columns(
    where: str, header: Sequence[str] | None, n_cols: int, columns: Mapping[str, str | int] | None
) -> dict[str, int]:
    """Map each canonical key found to its column index.

    Args:
        where: The file, for messages.
        header: Header names, or None when the file has no header row.
        n_cols: Number of columns of the data rows.
        columns: Explicit ``{canonical key: header name or 0-based column index}``; it takes precedence over the
            header for the keys it names.

    Returns:
        ``{key: column index}`` with at least the time, position and quaternion keys.

    Raises:
        DemonstrationError: on an unknown key or column in ``columns``, a name matched by two columns, or a
            missing time, position or quaternion column (the message lists the accepted names).
    """
    names = list(header) if header is not None else []
    found: dict[str, int] = {}
    if columns is not None:
        unknown = [k for k in columns if k not in CANONICAL]
        if unknown:
            raise DemonstrationError(f"{where}: columns: unknown keys {unknown}; expected keys from {CANONICAL}")
        for key, col in columns.items():
            found[key] = _index(where, key, col, names, n_cols)
    normalized = [normalize(n) for n in names]
    for key, aliases in ALIASES.items():
        if key in found:
            continue
        hits = [i for i, n in enumerate(normalized) if n in aliases]
        if len(hits) > 1:
            raise DemonstrationError(
                f"{where}: columns {[names[i] for i in hits]} all read as {key!r}; keep one or pass columns="
            )
        if hits:
            found[key] = hits[0]
    missing = [k for k in (TIME, *POSITION, *QUATERNION) if k not in found]
    if missing:
        got = f"header {names}" if header is not None else "no header row"
        raise DemonstrationError(f"{where}: no column for {missing} ({got}). Accepted names: {accepted_names()}")
    return found


def _index(where: str, key: str, col: str | int, names: list[str], n_cols: int) -> int:
    if isinstance(col, bool) or not isinstance(col, int | str):
        raise DemonstrationError(f"{where}: columns[{key!r}]: expected a header name or a column index, got {col!r}")
    if isinstance(col, int):
        if not 0 <= col < n_cols:
            raise DemonstrationError(f"{where}: columns[{key!r}] = {col}: expected an index in [0, {n_cols})")
        return col
    stripped = [n.strip() for n in names]
    if col.strip() in stripped:
        return stripped.index(col.strip())
    raise DemonstrationError(f"{where}: columns[{key!r}] = {col!r}: no such column in the header {names}")
