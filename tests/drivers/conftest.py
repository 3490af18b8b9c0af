"""franka-sim servers for the driver tests: the simulator's own venv (created once and cached), pliant's FR3 as a
mesh-free MJCF, and servers on free loopback addresses, stopped by their PID.

The first run creates the venv (``pip install franka-sim``, ~25 s, PyPI); later runs reuse it
(``$PLIANT_FRANKA_SIM_VENV`` or ``~/.cache/pliant/franka-sim-<version>/venv``). franka-sim's reflexes are on
(``FRANKA_SIM_ENFORCE_*``), as on the robot.
"""

from __future__ import annotations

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


@pytest.fixture(scope="session")
def franka_sim_server(sim_env: SimEnv) -> Iterator[franka_sim.SimServer]:
    """One server for the session (its arm stays where the last test left it)."""
    server = sim_env.server(enforce=True).start()
    yield server
    server.stop()


@pytest.fixture
def fresh_sim_server(sim_env: SimEnv) -> Iterator[franka_sim.SimServer]:
    """A server of its own, at the simulator's initial pose (a test that kills it, or needs a known start)."""
    server = sim_env.server(enforce=True).start()
    yield server
    server.stop()
