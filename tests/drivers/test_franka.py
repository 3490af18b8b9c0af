"""FrankaDriver against franka-sim (libfranka's real protocol on a loopback address): the reach with a crossing sphere,
the faults (NaN / over-limit torque, a reflex, a dead or hung simulator), and ``pliant drive``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("pylibfranka", reason='the driver tests need pylibfranka (pip install "pliant[franka]")')

from pliant import cli
from pliant.control.params import SafetyParams
from pliant.control.safety import SafetyLayer
from pliant.dmp.synthetic import min_jerk_demo
from pliant.drivers.drive import drive
from pliant.drivers.franka import FrankaDriver
from pliant.errors import ConfigError
from pliant.geometry.quaternion import rotmat_to_quat
from pliant.robot.model import RobotModel
from pliant.scenarios.build import build
from pliant.scenarios.registry import load_file

#: SCHED_FIFO priority of the tests' control loop as root, below the server's (chrt -f 10): franka-sim counts only
#: commands that arrive within their 1 ms cycle, which a SCHED_OTHER Python loop on a loaded 2-core machine misses
#: often enough to trip the 20-lost-cycles reflex (docs/decisions.md). 0 (no real-time) when not root.
CLIENT_PRIORITY = 5 if os.geteuid() == 0 else 0
#: franka-sim's initial arm pose (franka_sim.mujoco_franka_sim.ARM_INITIAL_Q) [rad].
SIM_Q0 = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785]
#: Joint PD for the fault tests [Nm/rad], [Nms/rad].
KP = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
KD = np.array([50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0])


@pytest.fixture(scope="module")
def fr3() -> RobotModel:
    return RobotModel("fr3")


def reach_task(folder: Path, fr3: RobotModel, duration: float = 7.0) -> Path:
    """A scenario YAML: a 5 s minimum-jerk reach of the flange +12 cm along y from SIM_Q0 (orientation held) and a
    sphere (r = 5 cm) on a conveyor along -x at 0.25 m/s that crosses under the path's midpoint at t = 2.5 s, 16 cm
    below it: on a collision course (pliant's own simulator, avoidance off: 9.8 mm true clearance) until it leaves
    the scene at 3.5 s. It starts outside the avoidance's influence distance (0.38 m): the first cycles of a motion,
    when the client's first ticks are slow, command no step."""
    kin = fr3.update(np.array(SIM_Q0), np.zeros(7))
    Q = rotmat_to_quat(kin.R)
    demo = min_jerk_demo(kin.p, kin.p + np.array([0.0, 0.12, 0.0]), Q, Q, duration=5.0, bump_offset=(0.0, 0.0, 0.0))
    demo.to_npz(folder / "reach.npz")
    start = (kin.p + np.array([0.25 * 2.5, 0.06, -0.16])).tolist()
    motion = {"type": "conveyor", "position": start, "velocity": [-0.25, 0.0, 0.0]}
    motion |= {"park_after": 3.5, "park_to": [2.0, -2.0, 1.0], "park_duration": 0.5}
    config = {
        "name": "fr3_driver_reach",
        "robot": "fr3",
        "duration": duration,
        "start_q": SIM_Q0,
        "task": [{"demo": str(folder / "reach.npz")}],
        "obstacles": [{"name": "ball", "radius": 0.05, "motion": motion}],
    }
    path = folder / "reach.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def connected(host: str, fr3: RobotModel, **kwargs: object) -> tuple[FrankaDriver, SafetyLayer]:
    """A driver in a torque motion, latching a safety layer of its own."""
    safety = SafetyLayer(SafetyParams(), fr3.effort_limit, 0.001, fr3.position_limits, fr3.velocity_limit)
    driver = FrankaDriver(host, fr3, safety=safety, realtime=CLIENT_PRIORITY, **kwargs)  # type: ignore[arg-type]
    driver.connect()
    driver.start()
    return driver, safety


def hold_cycles(driver: FrankaDriver, n: int, q_hold: np.ndarray | None = None) -> None:
    """``n`` cycles of a joint PD about ``q_hold`` (default: where the arm is), gravity through ``send``."""
    for _ in range(n):
        s = driver.read()
        if s is None:
            return
        q_hold = s.q.copy() if q_hold is None else q_hold
        driver.send(driver.gravity + KP * (q_hold - s.q) - KD * s.dq)


# -- the reach -------------------------------------------------------------------------------------
@pytest.mark.usefixtures("real_time_host")
def test_reach_past_a_crossing_sphere_through_the_driver(fresh_sim_server, fr3, tmp_path):
    """Must show (issue 11): a 5 s reach of >= 10 cm with a perceived sphere crossing the path ends within 1 cm of its
    goal with >= 0.05 m true clearance (pliant's distances from the measured q), no communication reflex, and a
    command success rate >= 0.9 as the simulator reports it."""
    setup = build(load_file(reach_task(tmp_path, fr3)))
    driver = FrankaDriver(fresh_sim_server.host, setup.robot, safety=setup.controller.safety, realtime=CLIENT_PRIORITY)
    with driver:
        driver.connect()
        result = drive(setup, driver)
    print(f"\nreach through FrankaDriver: {result.summary()}; missed {driver.stats.missed} robot messages")
    p = result.log["p"]
    assert np.linalg.norm(p[-1] - p[0]) >= 0.10  # a reach of >= 10 cm
    assert result.faults == []  # no reflex (communication or other) and no latch
    assert result.cycles >= 0.95 * 7000
    assert result.goal_error <= 0.01
    assert result.min_clearance >= 0.05
    assert result.min_clearance < 0.30  # the sphere did come close: the avoidance had work to do
    assert result.success_mean >= 0.9


# -- faults ----------------------------------------------------------------------------------------
@pytest.mark.usefixtures("real_time_host")
def test_a_nan_torque_never_reaches_libfranka_and_latches(franka_sim_server, fr3):
    driver, safety = connected(franka_sim_server.host, fr3)
    with driver:
        hold_cycles(driver, 200)
        s = driver.read()
        driver.send(np.full(7, np.nan))
        driver.read()
        sent = np.array(driver.franka_state.tau_J_d)  # what the robot got for the NaN request
        assert driver.fault and safety.fault and "non-finite" in driver.fault_reason
        assert np.all(np.isfinite(sent)) and np.abs(sent).max() <= 1.0  # the hold (-d dq at rest), not the NaN
        assert driver.franka_state.robot_mode == driver.plf.RobotMode.Move  # no communication reflex either
        # nothing resumes: the PD command that follows is replaced by the hold until the explicit reset
        q_off = s.q + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15])
        rejected = driver.stats.rejected
        hold_cycles(driver, 100, q_off)
        assert driver.stats.rejected - rejected >= 99
        assert abs(driver.franka_state.tau_J_d[6]) <= 0.5  # a PD toward q_off would command 7.5 Nm
        driver.reset()
        assert not driver.fault and not safety.fault
        driver.start()
        rejected, gap = driver.stats.rejected, abs(driver.state.q[6] - q_off[6])
        hold_cycles(driver, 300, q_off)
        assert not driver.fault and driver.stats.rejected == rejected  # commands go through again:
        assert abs(driver.state.q[6] - q_off[6]) < 0.5 * gap  # the wrist follows the PD


