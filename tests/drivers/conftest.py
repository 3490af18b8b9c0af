"""franka-sim servers for the driver tests: the simulator's own venv (created once and cached), pliant's FR3 as a
mesh-free MJCF, and servers on free loopback addresses, stopped by their PID.

The first run creates the venv (``pip install franka-sim``, ~25 s, PyPI); later runs reuse it
(``$PLIANT_FRANKA_SIM_VENV`` or ``~/.cache/pliant/franka-sim-<version>/venv``). franka-sim's reflexes are on
(``FRANKA_SIM_ENFORCE_*``), as on the robot.

Before the first server of the session, a probe measures whether franka-sim keeps real time on this host
(:func:`sim_speed`); the tests that run a torque motion ask for :func:`real_time_host`, which skips them, with the
measured numbers, where it does not (``PLIANT_REQUIRE_REAL_TIME=1`` makes that a failure instead).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from pliant.drivers import franka_sim


@dataclass(frozen=True)
class SimEnv:
    """The simulator's interpreter and the arm model it simulates."""

    python: Path
    mjcf: Path

    def server(self, **kwargs: object) -> franka_sim.SimServer:
        return franka_sim.SimServer(self.python, self.mjcf, **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="session")
def sim_env(tmp_path_factory: pytest.TempPathFactory) -> SimEnv:
    python = franka_sim.sim_python()
    urdf = franka_sim.pliant_fr3_urdf()
    assert urdf is not None, "pliant's FR3 URDF (robot/assets/fr3.urdf) is missing"
    mjcf = franka_sim.write_mjcf(tmp_path_factory.mktemp("franka_sim") / "fr3_nomesh.xml", urdf)
    return SimEnv(python, mjcf)


#: Robot time over wall time that franka-sim must keep under a client that only reads and sends gravity, for the
#: tests that run a torque motion longer than a few cycles (they rely on libfranka's 1 kHz: lost cycles end a motion
#: in a communication reflex; docs/decisions.md, "The driver tests need a host that runs franka-sim in real time"):
#: a robot's control PC keeps 1.0; a slow shared host may not, whatever the client does.
MIN_SIM_SPEED = 0.95
#: The probe: windows of this many cycles, the best one counts (one window is noisy on a shared host).
PROBE_WINDOWS, PROBE_CYCLES = 3, 1000


@pytest.fixture(scope="session")
def sim_speed(sim_env: SimEnv) -> tuple[float, str]:
    """(robot time / wall time, what was measured): the best of ``PROBE_WINDOWS`` windows of ``PROBE_CYCLES``
    gravity-only cycles through FrankaDriver, on a server of its own (reflexes off: the probe measures the
    simulator's clock) at the tests' client priority, before any other server runs.

    A motion that does not run at all (no state, a latch) is a broken driver, not a slow host: it fails.
    """
    pytest.importorskip("pylibfranka", reason='the driver tests need pylibfranka (pip install "pliant[franka]")')
    from pliant.drivers.franka import FrankaDriver
    from pliant.robot.model import RobotModel

    server = sim_env.server(enforce=False).start()
    speeds: list[float] = []
    try:
        priority = 5 if os.geteuid() == 0 else 0  # test_franka.CLIENT_PRIORITY
        with FrankaDriver(server.host, RobotModel("fr3"), realtime=priority) as driver:
            driver.connect()
            driver.start()
            for _ in range(PROBE_WINDOWS):
                t0 = w0 = None
                for _ in range(PROBE_CYCLES):
                    s = driver.read()
                    if s is None or driver.fault:
                        pytest.fail(f"the probe's gravity-only motion did not run: {driver.fault_reason or 'no state'}")
                    if t0 is None:
                        t0, w0 = s.t, time.monotonic()
                    driver.send(driver.gravity)
                assert t0 is not None and w0 is not None
                speeds.append((s.t - t0) / (time.monotonic() - w0))
            cycles, rate = driver.stats.cycles, driver.stats.rate_hz
    finally:
        server.stop()
    speed = max(speeds)
    shown = ", ".join(f"{v:.2f}" for v in speeds)
    return speed, f"{cycles} cycles at {rate:.0f} Hz, the simulator at {shown}x real time"


@pytest.fixture
def real_time_host(sim_speed: tuple[float, str]) -> None:
    """Skip, saying what was measured, where franka-sim cannot keep real time (a 1 kHz requirement says nothing
    there); fail instead with ``PLIANT_REQUIRE_REAL_TIME=1`` (a host that must be able to)."""
    speed, what = sim_speed
    if speed < MIN_SIM_SPEED:
        why = f"franka-sim does not keep real time on this host with a gravity-only client ({what} < {MIN_SIM_SPEED})"
        if os.environ.get("PLIANT_REQUIRE_REAL_TIME") == "1":
            pytest.fail(why)
        pytest.skip(why)


@pytest.fixture(scope="session")
def franka_sim_server(sim_env: SimEnv, sim_speed: tuple[float, str]) -> Iterator[franka_sim.SimServer]:
    """One server for the session (its arm stays where the last test left it); ``sim_speed`` first: the probe runs
    before any server."""
    server = sim_env.server(enforce=True).start()
    yield server
    server.stop()


@pytest.fixture
def fresh_sim_server(sim_env: SimEnv, sim_speed: tuple[float, str]) -> Iterator[franka_sim.SimServer]:
    """A server of its own, at the simulator's initial pose (a test that kills it, or needs a known start); the probe
    first, as above."""
    server = sim_env.server(enforce=True).start()
    yield server
    server.stop()
