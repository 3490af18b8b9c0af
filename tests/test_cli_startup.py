"""Start-up cost and dependencies: the CLI and the scenario registry import neither scipy's heavy parts nor MuJoCo
where they need not; imageio is a test-only (dev) dependency."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pliant

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(pliant.__file__).resolve().parent
#: scipy sub-packages that cost ~0.7-1.7 s to import (numba itself imports the bare ``scipy`` package)
HEAVY_SCIPY = ("scipy.signal", "scipy.interpolate", "scipy.spatial", "scipy.stats")


def _modules_after(statement: str) -> set[str]:
    code = f"import sys\n{statement}\nprint('\\n'.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_the_cli_module_imports_nothing_heavy():
    loaded = _modules_after("import pliant.cli")
    for heavy in ("mujoco", "numba", "scipy", "pinocchio", "matplotlib", "h5py"):
        assert heavy not in loaded, f"import pliant.cli imports {heavy}"


def test_listing_and_validating_do_not_import_heavy_scipy():
    loaded = _modules_after("import pliant.cli, pliant.scenarios.registry, pliant.scenarios.build")
    assert not [m for m in loaded if m.startswith(HEAVY_SCIPY)]


def test_scipy_is_still_imported_where_it_is_used():
    """The lazy imports still work: learning a DMP (CubicSpline, savgol) and path distances (cKDTree)."""
    import numpy as np

    from pliant.analysis.log_access import path_distance
    from pliant.dmp.basis import densify_target

    t = np.linspace(0.0, 1.0, 5)
    tt, f = densify_target(t, np.sin(t)[:, None], n_kernels=10)
    assert len(tt) > len(t) and np.allclose(f[:, 0], np.sin(tt), atol=1e-2)
    path = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    assert np.allclose(path_distance(np.array([[0.5, 0.3, 0.0]]), path), 0.3)


def _src_imports() -> set[str]:
    names: set[str] = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names.add(node.module.split(".")[0])
    return names


def _requirements(block: str) -> list[str]:
    """Package names of a ``name = [ ... ]`` list in pyproject.toml (tomllib is Python >= 3.11 only)."""
    text = (ROOT / "pyproject.toml").read_text()
    body = text.split(f"\n{block} = [", 1)[1].split("\n]", 1)[0]
    return [re.split(r"[<>=!~\[ ]", line.strip().strip('",'))[0] for line in body.splitlines() if '"' in line]


def test_imageio_is_a_dev_dependency_only():
    runtime, dev = _requirements("dependencies"), _requirements("dev")
    assert "imageio" not in _src_imports(), "src imports imageio: it must be a runtime dependency again"
    assert "imageio" not in runtime and "imageio" in dev
    assert "imageio-ffmpeg" in runtime and "imageio_ffmpeg" in _src_imports()  # sim/video.py writes the MP4s
    assert "scipy" in runtime and "scipy" in _src_imports()  # imported lazily, still needed