@pytest.mark.usefixtures("real_time_host")
def test_an_over_limit_torque_never_reaches_libfranka_and_latches(franka_sim_server, fr3):
    driver, safety = connected(franka_sim_server.host, fr3)
    with driver:
        hold_cycles(driver, 100)
        driver.read()
        tau = driver.gravity
        tau[1] += 200.0  # joint 2's limit is 87 Nm (libfranka itself does not clip: the sim would get 200 Nm)
        driver.send(tau)
        driver.read()
        assert driver.fault and safety.fault and "beyond the joint limits" in driver.fault_reason
        assert abs(driver.franka_state.tau_J_d[1]) <= 1.0
        hold_cycles(driver, 50)
        assert driver.franka_state.robot_mode == driver.plf.RobotMode.Move  # no tau_J_range reflex: never sent
        driver.reset()


@pytest.mark.usefixtures("real_time_host")
def test_a_torque_step_is_rate_limited_below_libfrankas_1000_nm_per_s(franka_sim_server, fr3):
    """A 5 Nm step on joint 1 (inside its limit) reaches the robot as <= 0.9 Nm per cycle (franka-sim, like the
    robot, aborts a step of more than 1 Nm per cycle with controller_torque_discontinuity), then arrives whole."""
    driver, _ = connected(franka_sim_server.host, fr3)
    with driver:
        hold_cycles(driver, 50)
        applied = []
        for _ in range(40):
            driver.read()
            driver.send(driver.gravity + np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))  # joint 1 free for 40 ms
            applied.append(driver.franka_state.tau_J_d[0])
        assert not driver.fault and driver.franka_state.robot_mode == driver.plf.RobotMode.Move
        assert np.abs(np.diff(applied)).max() <= 0.9 + 1e-5  # (franka-sim reports float32)
        assert applied[-1] > 4.0


