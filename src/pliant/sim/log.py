"""Run logs: preallocated arrays of every per-tick signal, saved to / loaded from HDF5 with the run's config.

A log is plain arrays and JSON: it knows no controller type, so reading a saved run and drawing its figures
imports neither the controller, Pinocchio nor numba. What one control tick writes into it is the closed loop's
business (:func:`pliant.sim.loop.record_tick`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError

#: name -> shape of one sample: the signals of one control tick that every figure and check needs
#: (written by :func:`pliant.sim.loop.record_tick`)
CHANNELS: dict[str, tuple[int, ...]] = {
    "t": (),
    "q": (7,),
    "dq": (7,),
    "tau_cmd": (7,),
    "tau_gravity": (7,),
    "tau_task": (7,),
    "tau_null": (7,),
    "p": (3,),
    "Q": (4,),
    "y": (3,),
    "dy": (3,),
    "Q_d": (4,),
    "e_p": (3,),
    "e_o": (3,),
    "time_scale": (),
    "phase": (),
    "m": (),
    "d_min": (),
    "capsule_min_distance": (6,),
    "dq_obs": (7,),
    "v_obs": (6,),
    "flags": (),
    "dmp_index": (),
    "dropped": (),
    "goal": (3,),
    "push_force": (3,),
}


@dataclass
class RunLog:
    """Signals over time (``channels[name]`` has shape (T, *sample)) plus extra channels and the config.

    Attributes:
        channels: The recorded arrays, trimmed to the recorded length by :meth:`finish`.
        config: The run's full configuration (stored in the HDF5 file as JSON).
        meta: Scalar results or facts about the run (warnings, wall time, ...).
        static: Arrays that are not time series (e.g. the demonstrated path ``demo_p`` (K, 3)).
        length: Number of recorded ticks.
    """

    channels: dict[str, FloatArray]
    config: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    static: dict[str, FloatArray] = field(default_factory=dict)
    length: int = 0

    @classmethod
    def allocate(cls, n_ticks: int, extra: dict[str, tuple[int, ...]] | None = None) -> RunLog:
        """Preallocate ``n_ticks`` samples (NaN-filled) of every channel in ``CHANNELS`` and ``extra``."""
        shapes = {**CHANNELS, **(extra or {})}
        return cls({k: np.full((n_ticks, *s), np.nan) for k, s in shapes.items()})

    def finish(self) -> RunLog:
        """Trim every channel to the recorded length."""
        for k, v in self.channels.items():
            self.channels[k] = v[: self.length]
        return self

    def __getitem__(self, name: str) -> FloatArray:
        try:
            return self.channels[name]
        except KeyError:
            raise ConfigError(f"unknown log channel {name!r}; expected one of {sorted(self.channels)}") from None

    # -- HDF5 ----------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the log to an HDF5 file (channels as datasets, config and meta as JSON attributes)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(path, "w") as f:
            grp = f.create_group("channels")
            for k, v in self.channels.items():
                grp.create_dataset(k, data=v[: self.length], compression="gzip", compression_opts=4)
            st = f.create_group("static")
            for k, v in self.static.items():
                st.create_dataset(k, data=np.asarray(v))
            f.attrs["config"] = json.dumps(self.config, default=_json_default)
            f.attrs["meta"] = json.dumps(self.meta, default=_json_default)
        return path

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"log file not found: expected an HDF5 file at {path}")
        with h5py.File(path, "r") as f:
            channels = {k: np.asarray(v) for k, v in f["channels"].items()}
            static = {k: np.asarray(v) for k, v in f["static"].items()} if "static" in f else {}
            config = json.loads(f.attrs["config"])
            meta = json.loads(f.attrs["meta"])
        length = len(channels["t"]) if "t" in channels else 0
        return cls(channels, config, meta, static, length)


def _json_default(obj: object) -> object:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot store {type(obj).__name__} in a log config")
