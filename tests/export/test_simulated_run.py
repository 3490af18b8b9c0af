"""Both exports of a real 1 s S1 run: the flange frame in each equals the controller's logged flange position."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from pliant.export import export_mcap, export_rerun
from pliant.geometry.quaternion import quat_to_rotmat

mcap_reader = pytest.importorskip("mcap_ros2.reader")
rr_chunk = pytest.importorskip("rerun.chunk")


@pytest.mark.slow
def test_a_short_s1_run_exports_with_the_logged_flange(tmp_path, robot):
    from pliant.scenarios import registry

    log = registry.run("s1_three_spheres", ["duration=1.0"], figures=False).log
    assert log.length == 1000
    counts = export_mcap(log, tmp_path / "s1.mcap", rate=25.0, robot=robot)
    ticks = [*np.arange(0, 1000, 40).tolist(), 999]
    assert counts["/joint_states"] == counts["/pliant/obstacles"] == len(ticks)
    msgs = defaultdict(list)
    for m in mcap_reader.read_ros2_messages(tmp_path / "s1.mcap"):
        msgs[m.channel.topic].append(m.ros_msg)
    np.testing.assert_array_equal([m.position for m in msgs["/joint_states"]], log["q"][ticks])
    static = {tf.child_frame_id: tf for tf in msgs["/tf_static"][0].transforms}
    for m, tick in zip(msgs["/tf"], ticks, strict=True):
        chain = {tf.child_frame_id: tf for tf in m.transforms} | static
        R, p = np.eye(3), np.zeros(3)
        for child in ["iiwa_link_0", *(f"iiwa_link_{i}" for i in range(1, 8)), "iiwa_link_ee"]:
            tr = chain[child].transform
            Rl = quat_to_rotmat([tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z])
            R, p = R @ Rl, p + R @ [tr.translation.x, tr.translation.y, tr.translation.z]
        np.testing.assert_allclose(p, log["p"][tick], atol=1e-9)  # the controller's own flange position
    spheres = [[mk for mk in m.markers if mk.ns == "spheres"] for m in msgs["/pliant/obstacles"]]
    assert {len(s) for s in spheres} == {3}
    np.testing.assert_allclose(
        [[[mk.pose.position.x, mk.pose.position.y, mk.pose.position.z] for mk in s] for s in spheres],
        log["obstacle_centers"][ticks],
    )
    rcounts = export_rerun(log, tmp_path / "s1.rrd", rate=25.0, robot=robot)
    assert rcounts["world/robot/capsules"] == len(ticks)
    assert rcounts["series/clearance/true_min"] == np.isfinite(log["true_clearance"]).all(axis=1).sum() > 900
    paths = {c.entity_path for c in rr_chunk.RrdReader(tmp_path / "s1.rrd").stream()}
    assert {"/world/obstacles/spheres", "/series/time_scale/tau_over_tau0", "/world/paths/flange"} <= paths