@pytest.mark.usefixtures("real_time_host")
def test_a_libfranka_reflex_latches_until_an_explicit_reset(franka_sim_server, fr3):
    """A real ControlException: 11 Nm on joint 7 (inside its 12 Nm limit) spins the wrist past 2.62 rad/s and the
    simulator (motion limits enforced, as on the robot) aborts the motion with joint_velocity_violation."""
    driver, safety = connected(franka_sim_server.host, fr3)
    with driver:
        hold_cycles(driver, 50)
        for _ in range(2000):
            s = driver.read()
            if s is None:
                break
            driver.send(driver.gravity + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 11.0]))
        assert driver.fault and safety.fault
        assert "ControlException" in driver.fault_reason and "reflex" in driver.fault_reason
        assert driver.control is None  # the motion is over
        # nothing resumes: start() is refused while latched, reads still work (the robot in Reflex)
        driver.start()
        assert driver.control is None
        s = driver.read()
        assert s is not None and driver.franka_state.robot_mode == driver.plf.RobotMode.Reflex
        time.sleep(0.3)  # the simulator's idle hold stops the wrist
        driver.reset()
        assert not driver.fault and not safety.fault
        assert driver.franka_state is not None
        driver.start()
        hold_cycles(driver, 200)
        assert not driver.fault and driver.franka_state.robot_mode == driver.plf.RobotMode.Move


def kill_mid_motion(server, fr3: RobotModel) -> tuple[FrankaDriver, SafetyLayer]:
    """A driver holding the arm when ``server`` is SIGKILLed, after the read that found it dead."""
    driver, safety = connected(server.host, fr3)
    hold_cycles(driver, 300)
    threading.Timer(0.2, server.kill).start()
    hold_cycles(driver, 5000)  # returns at the first lost state
    return driver, safety


@pytest.mark.usefixtures("real_time_host")
def test_a_killed_simulator_latches_the_safety_layer(fresh_sim_server, fr3):
    driver, safety = kill_mid_motion(fresh_sim_server, fr3)
    with driver:
        latency = driver.stats.fault_wall - driver.stats.last_wall
        print(f"\nkilled simulator: latched {latency * 1e3:.1f} ms after the last state ({driver.fault_reason})")
        assert driver.read() is None and driver.fault and safety.fault
        assert "NetworkException" in driver.fault_reason
        assert 0.0 <= latency <= 1.5  # libfranka's UDP receive timeout (1 s)
        with pytest.raises(ConfigError, match=r"127\.0\.0"):
            driver.reset()  # nothing to reconnect to: the latch stays
        assert driver.fault and safety.fault


@pytest.mark.xfail(
    strict=True,
    reason="measured 1.01-1.03 s: pylibfranka holds the GIL inside readOnce(), so nothing in the process runs until "
    "libfranka's 1 s UDP timeout; see docs/decisions.md (FrankaDriver: dead robot)",
)
@pytest.mark.usefixtures("real_time_host")
def test_a_killed_simulator_latches_within_20_ms_of_the_last_state(fresh_sim_server, fr3):
    driver, _ = kill_mid_motion(fresh_sim_server, fr3)
    with driver:
        assert driver.stats.fault_wall - driver.stats.last_wall <= 0.020


@pytest.mark.skipif(os.geteuid() != 0, reason="pylibfranka raises the priority only as root")
def test_the_control_thread_is_not_left_at_sched_fifo_99(franka_sim_server, fr3):
    """As root, pylibfranka.Robot() puts the calling thread at SCHED_FIFO 99 (even with kIgnore); the driver puts it
    back to SCHED_OTHER, or to the priority asked for."""
    with FrankaDriver(franka_sim_server.host, fr3) as driver:
        driver.connect()
        driver.start()
        assert os.sched_getscheduler(0) == os.SCHED_OTHER
        driver.stop()
    with FrankaDriver(franka_sim_server.host, fr3, realtime=3) as driver:
        driver.connect()
        assert os.sched_getscheduler(0) == os.SCHED_FIFO and os.sched_getparam(0).sched_priority == 3
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def test_no_cyclic_garbage_collection_inside_a_motion(franka_sim_server, fr3):
    """In a test session a full collection took > 20 ms: 20 lost cycles, the communication reflex (the reach above
    fails that way without the pause). The driver pauses the collector for a motion and restores it after."""
    import gc

    assert gc.isenabled()
    driver, _ = connected(franka_sim_server.host, fr3)
    with driver:
        assert not gc.isenabled() and gc.get_freeze_count() > 0
        hold_cycles(driver, 20)
        driver.stop()
        assert gc.isenabled() and gc.get_freeze_count() == 0


