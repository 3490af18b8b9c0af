"""A small CDR (XCDR1, little endian) encoder for the ROS 2 messages the MCAP export writes.

The export writes tens of thousands of markers; a generic, schema-driven encoder spends ~0.4 ms on each. These
functions write the fixed field order of :mod:`pliant.export.ros2_msgs` directly (about 10x faster). The tests
check their bytes against mcap-ros2-support's encoder for every message type.

Alignment follows CDR: a primitive of size s starts at an offset (after the 4-byte encapsulation header) that is a
multiple of s; strings are a uint32 length (with the terminating NUL) then the bytes and the NUL; sequences are a
uint32 count then the elements.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

_HEADER = b"\x00\x01\x00\x00"  # CDR_LE encapsulation, options 0
_I32 = struct.Struct("<i")
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_F64x3 = struct.Struct("<3d")
_F64x4 = struct.Struct("<4d")
_F64x7 = struct.Struct("<7d")
_F32x4 = struct.Struct("<4f")


class CdrWriter:
    """Appends CDR-encoded primitives to a buffer (offsets count from after the encapsulation header)."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(_HEADER)

    def _align(self, size: int) -> None:
        pad = (-(len(self.buf) - 4)) % size
        if pad:
            self.buf += b"\x00" * pad

    def i32(self, value: int) -> None:
        self._align(4)
        self.buf += _I32.pack(value)

    def u32(self, value: int) -> None:
        self._align(4)
        self.buf += _U32.pack(value)

    def u8(self, value: int) -> None:
        self.buf.append(value & 0xFF)

    def string(self, text: str) -> None:
        data = text.encode()
        self.u32(len(data) + 1)
        self.buf += data + b"\x00"

    def f64s(self, packer: struct.Struct, values: Sequence[float]) -> None:
        self._align(8)
        self.buf += packer.pack(*values)

    def f64_sequence(self, values: Sequence[float]) -> None:
        self.u32(len(values))
        if values:
            self._align(8)
            self.buf += struct.pack(f"<{len(values)}d", *values)

    def f32x4(self, values: Sequence[float]) -> None:
        self._align(4)
        self.buf += _F32x4.pack(*values)

    def header(self, sec: int, nanosec: int, frame_id: str) -> None:
        """std_msgs/Header: builtin_interfaces/Time stamp, string frame_id."""
        self._align(4)
        self.buf += _TIME.pack(sec, nanosec)
        self.string(frame_id)

    def bytes_(self) -> bytes:
        return bytes(self.buf)


def _stamp(msg: dict[str, Any]) -> tuple[int, int, str]:
    h = msg["header"]
    return int(h["stamp"]["sec"]), int(h["stamp"]["nanosec"]), str(h["frame_id"])


def _xyz(v: dict[str, float]) -> tuple[float, float, float]:
    return v["x"], v["y"], v["z"]


def _xyzw(q: dict[str, float]) -> tuple[float, float, float, float]:
    return q["x"], q["y"], q["z"], q["w"]


def joint_state(msg: dict[str, Any]) -> bytes:
    """sensor_msgs/JointState."""
    w = CdrWriter()
    w.header(*_stamp(msg))
    w.u32(len(msg["name"]))
    for name in msg["name"]:
        w.string(name)
    for key in ("position", "velocity", "effort"):
        w.f64_sequence(msg[key])
    return w.bytes_()


def _transform_stamped(w: CdrWriter, tf: dict[str, Any]) -> None:
    w.header(*_stamp(tf))
    w.string(tf["child_frame_id"])
    tr = tf["transform"]
    w.f64s(_F64x7, (*_xyz(tr["translation"]), *_xyzw(tr["rotation"])))


def tf_message(msg: dict[str, Any]) -> bytes:
    """tf2_msgs/TFMessage."""
    w = CdrWriter()
    w.u32(len(msg["transforms"]))
    for tf in msg["transforms"]:
        _transform_stamped(w, tf)
    return w.bytes_()


def pose_stamped(msg: dict[str, Any]) -> bytes:
    """geometry_msgs/PoseStamped."""
    w = CdrWriter()
    w.header(*_stamp(msg))
    pose = msg["pose"]
    w.f64s(_F64x7, (*_xyz(pose["position"]), *_xyzw(pose["orientation"])))
    return w.bytes_()


_MARKER_INTS = struct.Struct("<3i")
_MARKER_POSE_SCALE = struct.Struct("<10d")
_MARKER_COLOR_LIFETIME_LOCKED = struct.Struct("<4fiIB")


def _marker_tail(w: CdrWriter, points: Sequence[dict[str, float]], text: str) -> None:
    """Marker fields from ``points`` on: points, no colours, texture, UVs or mesh; ``text``."""
    w.u32(len(points))
    for p in points:
        w.f64s(_F64x3, _xyz(p))
    w.u32(0)  # colors
    w.string("")  # texture_resource
    w.header(0, 0, "")  # texture.header
    w.string("")  # texture.format
    w.u32(0)  # texture.data
    w.u32(0)  # uv_coordinates
    w.string(text)
    w.string("")  # mesh_resource
    w.string("")  # mesh_file.filename
    w.u32(0)  # mesh_file.data
    w.u8(0)  # mesh_use_embedded_materials


def _constant_tail() -> bytes:
    """The tail of a marker without points and text: it always starts at offset 1 (mod 4), right after the
    ``frame_locked`` byte, so its bytes (padding included) are always the same."""
    w = CdrWriter()
    w.u8(0)
    _marker_tail(w, (), "")
    return bytes(w.buf[5:])


_TAIL = _constant_tail()
_IDENTITY_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def _marker(w: CdrWriter, m: dict[str, Any]) -> None:
    w.header(*_stamp(m))
    w.string(m.get("ns", ""))
    w._align(4)
    w.buf += _MARKER_INTS.pack(m.get("id", 0), m.get("type", 0), m.get("action", 0))
    pose = m.get("pose")
    scale = m.get("scale")
    c = m.get("color")
    w._align(8)
    w.buf += _MARKER_POSE_SCALE.pack(
        *(_IDENTITY_POSE if pose is None else (*_xyz(pose["position"]), *_xyzw(pose["orientation"]))),
        *(_xyz(scale) if scale is not None else (0.0, 0.0, 0.0)),
    )
    w.buf += _MARKER_COLOR_LIFETIME_LOCKED.pack(
        *((c["r"], c["g"], c["b"], c["a"]) if c is not None else (0.0, 0.0, 0.0, 0.0)),
        0,  # lifetime.sec: 0 = forever
        0,  # lifetime.nanosec
        1 if m.get("frame_locked") else 0,
    )
    points, text = m.get("points") or (), m.get("text", "")
    if not points and not text:
        w.buf += _TAIL
    else:
        _marker_tail(w, points, text)


def marker_array(msg: dict[str, Any]) -> bytes:
    """visualization_msgs/MarkerArray (lifetime 0, no per-point colours, texture, UVs or mesh)."""
    w = CdrWriter()
    w.u32(len(msg["markers"]))
    for m in msg["markers"]:
        _marker(w, m)
    return w.bytes_()
