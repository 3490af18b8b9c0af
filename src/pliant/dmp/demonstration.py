"""Demonstrations: validated pose trajectories, CSV/NPZ I/O and smoothed differentiation (docs/algorithm.md §3.7)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant.dmp import csv_columns
from pliant.errors import DemonstrationError, PliantError
from pliant.geometry.quaternion import make_continuous

#: Fewest samples a demonstration may have (Savitzky–Golay and the DMP targets need a few).
MIN_SAMPLES = 5
#: Default tolerance on ``|‖Q‖ − 1|`` before normalisation.
QUAT_TOL = 1e-2

_OPTIONAL = ("velocity", "acceleration", "angular_velocity", "angular_acceleration")
_CSV_BASE = (csv_columns.TIME, *csv_columns.POSITION, *csv_columns.QUATERNION)
_CSV_OPT = csv_columns.OPTIONAL


@dataclass(frozen=True)
class Demonstration:
    """A demonstrated end-effector trajectory.

    Attributes:
        t: Sample times (K,) [s], strictly increasing.
        position: Positions (K, 3) [m].
        quaternion: Orientations (K, 4), ``[w, x, y, z]``; normalised and made sign-continuous on creation.
        velocity: Optional linear velocities (K, 3) [m/s]; smoothed differentiation is used otherwise.
        acceleration: Optional linear accelerations (K, 3) [m/s²].
        angular_velocity: Optional base-frame angular velocities (K, 3) [rad/s].
        angular_acceleration: Optional angular accelerations (K, 3) [rad/s²].
        quat_tol: Largest accepted ``|‖Q‖ − 1|`` before normalisation.

    Raises:
        DemonstrationError: on empty or short data, wrong shapes, NaN/inf, non-increasing time or
            quaternions whose norm is off by more than ``quat_tol``.
    """

    t: FloatArray
    position: FloatArray
    quaternion: FloatArray
    velocity: FloatArray | None = None
    acceleration: FloatArray | None = None
    angular_velocity: FloatArray | None = None
    angular_acceleration: FloatArray | None = None
    quat_tol: float = QUAT_TOL

    def __post_init__(self) -> None:
        t = _arr(self.t, "t", 1)
        k = len(t)
        if k < MIN_SAMPLES:
            raise DemonstrationError(f"demonstration: expected at least {MIN_SAMPLES} samples, got {k}")
        dt = np.diff(t)
        if np.any(dt <= 0.0):
            i = int(np.argmax(dt <= 0.0))
            raise DemonstrationError(
                f"t: expected strictly increasing times, got t[{i}] = {t[i]:.6g} >= t[{i + 1}] = {t[i + 1]:.6g}"
            )
        fields = {"t": t, "position": _arr(self.position, "position", 2, (k, 3))}
        q = _arr(self.quaternion, "quaternion", 2, (k, 4))
        if not (np.isfinite(self.quat_tol) and self.quat_tol > 0):
            raise DemonstrationError(f"quat_tol: expected a positive number, got {self.quat_tol!r}")
        norms = np.linalg.norm(q, axis=1)
        bad = np.abs(norms - 1.0) > self.quat_tol
        if np.any(bad):
            i = int(np.argmax(bad))
            raise DemonstrationError(
                f"quaternion: expected unit norm within {self.quat_tol:g}, got ‖Q[{i}]‖ = {norms[i]:.6g}"
            )
        fields["quaternion"] = make_continuous(q / norms[:, None])
        for name in _OPTIONAL:
            v = getattr(self, name)
            if v is not None:
                fields[name] = _arr(v, name, 2, (k, 3))
        for name, v in fields.items():
            v.setflags(write=False)
            object.__setattr__(self, name, v)

    @property
    def n_samples(self) -> int:
        """Number of samples K."""
        return len(self.t)

    @property
    def duration(self) -> float:
        """``t[-1] − t[0]`` [s]; the default τ0."""
        return float(self.t[-1] - self.t[0])

    def position_derivatives(self, smooth_s: float = 0.02) -> tuple[FloatArray, FloatArray]:
        """``(ẏ, ÿ)`` (K, 3): the recorded ones where given, smoothed differentiation otherwise."""
        dy = self.velocity if self.velocity is not None else differentiate(self.position, self.t, 1, smooth_s)
        if self.acceleration is not None:
            ddy = self.acceleration
        elif self.velocity is not None:
            ddy = differentiate(self.velocity, self.t, 1, smooth_s)
        else:
            ddy = differentiate(self.position, self.t, 2, smooth_s)
        return dy, ddy

    # ---------------------------------------------------------------- I/O
    @classmethod
    def from_npz(cls, path: str | os.PathLike[str], quat_tol: float = QUAT_TOL) -> Demonstration:
        """Load arrays ``t``, ``position``, ``quaternion`` (+ optional ones) from an ``.npz`` file."""
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                missing = [n for n in ("t", "position", "quaternion") if n not in data]
                if missing:
                    raise DemonstrationError(f"{path}: expected arrays t, position, quaternion; missing {missing}")
                kw = {n: np.array(data[n]) for n in ("t", "position", "quaternion", *_OPTIONAL) if n in data}
        except PliantError:
            raise
        except (OSError, ValueError) as exc:
            raise DemonstrationError(f"{path}: cannot read as .npz ({exc})") from exc
        return cls(**kw, quat_tol=quat_tol)

    def to_npz(self, path: str | os.PathLike[str]) -> None:
        """Write the demonstration to an ``.npz`` file (readable by :meth:`from_npz`)."""
        arrays = {n: getattr(self, n) for n in ("t", "position", "quaternion", *_OPTIONAL)}
        np.savez(Path(path), **{n: v for n, v in arrays.items() if v is not None})

    @classmethod
    def from_csv(
        cls,
        path: str | os.PathLike[str],
        quat_tol: float = QUAT_TOL,
        columns: Mapping[str, str | int] | None = None,
    ) -> Demonstration:
        """Load a comma-separated file with a time, a position and a quaternion column set (+ optional ones).

        The header may use the common names (``t``/``time``/``timestamp``; ``x,y,z``/``px,py,pz``/``pos_x..``;
        ``qw,qx,qy,qz``/``quat_w..`` in any column order, so both wxyz and xyzw files read; optional ``vx..``,
        ``ax..``, ``wx..``, ``dwx..``), see :mod:`pliant.dmp.csv_columns`. A leading ``#`` on the header is
        ignored; a file whose first row is numeric has no header and needs ``columns`` with indices.

        Args:
            path: The CSV file.
            quat_tol: Largest accepted ``|‖Q‖ − 1|``.
            columns: Explicit ``{canonical key: header name or 0-based column index}``, canonical keys ``t``,
                ``px, py, pz``, ``qw, qx, qy, qz``, ``vx..``, ``ax..``, ``wx..``, ``dwx..``; it takes
                precedence over the header names for the keys it gives.

        Raises:
            DemonstrationError: if the file cannot be read, or a time, position or quaternion column is missing
                or ambiguous (the message lists the accepted names).
        """
        p = Path(path)
        try:
            lines = p.read_text(encoding="utf-8-sig").splitlines()  # utf-8-sig: a spreadsheet's byte-order mark
        except (OSError, UnicodeDecodeError) as exc:
            raise DemonstrationError(f"{path}: cannot read as CSV ({exc})") from exc
        lines = [ln for ln in lines if ln.strip()]
        if not lines:
            raise DemonstrationError(f"{path}: empty file; expected a header and rows of t, position, quaternion")
        cells = [c.strip().strip('"').strip("'").strip() for c in lines[0].lstrip("#").split(",")]
        header: list[str] | None = None if all(_is_number(c) for c in cells) else cells
        if header is not None and len(lines) < 2:
            raise DemonstrationError(f"{path}: a header but no data rows")
        try:
            data = np.loadtxt(lines[0 if header is None else 1 :], delimiter=",", ndmin=2)
        except (OSError, ValueError) as exc:
            raise DemonstrationError(f"{path}: cannot read as CSV ({exc})") from exc
        if header is not None and data.shape[1] != len(header):
            raise DemonstrationError(f"{path}: header has {len(header)} columns but rows have {data.shape[1]}")
        idx = csv_columns.resolve_columns(str(path), header, data.shape[1], columns)

        if header is not None:  # honour the units in the header: t [ms], x [mm] ... become SI
            for key, col in idx.items():
                scale = csv_columns.column_scale(str(path), key, header[col])
                if scale != 1.0:
                    data[:, col] *= scale

        def pick(names: tuple[str, ...]) -> FloatArray:
            return data[:, [idx[c] for c in names]]

        kw: dict[str, FloatArray] = {
            "t": data[:, idx[csv_columns.TIME]],
            "position": pick(csv_columns.POSITION),
            "quaternion": pick(csv_columns.QUATERNION),
        }
        for name, names in csv_columns.OPTIONAL.items():
            if all(c in idx for c in names):
                kw[name] = pick(names)
        return cls(**kw, quat_tol=quat_tol)

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write the demonstration as CSV (readable by :meth:`from_csv`)."""
        names = list(_CSV_BASE)
        blocks = [self.t[:, None], self.position, self.quaternion]
        for name, cols in _CSV_OPT.items():
            v = getattr(self, name)
            if v is not None:
                names += cols
                blocks.append(v)
        np.savetxt(Path(path), np.hstack(blocks), delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def differentiate(values: ArrayLike, t: ArrayLike, order: int = 1, smooth_s: float = 0.02) -> FloatArray:
    """Smoothed derivative of ``values`` (K, D) over ``t`` (K,).

    Uniform sampling: Savitzky–Golay (polynomial order 4, window ≈ ``smooth_s`` seconds, at least 7
    samples). Non-uniform sampling: repeated second-order ``np.gradient``.
    """
    v = np.asarray(values, dtype=np.float64)
    tt = np.asarray(t, dtype=np.float64)
    dt = np.diff(tt)
    mean_dt = float(np.mean(dt))
    k = len(tt)
    uniform = float(np.max(np.abs(dt - mean_dt))) <= 1e-6 * mean_dt
    if uniform and k >= MIN_SAMPLES:
        win = max(7, 2 * round(smooth_s / (2.0 * mean_dt)) + 1)
        win = min(win, k if k % 2 else k - 1)
        poly = min(4, win - 1)
        if order <= poly:
            from scipy.signal import savgol_filter  # lazy: scipy.signal costs ~0.7 s of start-up

            return savgol_filter(v, win, poly, deriv=order, delta=mean_dt, axis=0, mode="interp")
    out = v
    for _ in range(order):
        out = np.gradient(out, tt, axis=0, edge_order=2)
    return out


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _arr(value: object, name: str, ndim: int, shape: tuple[int, ...] | None = None) -> FloatArray:
    if value is None:
        raise DemonstrationError(f"{name}: expected an array, got None")
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DemonstrationError(f"{name}: expected a numeric array, got {type(value).__name__}") from exc
    if a.ndim != ndim or (shape is not None and a.shape != shape):
        want = shape if shape is not None else f"{ndim}-D"
        raise DemonstrationError(f"{name}: expected shape {want}, got {a.shape}")
    if a.size == 0:
        raise DemonstrationError(f"{name}: expected a non-empty array")
    if not np.all(np.isfinite(a)):
        i = int(np.argmax(~np.isfinite(a).reshape(len(a), -1).all(axis=1)))
        raise DemonstrationError(f"{name}: expected finite values, got NaN or inf at sample {i}")
    return a