# -- pliant drive ----------------------------------------------------------------------------------
@pytest.mark.usefixtures("real_time_host")
def test_pliant_drive_runs_a_task_on_the_simulator(franka_sim_server, fr3, tmp_path, capsys):
    """The command homes to the task's start_q (from wherever the session's arm is), runs 2 s of it, prints one line
    and writes the log."""
    task = reach_task(tmp_path, fr3)
    args = ["drive", "--robot", "fr3", "--host", franka_sim_server.host, str(task), "--duration", "2"]
    code = cli.main([*args, "--out", str(tmp_path / "out"), "--rt-priority", str(CLIENT_PRIORITY)])
    out = capsys.readouterr().out.strip().splitlines()
    assert code == 0, out
    assert len(out) == 1 and "cycles at" in out[0] and "success rate" in out[0] and "min clearance" in out[0]
    log = cli.load_log(tmp_path / "out")
    assert log.length >= 0.95 * 2000 and np.abs(log["q"][0] - SIM_Q0).max() < 0.02


#: ``python -m pliant.cli`` with a stack dump of every thread on SIGUSR1 (what a stuck drive was doing).
_CLI_WITH_STACK_DUMPS = (
    "import faulthandler, signal, sys; faulthandler.register(signal.SIGUSR1, all_threads=True); "
    "from pliant.cli import main; sys.exit(main(sys.argv[1:]))"
)


@pytest.mark.usefixtures("real_time_host")
def test_ctrl_c_ends_pliant_drive_cleanly(franka_sim_server, fr3, tmp_path):
    """SIGINT mid-task: the motion ends with motion_finished (the robot is back in Idle, not in Reflex), the summary
    line says so, exit code 130, no traceback; also when the process was started with SIGINT ignored, as a shell
    starts a background job (pliant drive restores the handler: without it the signal was lost, docs/decisions.md)."""
    task = reach_task(tmp_path, fr3)
    cmd = [sys.executable, "-c", _CLI_WITH_STACK_DUMPS, "drive", "--robot", "fr3", "--host", franka_sim_server.host]
    cmd += [str(task)]
    cmd += ["--duration", "60", "--rt-priority", str(CLIENT_PRIORITY)]
    ignore_sigint = lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)  # noqa: E731 - a background job's start
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=ignore_sigint)
    try:
        assert proc.stderr is not None
        started = proc.stderr.readline()  # "pliant drive: ... running for 60 s (Ctrl-C stops)"
        assert "running for" in started, started
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:  # say what the process was doing, and whether it ends by itself
            proc.send_signal(signal.SIGUSR1)  # the Python stacks of all threads, on stderr
            try:
                out, err = proc.communicate(timeout=45)
                what = f"it exited by itself later (code {proc.returncode}): the SIGINT was lost"
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
                what = "killed 75 s after SIGINT"
            raise AssertionError(f"no exit 30 s after SIGINT, {what}: stdout={out!r}, stderr={err[-5000:]!r}") from None
    finally:
        proc.kill()
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err and "interrupted" in out and len(out.strip().splitlines()) == 1
    with FrankaDriver(franka_sim_server.host, fr3) as driver:
        driver.connect()
        assert driver.franka_state.robot_mode == driver.plf.RobotMode.Idle


@pytest.mark.parametrize("host", ["127.0.0.254", "no such host!"])
def test_pliant_drive_on_an_unreachable_host_is_one_line_and_exit_2(host, fr3, tmp_path, capsys):
    code = cli.main(["drive", "--robot", "fr3", "--host", host, str(reach_task(tmp_path, fr3))])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and host in err[0]


def test_pliant_drive_without_pylibfranka_is_one_line_and_exit_2(monkeypatch, fr3, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "pylibfranka", None)  # import pylibfranka -> ImportError
    code = cli.main(["drive", "--robot", "fr3", "--host", "127.0.0.1", str(reach_task(tmp_path, fr3))])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "pliant[franka]" in err[0]


def test_the_generated_mjcf_compiles_in_the_simulators_mujoco(sim_env):
    """The MJCF is written with pliant's MuJoCo and read by franka-sim's (3.2): pliant's joint names, armature on
    every joint, no geoms (no meshes)."""
    probe = (
        "import mujoco, sys; m = mujoco.MjModel.from_xml_path(sys.argv[1]); "
        "print(mujoco.__version__, m.njnt, m.ngeom, min(m.dof_armature), max(m.dof_armature), "
        "mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, 'fr3_link7') >= 0, "
        "[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)])"
    )
    run = subprocess.run([str(sim_env.python), "-c", probe, str(sim_env.mjcf)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    version, njnt, ngeom, arm_lo, arm_hi, link7, *names = run.stdout.split(maxsplit=6)
    assert version.startswith("3.2") and njnt == "7" and ngeom == "0" and link7 == "True"
    assert float(arm_lo) == float(arm_hi) == 0.195
    assert all(f"fr3_joint{i}" in names[0] for i in range(1, 8))
