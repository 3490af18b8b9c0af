"""The scenario registry: one module per paper experiment, each with a YAML config and a report."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

from pliant.errors import ScenarioError
from pliant.scenarios import s1_three_spheres, s2_elbow, s3_push, s4_assembly
from pliant.scenarios.config import Checks, ScenarioConfig, apply_overrides, config_path, load_yaml, validate
from pliant.sim.log import RunLog

if TYPE_CHECKING:
    from pliant.scenarios.build import ScenarioSetup

_MODULES: dict[str, ModuleType] = {m.NAME: m for m in (s1_three_spheres, s2_elbow, s3_push, s4_assembly)}


def names() -> list[str]:
    """Registered scenario names."""
    return list(_MODULES)


def module(name: str) -> ModuleType:
    """The scenario's module (``NAME``, ``TITLE``, ``NEEDS_FREE_RUN``, ``Checks``, ``report``)."""
    try:
        return _MODULES[name]
    except KeyError:
        raise ScenarioError(f"unknown scenario {name!r}; expected one of {names()}") from None


def checks_model(name: str) -> type[Checks]:
    """The scenario's typed :class:`~pliant.scenarios.config.Checks` model (its thresholds with units)."""
    model: type[Checks] = module(name).Checks
    return model


def default_config(name: str) -> dict[str, Any]:
    """The scenario's shipped YAML config as a mapping."""
    module(name)
    return load_yaml(config_path(name))


def load(name: str, overrides: Sequence[str] = ()) -> ScenarioConfig:
    """The validated config of ``name`` with ``key.sub=value`` overrides applied."""
    return validate(apply_overrides(default_config(name), list(overrides)), checks_model(name))


@dataclass
class ScenarioResult:
    """A finished run: the log, its report, the built setup, and the obstacle-free reference run if any."""

    log: RunLog
    report: dict[str, Any]
    setup: ScenarioSetup
    free: RunLog | None = None
    files: list[Path] = field(default_factory=list)


def run(
    name: str,
    overrides: Sequence[str] = (),
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    figures: bool = True,
    video: bool = False,
    free: RunLog | None = None,
) -> ScenarioResult:
    """Run a registered scenario; with ``out_dir``, write ``log.h5``, ``report.json``, figures and a video.

    Scenarios that compare with an obstacle-free run (``NEEDS_FREE_RUN``) make one first, unless ``free``
    passes one in (variants that differ only in obstacle handling can share it).
    """
    from pliant.scenarios.runner import run_config

    mod = module(name)
    config = load(name, overrides)
    if mod.NEEDS_FREE_RUN and free is None:
        free_cfg = config.model_copy(update={"obstacles": [], "human": None, "pushes": []})
        free, _ = run_config(free_cfg, progress=progress)
    log, setup = run_config(config, progress=progress)
    if free is not None:
        log.static["reference_free_p"] = free["p"]
        log.static["reference_free_elbow"] = free["elbow"]
    report = mod.report(log, free)
    log.meta["report"] = report
    result = ScenarioResult(log, report, setup, free)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result.files.append(log.save(out / "log.h5"))
        path = out / "report.json"
        path.write_text(json.dumps(report, indent=2, default=float))
        result.files.append(path)
        if figures:
            from pliant.analysis.figures import save_figures

            result.files += save_figures(log, out / "figures")
        if video:
            from pliant.sim.video import replay_log

            opts = config.video
            result.files.append(
                replay_log(setup.model, log, out / "video.mp4", fps=opts.fps, camera=opts.camera, progress=progress)
            )
    return result
