"""Reading channels, static arrays and config values out of a :class:`~pliant.sim.log.RunLog`.

Every accessor returns ``None`` when the log lacks the data, so the metrics and figures built on them
work on any log. Also here: the JSON-ready base of the metric results (:class:`_Result`), shared by
:mod:`pliant.analysis.metrics` and :mod:`pliant.analysis.contact`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError
from pliant.sim.log import RunLog


class _Result:
    """Mixin: JSON-ready dict (numpy scalars/arrays to Python, non-finite floats to None)."""

    def to_dict(self) -> dict[str, Any]:
        return {f.name: _jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


def _jsonable(v: Any) -> Any:
    if isinstance(v, _Result):
        return v.to_dict()
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple | np.ndarray):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def channel(log: RunLog, name: str) -> FloatArray | None:
    """The channel ``name`` if it was logged and holds at least one finite value, else None."""
    x = log.channels.get(name)
    if x is None or x.size == 0 or not np.isfinite(x).any():
        return None
    return np.asarray(x, dtype=float)


def static(log: RunLog, name: str) -> FloatArray | None:
    """The static array ``name`` if present and non-empty, else None."""
    x = log.static.get(name)
    return None if x is None or np.size(x) == 0 else np.asarray(x, dtype=float)


def scenario_name(log: RunLog) -> str:
    """The scenario name from ``meta`` or ``config`` ("run" when neither has one)."""
    return str(log.meta.get("scenario") or log.config.get("scenario") or log.config.get("name") or "run")


def find_config(cfg: Any, key: str) -> Any:
    """The first value stored under ``key`` anywhere in a nested config (depth-first), or None."""
    if isinstance(cfg, dict):
        if key in cfg:
            return cfg[key]
        for v in cfg.values():
            found = find_config(v, key)
            if found is not None:
                return found
    return None


def tau0(log: RunLog) -> float | FloatArray:
    """Nominal time scaling τ0 [s]: ``meta["dmp_timing"]["tau0"]``, ``meta["tau0"]``, the config's ``tau0``, or min τ.

    A task of several movements stores one τ0 per DMP; then the result is per tick (T,), picked by the
    logged ``dmp_index``.
    """
    timing = log.meta.get("dmp_timing")
    value = timing.get("tau0") if isinstance(timing, dict) else None
    if value is None:
        value = log.meta.get("tau0", find_config(log.config, "tau0"))
    if value is None:
        ts = channel(log, "time_scale")
        if ts is None:
            raise ConfigError("tau0: expected meta['tau0'] or a logged 'time_scale' channel")
        value = float(np.nanmin(ts))
    if isinstance(value, list | tuple | np.ndarray):
        per_dmp = np.asarray(value, dtype=float)
        if per_dmp.size == 1:
            return float(per_dmp[0])
        idx = channel(log, "dmp_index")
        if idx is None:
            return float(per_dmp[0])
        return per_dmp[np.clip(np.nan_to_num(idx).astype(int), 0, per_dmp.size - 1)]
    return float(value)


def c_sig(log: RunLog) -> float:
    """Sigmoid centre c_sig [m] (eq. 4) the run used: ``meta["dmp_timing"]["c_sig"]``, else the config's ``c_sig``.

    Raises:
        ConfigError: The log holds neither (a default would judge a run by parameters it may not have used).
    """
    timing = log.meta.get("dmp_timing")
    value = timing.get("c_sig") if isinstance(timing, dict) else None
    if value is None:
        value = find_config(log.config, "c_sig")
    if value is None:
        raise ConfigError("c_sig: expected meta['dmp_timing']['c_sig'] or a 'c_sig' key in the log's config")
    return float(value)


def path_distance(points: FloatArray, path: FloatArray, k: int = 4) -> FloatArray:
    """Distance of each point (M, 3) to the polyline ``path`` (K, 3) [m].

    Exact point-to-segment distances over the segments adjacent to the ``k`` nearest vertices (k-d tree):
    never below the true distance, and equal to it unless the closest segment has none of the k nearest
    vertices as an endpoint.
    """
    path = np.asarray(path, dtype=float)
    pts = np.asarray(points, dtype=float)
    if len(path) == 1:
        return np.linalg.norm(pts - path[0], axis=1)
    k = min(k, len(path))
    from scipy.spatial import cKDTree  # lazy: keeps scipy out of the start-up

    _, idx = cKDTree(path).query(pts, k=k)
    idx = np.asarray(idx).reshape(len(pts), k)
    seg = np.concatenate([np.clip(idx - 1, 0, len(path) - 2), np.clip(idx, 0, len(path) - 2)], axis=1)
    a, b = path[seg], path[seg + 1]  # (M, 2k, 3)
    ab = b - a
    t = np.einsum("mkj,mkj->mk", pts[:, None] - a, ab) / np.maximum(np.einsum("mkj,mkj->mk", ab, ab), 1e-300)
    closest = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.linalg.norm(pts[:, None] - closest, axis=2).min(axis=1)
