"""``export_mcap`` round trip: the bag read back with mcap-ros2-support (its own schema parser and CDR decoder)."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from pliant.export import cdr
from pliant.export import ros2_msgs as msgs
from pliant.export.mcap_bag import export_mcap
from pliant.export.style import DETECTED_RGBA, UNDETECTED_RGBA
from pliant.geometry.quaternion import quat_to_rotmat

mcap_ros2_reader = pytest.importorskip("mcap_ros2.reader")
mcap_ros2_dynamic = pytest.importorskip("mcap_ros2._dynamic")

TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/pliant/obstacles": "visualization_msgs/msg/MarkerArray",
    "/pliant/robot_capsules": "visualization_msgs/msg/MarkerArray",
    "/pliant/reference": "geometry_msgs/msg/PoseStamped",
}
TICKS = np.arange(0, 1001, 20)  # 1 s at 50 Hz: 51 frames


@pytest.fixture(scope="module")
def bag(synthetic_log, robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    counts = export_mcap(synthetic_log, path, rate=50.0, robot=robot)
    by_topic = defaultdict(list)
    for m in mcap_ros2_reader.read_ros2_messages(path):
        by_topic[m.channel.topic].append(m)
    return counts, by_topic


def _q(o) -> np.ndarray:
    return np.array([o.w, o.x, o.y, o.z])


def _p(o) -> np.ndarray:
    return np.array([o.x, o.y, o.z])


def test_topics_types_and_counts(bag):
    counts, by_topic = bag
    assert set(by_topic) == set(TOPICS)
    for topic, kind in TOPICS.items():
        assert {m.schema.name for m in by_topic[topic]} == {kind}
        assert len(by_topic[topic]) == counts[topic]
        assert len(by_topic[topic]) == (1 if topic == "/tf_static" else len(TICKS)), topic


def test_stamps_are_the_simulated_time(bag, synthetic_log):
    _, by_topic = bag
    t = synthetic_log["t"][TICKS]
    for topic in ("/joint_states", "/tf", "/pliant/obstacles", "/pliant/reference"):
        ns = np.array([m.log_time_ns for m in by_topic[topic]])
        np.testing.assert_array_equal(ns, np.round(t * 1e9).astype(np.int64))
    js = by_topic["/joint_states"]
    stamps = np.array([m.ros_msg.header.stamp.sec + 1e-9 * m.ros_msg.header.stamp.nanosec for m in js])
    np.testing.assert_allclose(stamps, t, atol=1e-9)


def test_joint_states_are_the_logged_joints(bag, synthetic_log, robot):
    _, by_topic = bag
    js = [m.ros_msg for m in by_topic["/joint_states"]]
    assert js[0].name == list(robot.description.joint_names)
    np.testing.assert_array_equal([m.position for m in js], synthetic_log["q"][TICKS])
    np.testing.assert_array_equal([m.velocity for m in js], synthetic_log["dq"][TICKS])
    np.testing.assert_array_equal([m.effort for m in js], synthetic_log["tau_cmd"][TICKS])


def test_tf_chain_gives_the_flange_pose_of_the_forward_kinematics(bag, synthetic_log, robot):
    """world -> link 0 (static), link i-1 -> link i (dynamic), link 7 -> flange (static) compose to FK(q)."""
    _, by_topic = bag
    static = {tf.child_frame_id: tf for tf in by_topic["/tf_static"][0].ros_msg.transforms}
    assert static["iiwa_link_0"].header.frame_id == "world"
    assert static["iiwa_link_ee"].header.frame_id == "iiwa_link_7"

    def pose(tf):
        return quat_to_rotmat(_q(tf.transform.rotation)), _p(tf.transform.translation)

    for m, tick in zip(by_topic["/tf"], TICKS, strict=True):
        tfs = {tf.child_frame_id: tf for tf in m.ros_msg.transforms}
        assert set(tfs) == {f"iiwa_link_{i}" for i in range(1, 8)}
        R, p = pose(static["iiwa_link_0"])
        for child in [*(f"iiwa_link_{i}" for i in range(1, 8)), "iiwa_link_ee"]:
            tf = tfs.get(child, static.get(child))
            parent = "iiwa_link_6" if child == "iiwa_link_7" else None
            assert parent is None or tf.header.frame_id == parent
            Rl, pl = pose(tf)
            R, p = R @ Rl, p + R @ pl
        kin = robot.update(synthetic_log["q"][tick], np.zeros(7))
        np.testing.assert_allclose(p, kin.p, atol=1e-12)
        np.testing.assert_allclose(R, kin.R, atol=1e-12)


def test_obstacle_markers_are_the_logged_obstacles(bag, truth):
    _, by_topic = bag
    for m, tick in zip(by_topic["/pliant/obstacles"], TICKS, strict=True):
        markers = m.ros_msg.markers
        assert markers[0].action == msgs.MARKER_DELETEALL
        by_ns = defaultdict(list)
        for mk in markers[1:]:
            assert mk.header.frame_id == "world" and mk.action == msgs.MARKER_ADD
            by_ns[mk.ns].append(mk)
        spheres = sorted(by_ns["spheres"], key=lambda mk: mk.id)
        assert [mk.type for mk in spheres] == [msgs.MARKER_SPHERE] * 2
        np.testing.assert_allclose([_p(mk.pose.position) for mk in spheres], truth["sphere_centers"][tick], atol=0)
        np.testing.assert_allclose([mk.scale.x for mk in spheres], 2 * truth["sphere_radii"][tick], atol=0)
        rgba = [(mk.color.r, mk.color.g, mk.color.b, mk.color.a) for mk in spheres]
        np.testing.assert_allclose(rgba, [DETECTED_RGBA, UNDETECTED_RGBA], atol=1e-6)  # ball perceived, hand not
        (box,) = by_ns["boxes"]
        assert box.type == msgs.MARKER_CUBE
        np.testing.assert_allclose(_p(box.pose.position), truth["box_center"][tick])
        np.testing.assert_allclose(quat_to_rotmat(_q(box.pose.orientation)), truth["box_rotation"], atol=1e-12)
        np.testing.assert_allclose(_p(box.scale), 2 * truth["box_half_extents"])
        caps = sorted(by_ns["capsules"], key=lambda mk: mk.id)
        assert [mk.type for mk in caps] == [msgs.MARKER_CYLINDER, msgs.MARKER_SPHERE, msgs.MARKER_SPHERE]
        np.testing.assert_allclose(_p(caps[1].pose.position), truth["capsule_A"][tick])
        np.testing.assert_allclose(_p(caps[2].pose.position), truth["capsule_B"][tick])
        assert caps[0].scale.x == pytest.approx(2 * truth["capsule_radius"][tick])
        assert caps[0].scale.z == pytest.approx(0.8)


def test_robot_capsule_markers_are_the_capsule_cover(bag, synthetic_log, robot):
    _, by_topic = bag
    for m, tick in list(zip(by_topic["/pliant/robot_capsules"], TICKS, strict=True))[::10]:
        kin = robot.update(synthetic_log["q"][tick], np.zeros(7))
        A, B = kin.capsules.A, kin.capsules.B
        mk = sorted(m.ros_msg.markers, key=lambda x: x.id)
        assert len(mk) == 3 * len(A)
        cyl = mk[0::3]
        assert {x.type for x in cyl} == {msgs.MARKER_CYLINDER}
        np.testing.assert_allclose([_p(x.pose.position) for x in cyl], 0.5 * (A + B), atol=1e-12)
        np.testing.assert_allclose([x.scale.z for x in cyl], np.linalg.norm(B - A, axis=1), atol=1e-12)
        axes = np.array([quat_to_rotmat(_q(x.pose.orientation))[:, 2] for x in cyl])
        unit = (B - A) / np.linalg.norm(B - A, axis=1, keepdims=True)
        np.testing.assert_allclose(axes, unit, atol=1e-12)
        np.testing.assert_allclose([x.scale.x for x in cyl], 2 * robot.capsule_radius)
        np.testing.assert_allclose([_p(x.pose.position) for x in mk[1::3]], A, atol=1e-12)
        np.testing.assert_allclose([_p(x.pose.position) for x in mk[2::3]], B, atol=1e-12)


def test_reference_pose_is_y_and_Q_d(bag, synthetic_log):
    _, by_topic = bag
    ref = [m.ros_msg for m in by_topic["/pliant/reference"]]
    np.testing.assert_array_equal([_p(r.pose.position) for r in ref], synthetic_log["y"][TICKS])
    np.testing.assert_array_equal([_q(r.pose.orientation) for r in ref], synthetic_log["Q_d"][TICKS])
    assert {r.header.frame_id for r in ref} == {"world"}


def _generic_encoder(kind: str):
    short = kind.replace("/msg/", "/")
    return mcap_ros2_dynamic.serialize_dynamic(short, msgs.schema_text(kind))[short]


def _header(sec: int, ns: int, frame: str) -> dict:
    return {"stamp": {"sec": sec, "nanosec": ns}, "frame_id": frame}


_POSE = {"position": {"x": 0.1, "y": -2.0, "z": 3.5}, "orientation": {"x": 0.5, "y": -0.5, "z": 0.5, "w": 0.5}}
_MARKERS = [
    {"header": _header(0, 0, "world"), "action": 3},
    {
        "header": _header(3, 123, "world"),
        "ns": "spheres",
        "id": 7,
        "type": 2,
        "action": 0,
        "pose": _POSE,
        "scale": {"x": 0.2, "y": 0.2, "z": 0.2},
        "color": {"r": 0.25, "g": 0.5, "b": 0.75, "a": 1.0},
    },
    {  # the general tail: points and text
        "header": _header(1, 9, "a"),
        "ns": "odd",
        "id": -1,
        "type": 4,
        "pose": _POSE,
        "scale": {"x": 1.0, "y": 2.0, "z": 3.0},
        "color": {"r": 1.0, "g": 0.0, "b": 0.0, "a": 0.5},
        "points": [{"x": 1.0, "y": 2.0, "z": 3.0}, {"x": 4.0, "y": 5.0, "z": 6.0}],
        "text": "hello",
        "frame_locked": True,
    },
]


@pytest.mark.parametrize(
    ("kind", "encode", "message"),
    [
        (
            msgs.JOINT_STATE,
            cdr.joint_state,
            {
                "header": _header(5, 7, ""),
                "name": ["j1", "joint_two", "j3"],
                "position": [0.1, 0.2, 0.3],
                "velocity": [],
                "effort": [1.0, 2.0, 3.0],
            },
        ),
        (
            msgs.TF_MESSAGE,
            cdr.tf_message,
            {
                "transforms": [
                    {
                        "header": _header(1, 2, "world"),
                        "child_frame_id": "iiwa_link_0",
                        "transform": {"translation": _POSE["position"], "rotation": _POSE["orientation"]},
                    },
                    {
                        "header": _header(1, 2, "iiwa_link_0"),
                        "child_frame_id": "x",
                        "transform": {"translation": {"x": 0, "y": 0, "z": 1}, "rotation": _POSE["orientation"]},
                    },
                ]
            },
        ),
        (msgs.POSE_STAMPED, cdr.pose_stamped, {"header": _header(2, 3, "world"), "pose": _POSE}),
        (msgs.MARKER_ARRAY, cdr.marker_array, {"markers": _MARKERS}),
        (msgs.MARKER_ARRAY, cdr.marker_array, {"markers": []}),
    ],
)
def test_cdr_bytes_equal_the_generic_encoder(kind, encode, message):
    """The direct encoder writes the same bytes as mcap-ros2-support's schema-driven one."""
    assert encode(message) == _generic_encoder(kind)(message)
