"""The scenario registry: one module per paper experiment, each with a YAML config and a report; scenario files.

A scenario is a shipped name (``s1_three_spheres``) or the path of a YAML file of the same schema
(docs/scenarios.md). :func:`load` validates either, :func:`run` runs either; ``run_file`` is the one-call
route for a file: ``registry.run_file("my_cell.yaml", ["duration=5"], out_dir="runs/my_cell")``.
"""

from __future__ import annotations

import json
import tempfile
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

_PAPER = (s1_three_spheres, s2_elbow, s3_push, s4_assembly)

#: Robots besides the iiwa14 whose variants of the paper's scenarios ship as ``configs/<scenario>_<robot>.yaml``:
#: the same experiment and report, with demonstrations and obstacle placements that fit that robot.
ROBOT_VARIANTS = ("fr3",)

_MODULES: dict[str, ModuleType] = {m.NAME: m for m in _PAPER}
_MODULES.update({f"{m.NAME}_{r}": m for m in _PAPER for r in ROBOT_VARIANTS if config_path(f"{m.NAME}_{r}").is_file()})


def names() -> list[str]:
    """Registered scenario names (the paper's four, then their variants for other robots)."""
    return list(_MODULES)


def module(name: str) -> ModuleType:
    """The scenario's module (``NAME``, ``TITLE``, ``NEEDS_FREE_RUN``, ``Checks``, ``report``)."""
    try:
        return _MODULES[name]
    except KeyError:
        raise ScenarioError(
            f"unknown scenario {name!r}; expected one of {names()} or a path to a .yaml scenario file"
        ) from None


def checks_model(name: str) -> type[Checks]:
    """The scenario's typed :class:`~pliant.scenarios.config.Checks` model (its thresholds with units)."""
    model: type[Checks] = module(name).Checks
    return model


def default_config(name: str) -> dict[str, Any]:
    """The scenario's shipped YAML config as a mapping."""
    module(name)
    return load_yaml(config_path(name))


#: Suffixes of a scenario file.
YAML_SUFFIXES = (".yaml", ".yml")


def is_name(spec: str | Path) -> bool:
    """Whether ``spec`` names a shipped scenario: no ``.yaml``/``.yml`` suffix and no path separator.

    Anything else (``my_cell.yaml``, ``cells/a``, a :class:`~pathlib.Path`) is a path to a scenario file.
    """
    if isinstance(spec, Path):
        return False
    text = str(spec)
    return not text.lower().endswith(YAML_SUFFIXES) and "/" not in text and "\\" not in text


def config_data(spec: str | Path) -> dict[str, Any]:
    """The unvalidated mapping of a shipped scenario (by name) or of a scenario file (by path).

    A relative ``task.*.demo`` of a file that exists next to it is made absolute (it wins over a shipped
    demonstration of the same name), so a scenario folder can carry its own demonstrations; a relative ``robot``
    file is taken relative to the scenario file.
    """
    if is_name(spec):
        return default_config(str(spec))
    path = Path(spec)
    data = load_yaml(path)
    for movement in data.get("task") or []:
        demo = movement.get("demo") if isinstance(movement, dict) else None
        if isinstance(demo, str) and not Path(demo).is_absolute():
            beside = path.parent / demo
            if beside.is_file():
                movement["demo"] = str(beside.resolve())
    robot = data.get("robot")
    if isinstance(robot, str) and robot.lower().endswith((".yaml", ".yml", ".urdf")) and not Path(robot).is_absolute():
        data["robot"] = str((path.parent / robot).resolve())
    return data


def load(spec: str | Path, overrides: Sequence[str] = ()) -> ScenarioConfig:
    """The validated config of a shipped scenario (``spec`` a name) or a scenario file (a path).

    ``key.sub=value`` overrides are applied first. The ``checks`` model is the registered scenario's whose
    ``name`` the config carries, else the base :class:`~pliant.scenarios.config.Checks`.

    Raises:
        ScenarioError: an unknown name, an unreadable or invalid file, a bad override or key.
    """
    return validate(apply_overrides(config_data(spec), list(overrides)))


def load_file(path: str | Path, overrides: Sequence[str] = ()) -> ScenarioConfig:
    """The validated config of a scenario file (:func:`load` of a path)."""
    return load(Path(path), overrides)


def report_module(config: ScenarioConfig) -> ModuleType:
    """The module whose ``report`` checks ``config``: the registered scenario of its name, else :mod:`.user`."""
    from pliant.scenarios import user

    return _MODULES.get(config.name, user)


def check_out_dir(path: str | Path) -> Path:
    """Create the output folder ``path`` (if needed) and check that files can be written in it.

    Called before a run simulates, so an unusable folder fails at once, not after the simulation.

    Raises:
        ScenarioError: a file is in the way, or the folder cannot be created or written to.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"output folder {out}: expected a folder, found a file in the way")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ScenarioError(f"output folder {out}: cannot write there ({reason})") from None
    return out


@dataclass
class ScenarioResult:
    """A finished run: the log, its report, the built setup, and the obstacle-free reference run if any."""

    log: RunLog
    report: dict[str, Any]
    setup: ScenarioSetup
    free: RunLog | None = None
    files: list[Path] = field(default_factory=list)


def run(
    spec: str | Path,
    overrides: Sequence[str] = (),
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    figures: bool = True,
    video: bool = False,
    free: RunLog | None = None,
) -> ScenarioResult:
    """Run a shipped scenario (``spec`` a name) or a scenario file (a path); see :func:`run_loaded`."""
    return run_loaded(
        load(spec, overrides), out_dir=out_dir, progress=progress, figures=figures, video=video, free=free
    )


def run_file(path: str | Path, overrides: Sequence[str] = (), **options: Any) -> ScenarioResult:
    """Load, validate and run a scenario file in one call (``options`` as for :func:`run_loaded`)."""
    return run(Path(path), overrides, **options)


def run_loaded(
    config: ScenarioConfig,
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    figures: bool = True,
    video: bool = False,
    free: RunLog | None = None,
) -> ScenarioResult:
    """Run a validated config and check it; with ``out_dir``, write ``log.h5``, ``report.json``, figures, a video.

    The report is the registered scenario's of ``config.name`` (:func:`report_module`). Scenarios that
    compare with an obstacle-free run (``NEEDS_FREE_RUN``) make one first, unless ``free`` passes one in
    (variants that differ only in obstacle handling can share it). ``out_dir`` is checked before simulating.
    """
    from pliant.scenarios.runner import run_config

    mod = report_module(config)
    out = check_out_dir(out_dir) if out_dir is not None else None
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
    if out is not None:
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
