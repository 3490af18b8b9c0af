"""Import rules of the layers (DESIGN.md), by an AST scan of src/pliant: every import statement, anywhere in a file
(module level, inside functions, under ``TYPE_CHECKING``), counts."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import pliant

SRC = Path(pliant.__file__).resolve().parent
#: The layers: the sub-packages of pliant (body, geometry, robot, ..., analysis).
LAYERS = sorted(p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").is_file())


def module_name(path: Path) -> str:
    """``pliant.a.b`` for src/pliant/a/b.py (``pliant.a`` for its ``__init__.py``)."""
    parts = ("pliant", *path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(source: str, module: str, is_package: bool = False) -> set[str]:
    """Every module an import statement of ``source`` names (relative imports resolved against ``module``)."""
    package = module if is_package else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join([*anchor, base]) if base else ".".join(anchor)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)  # from pliant import control
    return found


def _is(name: str, top: str) -> bool:
    return name == top or name.startswith(top + ".")


def violations(module: str, names: set[str]) -> list[str]:
    """The rules ``module`` breaks by importing ``names``."""
    out = []
    layer = module.split(".")[1] if module.count(".") >= 1 else ""
    for name in sorted(names):
        if layer == "analysis" and _is(name, "pliant.control"):
            out.append(f"{module} imports {name}: analysis/ reads logs and never imports control/")
        if layer == "export" and _is(name, "pliant.control"):
            out.append(f"{module} imports {name}: export/ reads logs and never imports control/")
        if layer != "sim" and _is(name, "mujoco"):
            out.append(f"{module} imports {name}: only sim/ imports MuJoCo")
        if layer != "robot" and _is(name, "pinocchio"):
            out.append(f"{module} imports {name}: only robot/ calls Pinocchio")
        if layer == "body":
            other = [x for x in LAYERS if x != "body" and _is(name, f"pliant.{x}")]
            if other or _is(name, "numba"):
                out.append(f"{module} imports {name}: body/ is the ground floor (no other layer, no numba)")
    return out


def _scan() -> list[str]:
    found = []
    for path in sorted(SRC.rglob("*.py")):
        module = module_name(path)
        found += violations(module, imports(path.read_text(encoding="utf-8"), module, path.name == "__init__.py"))
    return found


def test_the_layers_are_found():
    assert {"analysis", "body", "control", "robot", "sim"} <= set(LAYERS)


def test_src_keeps_the_import_rules():
    broken = _scan()
    assert not broken, "\n".join(broken)


@pytest.mark.parametrize(
    ("module", "source", "rule"),
    [
        ("pliant.analysis.metrics", "from pliant.control.controller import Controller", "never imports control"),
        ("pliant.analysis.figures", "def f():\n    from pliant import control", "never imports control"),
        ("pliant.analysis.figures", "from ..control import safety", "never imports control"),
        ("pliant.export.frames", "from pliant.control.controller import Controller", "never imports control"),
        ("pliant.export.rerun_log", "import mujoco", "only sim/ imports MuJoCo"),
        ("pliant.scenarios.runner", "import mujoco", "only sim/ imports MuJoCo"),
        ("pliant.cli", "from mujoco import MjData", "only sim/ imports MuJoCo"),
        ("pliant.control.impedance", "import pinocchio as pin", "only robot/ calls Pinocchio"),
        ("pliant.body.flags", "from pliant.geometry.obstacles import Obstacles", "ground floor"),
        ("pliant.body.iso15066", "from numba import njit", "ground floor"),
    ],
)
def test_each_rule_catches_its_violation(module, source, rule):
    """The scan is not vacuous: a one-line violation of each rule is reported."""
    found = violations(module, imports(source, module))
    assert any(rule in v for v in found), found


@pytest.mark.parametrize(
    ("module", "source"),
    [
        ("pliant.sim.plant", "import mujoco"),
        ("pliant.robot.model", "import pinocchio as pin"),
        ("pliant.body.iso15066", "from pliant.errors import ConfigError"),
        ("pliant.analysis.figures", "from pliant.body import iso15066"),
    ],
)
def test_allowed_imports_pass(module, source):
    assert violations(module, imports(source, module)) == []
