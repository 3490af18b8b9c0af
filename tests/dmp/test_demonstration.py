"""Demonstration validation, I/O round trips, smoothed differentiation, synthetic demos."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pliant.dmp import Demonstration, differentiate, min_jerk_demo
from pliant.errors import ConfigError, DemonstrationError, PliantError

K = 20
T = np.linspace(0, 1, K)
P = np.column_stack((T, T**2, np.zeros(K)))
Q = np.tile([1.0, 0.0, 0.0, 0.0], (K, 1))


def _bad(**kw: object) -> dict:
    base = {"t": T, "position": P, "quaternion": Q}
    base.update(kw)
    return base


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (_bad(t=np.zeros(0), position=np.zeros((0, 3)), quaternion=np.zeros((0, 4))), "non-empty"),
        (_bad(t=T[:1], position=P[:1], quaternion=Q[:1]), "at least 5 samples"),
        (_bad(t=np.r_[T[:5], T[4], T[6:]]), "strictly increasing"),
        (_bad(t=T[::-1]), "strictly increasing"),
        (_bad(position=np.where(np.arange(K)[:, None] == 3, np.nan, P)), "finite"),
        (_bad(quaternion=Q * 1.1), "unit norm"),
        (_bad(position=P[:, :2]), "shape"),
        (_bad(quaternion=Q[:-1]), "shape"),
        (_bad(velocity=np.zeros((K, 2))), "shape"),
        (_bad(t="abc"), "numeric"),
    ],
)
def test_bad_demonstrations_raise(kw: dict, match: str) -> None:
    with pytest.raises(DemonstrationError, match=match) as info:
        Demonstration(**kw)
    assert isinstance(info.value, PliantError)


def test_quaternions_are_normalised_and_made_continuous() -> None:
    q = Q.copy() * 1.005
    q[5:] *= -1.0
    d = Demonstration(T, P, q)
    assert np.allclose(np.linalg.norm(d.quaternion, axis=1), 1.0, atol=1e-15)
    assert np.all(np.sum(d.quaternion[1:] * d.quaternion[:-1], axis=1) > 0)
    assert not d.quaternion.flags.writeable


def test_csv_and_npz_round_trip(tmp_path: Path) -> None:
    demo = min_jerk_demo([0, 0, 0], [0.3, 0.1, 0.2], duration=1.0, dt=0.01)
    demo.to_csv(tmp_path / "d.csv")
    demo.to_npz(tmp_path / "d.npz")
    for back in (Demonstration.from_csv(tmp_path / "d.csv"), Demonstration.from_npz(tmp_path / "d.npz")):
        for name in ("t", "position", "quaternion", "velocity", "angular_acceleration"):
            assert np.array_equal(getattr(back, name), getattr(demo, name))


def test_io_errors(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationError, match="cannot read"):
        Demonstration.from_csv(tmp_path / "missing.csv")
    (tmp_path / "bad.csv").write_text("t,px,py\n0,1,2\n")
    with pytest.raises(DemonstrationError, match="no column for"):
        Demonstration.from_csv(tmp_path / "bad.csv")
    np.savez(tmp_path / "bad.npz", t=T)
    with pytest.raises(DemonstrationError, match="missing"):
        Demonstration.from_npz(tmp_path / "bad.npz")


def _write(path: Path, header: str, rows: np.ndarray) -> Path:
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.17g")
    return path


_Q_GOAL = np.array([0.8, 0.2, -0.3, 0.4]) / np.linalg.norm([0.8, 0.2, -0.3, 0.4])
_ROWS_DEMO = min_jerk_demo([0, 0, 0], [0.3, 0.1, 0.2], q_goal=_Q_GOAL, duration=1.0, dt=0.05)


def _columns(order: str) -> np.ndarray:
    """Data columns in the order ``order`` (t, x/y/z position, w/x/y/z prefixed by q for the quaternion)."""
    d = _ROWS_DEMO
    col = {"t": d.t} | {a: d.position[:, i] for i, a in enumerate("xyz")}
    col |= {"q" + c: d.quaternion[:, i] for i, c in enumerate("wxyz")}
    return np.column_stack([col[k] for k in order.split()])


@pytest.mark.parametrize(
    ("header", "order"),
    [
        ("t,px,py,pz,qw,qx,qy,qz", "t x y z qw qx qy qz"),
        ("t,x,y,z,qw,qx,qy,qz", "t x y z qw qx qy qz"),
        ("time,x,y,z,qx,qy,qz,qw", "t x y z qx qy qz qw"),
        ("timestamp,pos_x,pos_y,pos_z,quat_x,quat_y,quat_z,quat_w", "t x y z qx qy qz qw"),
        (
            "# Time [s],Position X [m],Position Y [m],Position Z [m],Orientation.W,Orientation.X,Orientation.Y,"
            "Orientation.Z",
            "t x y z qw qx qy qz",
        ),
        ("qz,t,qy,z,qx,y,qw,x", "qz t qy z qx y qw x"),
    ],
)
def test_csv_accepts_common_headers(tmp_path: Path, header: str, order: str) -> None:
    back = Demonstration.from_csv(_write(tmp_path / "d.csv", header, _columns(order)))
    assert np.array_equal(back.t, _ROWS_DEMO.t)
    assert np.array_equal(back.position, _ROWS_DEMO.position)
    assert np.allclose(back.quaternion, _ROWS_DEMO.quaternion, atol=1e-15)  # wxyz whatever the column order


def test_csv_column_mapping_and_headerless_files(tmp_path: Path) -> None:
    d = _ROWS_DEMO
    rows = _columns("t x y z qx qy qz qw")
    path = _write(tmp_path / "m.csv", "stamp_ns,a,b,c,i,j,k,r", rows)
    cols = {"t": "stamp_ns", "px": "a", "py": "b", "pz": "c", "qx": "i", "qy": "j", "qz": "k", "qw": "r"}
    back = Demonstration.from_csv(path, columns=cols)
    assert np.array_equal(back.position, d.position) and np.allclose(back.quaternion, d.quaternion, atol=1e-15)
    # A mapping overrides the header for the keys it names; indices address columns.
    bare = tmp_path / "bare.csv"
    np.savetxt(bare, rows, delimiter=",", fmt="%.17g")
    idx = {"t": 0, "px": 1, "py": 2, "pz": 3, "qx": 4, "qy": 5, "qz": 6, "qw": 7}
    assert np.array_equal(Demonstration.from_csv(bare, columns=idx).position, d.position)
    with pytest.raises(DemonstrationError, match="no header row"):
        Demonstration.from_csv(bare)


@pytest.mark.parametrize(
    ("header", "columns", "match"),
    [
        ("t,x,y,z,a,b,c,d", None, r"no column for \['qw', 'qx', 'qy', 'qz'\].*Accepted names: time: t \| time"),
        ("t,x,y,z,px,qw,qx,qy", None, "all read as 'px'"),
        ("t,x,y,z,qw,qx,qy,qz", {"speed": "x"}, "unknown keys"),
        ("t,x,y,z,qw,qx,qy,qz", {"px": "nope"}, "no such column"),
        ("t,x,y,z,qw,qx,qy,qz", {"px": 8}, "index in"),
    ],
)
def test_csv_bad_headers_list_the_accepted_names(tmp_path: Path, header: str, columns: dict | None, match: str) -> None:
    rows = _columns("t x y z qw qx qy qz")
    with pytest.raises(DemonstrationError, match=match):
        Demonstration.from_csv(_write(tmp_path / "b.csv", header, rows), columns=columns)


def test_csv_units_in_the_header_are_converted_to_si(tmp_path: Path) -> None:
    rows = _columns("t x y z qw qx qy qz")
    rows[:, :4] *= 1e3  # t [ms], x [mm], ...
    back = Demonstration.from_csv(_write(tmp_path / "u.csv", "t [ms],x [mm],y [mm],z [mm],qw,qx,qy,qz", rows))
    assert np.allclose(back.t, _ROWS_DEMO.t, atol=1e-12) and np.allclose(back.position, _ROWS_DEMO.position)


@pytest.mark.parametrize(
    ("header", "match"),
    [
        ("t [min],x,y,z,qw,qx,qy,qz", "unit 'min' for time; expected one of s"),
        ("t,x [in],y,z,qw,qx,qy,qz", "unit 'in' for position"),
        ("t,x,y,z,qw [m],qx,qy,qz", "unit 'm' for quaternion"),
    ],
)
def test_csv_unknown_units_are_errors(tmp_path: Path, header: str, match: str) -> None:
    with pytest.raises(DemonstrationError, match=match):
        Demonstration.from_csv(_write(tmp_path / "u.csv", header, _columns("t x y z qw qx qy qz")))


def test_csv_spreadsheet_exports_and_empty_files(tmp_path: Path) -> None:
    rows = _columns("t x y z qw qx qy qz")
    quoted = _write(tmp_path / "q.csv", '"t","x","y","z","qw","qx","qy","qz"', rows)
    assert np.array_equal(Demonstration.from_csv(quoted).t, _ROWS_DEMO.t)
    bom = tmp_path / "bom.csv"
    bom.write_text("\ufeff" + quoted.read_text().replace('"', ""), encoding="utf-8")  # Excel's "CSV UTF-8"
    assert np.array_equal(Demonstration.from_csv(bom).t, _ROWS_DEMO.t)
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(DemonstrationError, match="empty file"):
        Demonstration.from_csv(tmp_path / "empty.csv")
    (tmp_path / "header_only.csv").write_text("t,x,y,z,qw,qx,qy,qz\n")
    with pytest.raises(DemonstrationError, match="no data rows"):
        Demonstration.from_csv(tmp_path / "header_only.csv")


def test_smoothed_differentiation_accuracy() -> None:
    t = np.linspace(0, 2, 2001)
    y = np.column_stack((np.sin(t), t**3))
    dy = differentiate(y, t, 1)
    ddy = differentiate(y, t, 2)
    assert np.max(np.abs(dy - np.column_stack((np.cos(t), 3 * t**2)))) < 1e-6
    assert np.max(np.abs(ddy - np.column_stack((-np.sin(t), 6 * t)))) < 1e-4
    # Non-uniform sampling falls back to np.gradient (second order).
    tn = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 2, 3000), 2.0])
    dyn = differentiate(np.sin(tn)[:, None], tn, 1)
    assert np.max(np.abs(dyn[:, 0] - np.cos(tn))) < 1e-3


def test_synthetic_derivatives_match_finite_differences() -> None:
    demo = min_jerk_demo(
        [0.1, 0.2, 0.3],
        [0.5, -0.1, 0.2],
        [1, 0, 0, 0],
        np.array([0.8, 0.2, -0.3, 0.4]) / np.linalg.norm([0.8, 0.2, -0.3, 0.4]),
        2.0,
        1e-3,
    )
    assert np.allclose(demo.position[[0, -1]], [[0.1, 0.2, 0.3], [0.5, -0.1, 0.2]], atol=1e-15)
    mid = demo.position[1000] - (np.array([0.1, 0.2, 0.3]) + 0.5 * np.array([0.4, -0.3, -0.1]))
    assert np.allclose(mid, [0, 0, 0.05], atol=1e-12)  # the bump peaks at mid-time
    dt = 1e-3
    fd_v = (demo.position[2:] - demo.position[:-2]) / (2 * dt)
    assert np.max(np.abs(fd_v - demo.velocity[1:-1])) < 1e-6
    fd_a = (demo.velocity[2:] - demo.velocity[:-2]) / (2 * dt)
    assert np.max(np.abs(fd_a - demo.acceleration[1:-1])) < 1e-5
    q = demo.quaternion
    dq = (q[2:] - q[:-2]) / (2 * dt)
    # ω = 2 Q̇ ⊗ Q̄ (base frame).
    from pliant.geometry.quaternion import quat_conj, quat_mul

    w_fd = 2 * quat_mul(dq, quat_conj(q[1:-1]))[:, 1:]
    assert np.max(np.abs(w_fd - demo.angular_velocity[1:-1])) < 5e-6  # FD truncation h² s‴/6
    fd_dw = (demo.angular_velocity[2:] - demo.angular_velocity[:-2]) / (2 * dt)
    assert np.max(np.abs(fd_dw - demo.angular_acceleration[1:-1])) < 1e-5


def test_synthetic_rejects_bad_timing() -> None:
    with pytest.raises(ConfigError):
        min_jerk_demo([0, 0, 0], [1, 0, 0], duration=-1.0)
