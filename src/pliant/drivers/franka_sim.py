"""franka-sim, the protocol-level FR3 simulator, as a separate program on its own loopback address.

franka-sim 1.1.7 serves a MuJoCo FR3 behind libfranka's network protocol (TCP 1337 + UDP state stream, 1 kHz).
It pins ``numpy==1.26.4`` and ``mujoco<3.3``, which conflict with pliant's own MuJoCo, so it runs from its own
virtual environment (:func:`sim_python` creates and caches it) as a subprocess (:class:`SimServer`). Its port is
fixed, so every server binds its own address ``127.0.0.x`` (:func:`free_loopback_host`) through the embedded
``FrankaSimServer(host=...)`` (the CLI binds ``0.0.0.0``). The simulated arm is an MJCF that pliant generates from
its own FR3 URDF (:func:`write_mjcf`): no meshes, armature on every joint (without it the simulator's idle position
hold is unstable, joint 7 spins up). Nothing here needs network access except the one ``pip install``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from pliant.errors import ConfigError, ModelError

#: The simulator version the launcher, the MJCF recipe and the tests were checked with.
SIM_VERSION = "1.1.7"
#: libfranka's fixed command port.
COMMAND_PORT = 1337
#: Rotor inertia written on every joint of the simulated arm [kg m^2] (the Menagerie fr3v2 default).
SIM_ARMATURE = 0.195
#: Environment variables of franka-sim's reflex enforcement (off by default in the simulator).
ENFORCE_ENV = ("FRANKA_SIM_ENFORCE_MOTION_LIMITS", "FRANKA_SIM_ENFORCE_COMM_CONSTRAINTS")

#: The embedded server, run under the simulator's interpreter: argv[1] = host, argv[2] = the launching process (the
#: server stops when that one dies). SIGINT must be the default handler
#: (a shell that starts it in the background may leave SIGINT ignored); logging at WARNING (INFO logs every second).
_LAUNCHER = """
import logging, os, signal, sys, threading, time
signal.signal(signal.SIGINT, signal.default_int_handler)
signal.signal(signal.SIGTERM, signal.default_int_handler)
logging.basicConfig(level=logging.WARNING)
logging.getLogger().setLevel(logging.WARNING)
def orphaned(parent=int(sys.argv[2])):  # the launching process died (a killed pytest): stop, free the address
    while os.getppid() == parent:
        time.sleep(0.5)
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=orphaned, daemon=True).start()
from franka_sim import FrankaSimServer
server = FrankaSimServer(host=sys.argv[1], port=1337, enable_gripper=False, physics="mujoco")
try:
    server.start()
except KeyboardInterrupt:
    pass
finally:
    server.stop()
"""


def default_venv() -> Path:
    """``$PLIANT_FRANKA_SIM_VENV``, else ``~/.cache/pliant/franka-sim-<version>/venv``."""
    env = os.environ.get("PLIANT_FRANKA_SIM_VENV")
    if env:
        return Path(env)
    return Path.home() / ".cache" / "pliant" / f"franka-sim-{SIM_VERSION}" / "venv"


def sim_python(venv: str | Path | None = None, *, create: bool = True) -> Path:
    """The simulator venv's interpreter; created (``python -m venv`` + ``pip install franka-sim``) when missing.

    A lock file serialises two processes that create it at once (two pytest workers).

    Raises:
        ConfigError: the venv is missing and ``create`` is false, or creating it failed (pip's last line).
    """
    root = Path(venv) if venv is not None else default_venv()
    python = root / "bin" / "python"
    if _sim_ready(python):
        return python
    if not create:
        raise ConfigError(f"franka-sim venv: expected franka-sim {SIM_VERSION} under {root}, found none")
    import fcntl

    root.parent.mkdir(parents=True, exist_ok=True)
    with open(root.parent / ".venv.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if _sim_ready(python):
            return python
        base = getattr(sys, "_base_executable", sys.executable)
        steps = (
            [base, "-m", "venv", "--clear", str(root)],
            [str(python), "-m", "pip", "install", "-q", f"franka-sim=={SIM_VERSION}"],
        )
        for cmd in steps:
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode != 0:
                last = (run.stderr.strip() or run.stdout.strip() or "no output").splitlines()[-1]
                raise ConfigError(f"franka-sim venv: `{' '.join(cmd[:4])} ...` failed ({run.returncode}): {last}")
    return python


def _sim_ready(python: Path) -> bool:
    if not python.is_file():
        return False
    site = list((python.parent.parent / "lib").glob(f"python*/site-packages/franka_sim-{SIM_VERSION}.dist-info"))
    return bool(site)


def bundled_urdf(python: Path) -> Path:
    """franka-sim's own FR3 URDF (what it serves to libfranka), under the simulator venv of ``python``."""
    found = list((python.parent.parent / "lib").glob("python*/site-packages/franka_sim/models/fr3.urdf"))
    if not found:
        raise ModelError(f"franka-sim's fr3.urdf: expected it in the venv of {python}, found none")
    return found[0]


def pliant_fr3_urdf() -> Path | None:
    """pliant's own FR3 URDF (``robot/assets/fr3.urdf``), or ``None`` when this checkout has none."""
    from importlib import resources

    path = Path(str(resources.files("pliant.robot") / "assets" / "fr3.urdf"))
    return path if path.is_file() else None


def write_mjcf(out: str | Path, urdf: str | Path, armature: float = SIM_ARMATURE) -> Path:
    """The simulator's mesh-free MJCF of a 7-joint FR3 URDF (:func:`pliant.sim.franka_mjcf.write_mjcf`)."""
    from pliant.sim.franka_mjcf import write_mjcf as write

    return write(out, urdf, armature)


def free_loopback_host(first: int = 2, last: int = 254) -> str:
    """A loopback address ``127.0.0.x`` whose port 1337 is free now (checked by binding it).

    Raises:
        ConfigError: none between ``127.0.0.<first>`` and ``127.0.0.<last>``.
    """
    for x in range(first, last + 1):
        host = f"127.0.0.{x}"
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            try:
                s.bind((host, COMMAND_PORT))
            except OSError:
                continue
        return host
    raise ConfigError(f"loopback: expected a free 127.0.0.x:{COMMAND_PORT} for x in {first}..{last}, found none")


class SimServer:
    """One franka-sim server process on ``host``:1337, started by :meth:`start`, stopped by its PID.

    Args:
        python: The simulator venv's interpreter (:func:`sim_python`).
        mjcf: The arm model (:func:`write_mjcf`), passed as ``$FR3_MJCF``.
        host: Loopback address; a free one when ``None``.
        enforce: Turn on franka-sim's reflexes (motion limits, communication constraints), as on the robot.
        realtime: Run the server at ``chrt -f 10`` (true 1 kHz on a loaded machine); ``None``: when root and
            ``chrt`` exists. Otherwise it runs at normal priority (0.6-0.9 kHz measured on a loaded 2-core host).
    """

    def __init__(
        self,
        python: str | Path,
        mjcf: str | Path,
        host: str | None = None,
        *,
        enforce: bool = True,
        realtime: bool | None = None,
    ) -> None:
        self.python = Path(python)
        self.mjcf = Path(mjcf)
        self.host = host or free_loopback_host()
        self.enforce = enforce
        if realtime is None:
            realtime = os.geteuid() == 0 and shutil.which("chrt") is not None
        self.realtime = realtime
        self.process: subprocess.Popen[bytes] | None = None
        #: The server's stderr (its WARNING log), beside the MJCF.
        self.log_path = self.mjcf.parent / f"franka-sim-{self.host}.log"
        #: Seconds from launch to the first state read back (set by :meth:`start`).
        self.startup_s = float("nan")

    @property
    def pid(self) -> int:
        assert self.process is not None, "SimServer: not started"
        return self.process.pid

    def start(self, timeout: float = 30.0) -> SimServer:
        """Launch the server and wait until libfranka reads a state from it.

        Raises:
            ConfigError: the process exited, or no state arrived within ``timeout`` [s] (its last log line).
        """
        env = dict(os.environ, FR3_MJCF=str(self.mjcf), PYTHONUNBUFFERED="1")
        for name in ENFORCE_ENV:
            env[name] = "1" if self.enforce else "0"
        cmd = [str(self.python), "-c", _LAUNCHER, self.host, str(os.getpid())]
        if self.realtime:
            cmd = ["chrt", "-f", "10", *cmd]
        t0 = time.monotonic()
        with open(self.log_path, "wb") as log:  # a file, not a pipe: a full pipe would block the server
            self.process = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=log, stderr=subprocess.STDOUT)
        from pliant.drivers.libfranka import probe

        while True:
            if self.process.poll() is not None:
                lines = self.log_tail() or ["no output"]
                raise ConfigError(f"franka-sim on {self.host}: exited with {self.process.returncode}: {lines[-1]}")
            if probe(self.host):
                self.startup_s = time.monotonic() - t0
                return self
            if time.monotonic() - t0 > timeout:
                self.stop()
                raise ConfigError(f"franka-sim on {self.host}: expected a robot state within {timeout} s, got none")
            time.sleep(0.05)

    def kill(self) -> None:
        """SIGKILL the whole process group at once (a simulator that dies mid-motion)."""
        if self.process is not None and self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()

    def stop(self, grace: float = 3.0) -> None:
        """SIGINT the process group, then SIGKILL after ``grace`` [s]; idempotent."""
        proc = self.process
        if proc is None or proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGCONT)  # a stopped server would not see the SIGINT
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            self.kill()

    def log_tail(self, n: int = 20) -> list[str]:
        """The last ``n`` lines of the server's log."""
        try:
            return self.log_path.read_text(errors="replace").strip().splitlines()[-n:]
        except OSError:
            return []

    def __enter__(self) -> SimServer:
        return self.start() if self.process is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
