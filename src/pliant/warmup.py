"""``pliant warmup``: compile every numba kernel the shipped scenarios use into numba's on-disk cache.

The kernels are ``@njit(cache=True)`` and compile lazily, on their first call, for the argument types of that call:
with an empty cache the first ``pliant run`` spends ~30 s compiling before its first control tick. Warm-up runs the
real code paths instead of a list of kernels: it builds each shipped scenario (``pliant list``, or those named
with ``--only``) and runs a few control ticks of its closed loop (perception, estimator, controller, physics,
ground truth, logging), so a kernel added to any of them is covered without being named here. ``--campaign`` also
runs the comparison campaign's controller variants (docs/campaigns.md) on S1.

It is idempotent: with a warm cache every kernel is loaded, nothing is compiled, and it takes a few seconds (the
imports and the scenario builds). ``--rebuild`` first deletes pliant's cached kernels: numba checks a cached kernel
against its own source file only, so after an edit to a kernel that others call (an editable install, a developer's
tree) the callers' cached copies still hold the old code until they are rebuilt.

The cache is numba's: next to the installed sources (``__pycache__``), or in ``NUMBA_CACHE_DIR`` when that is set; a
cache filled by one installation is not used by another.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

#: Control ticks per item: enough for the perception's first samples (30 Hz sensors: two) and the estimator's
#: track start and update paths.
DEFAULT_TICKS = 50


def items(only: Sequence[str] = (), campaign: bool = False) -> list[tuple[str, str, tuple[str, ...]]]:
    """The warm-up runs: (label, scenario, overrides), the shipped scenarios (or ``only``) first.

    Raises:
        ScenarioError: a name in ``only`` that is neither a shipped scenario nor a scenario file.
    """
    from pliant.scenarios import registry

    specs = list(only) if only else registry.names()
    for spec in specs:
        registry.load(spec)  # an unknown name or a bad file fails here, before anything runs
    runs: list[tuple[str, str, tuple[str, ...]]] = [(spec, spec, ()) for spec in specs]
    if campaign:
        from pliant.campaign.controllers import VARIANTS

        base = specs[0] if only else "s1_three_spheres"
        runs += [(f"{base} + controller {v.name}", base, v.overrides) for v in VARIANTS.values() if v.overrides]
    return runs


def warm(spec: str, overrides: Sequence[str] = (), ticks: int = DEFAULT_TICKS) -> int:
    """Build the scenario ``spec`` and run ``ticks`` control ticks of its closed loop; returns the ticks run."""
    from pliant.scenarios import registry
    from pliant.scenarios.runner import run_config

    config = registry.load(spec, overrides)
    short = registry.load(spec, [*overrides, f"duration={ticks * config.plant.control_dt!r}"])
    log, _ = run_config(short)
    return int(log.length)


def cache_location() -> str:
    """Where numba writes its cache: ``NUMBA_CACHE_DIR``, or next to the sources."""
    from numba.core import config

    where = getattr(config, "CACHE_DIR", "")
    return str(where) if where else "next to the installed sources (__pycache__)"


def cached_kernel_files() -> list[Path]:
    """pliant's compiled kernels in numba's cache (index ``.nbi`` and data ``.nbc`` files).

    Looks where numba writes them: next to the sources, or below ``NUMBA_CACHE_DIR``. (numba's last resort, a
    user-wide cache for sources whose folder is not writable, is not searched.)
    """
    from numba.core import config
    from numba.core.caching import _CacheLocator

    # the path as numba sees it: os.path.abspath, symlinks kept (its cache folder names hash this path)
    package = Path(os.path.abspath(os.path.dirname(__file__)))
    folders = [package, *(p for p in package.rglob("*") if p.is_dir() and p.name != "__pycache__")]
    where = getattr(config, "CACHE_DIR", "")
    if where:  # numba's folder per source folder: its name and a hash of its path (numba.core.caching)
        roots = [Path(where) / _CacheLocator.get_suitable_cache_subpath(str(f / "x.py")) for f in folders]
    else:
        roots = [f / "__pycache__" for f in folders]
    return sorted(f for root in roots for f in root.glob("*.nb[ic]"))


def clear_cache() -> int:
    """Delete pliant's cached kernels (:func:`cached_kernel_files`); returns how many files went.

    Raises:
        ConfigError: files that could not be deleted (how many, and the first with its reason).
    """
    from pliant.errors import ConfigError

    files = cached_kernel_files()
    failed: list[tuple[Path, OSError]] = []
    for f in files:
        try:
            f.unlink(missing_ok=True)
        except OSError as exc:
            failed.append((f, exc))
    if failed:
        path, error = failed[0]
        raise ConfigError(
            f"could not delete {len(failed)} of {len(files)} cached kernel files (first: {path}: {error.strerror})"
        )
    return len(files)


def warmup(
    only: Sequence[str] = (),
    *,
    ticks: int = DEFAULT_TICKS,
    campaign: bool = False,
    rebuild: bool = False,
    progress: Callable[[str], None] | None = print,
) -> float:
    """Run every warm-up item (:func:`items`), one progress line each; returns the total wall time [s].

    ``rebuild``: delete pliant's cached kernels first (all of them, whatever ``only`` names: :func:`clear_cache`) and
    compile in a fresh interpreter (this one may hold kernels in memory that it would not write back).

    Raises:
        ScenarioError: a name in ``only`` that is neither a shipped scenario nor a scenario file.
        ConfigError: with ``rebuild``, cached files that cannot be deleted, or a warm-up that fails.
    """
    start = time.perf_counter()
    runs = items(only, campaign)
    say = progress if progress is not None else (lambda line: None)
    if rebuild:
        say(f"pliant warmup: deleted {clear_cache()} cached kernel file(s)")
        _warm_in_child(only, ticks, campaign, say)
        total = time.perf_counter() - start
        say(f"pliant warmup: done in {total:.1f} s")
        return total
    say(f"pliant warmup: {len(runs)} item(s), {ticks} control ticks each; numba cache: {cache_location()}")
    width, digits = max(len(label) for label, _, _ in runs), len(str(len(runs)))
    for i, (label, spec, overrides) in enumerate(runs, 1):
        t0 = time.perf_counter()
        warm(spec, overrides, ticks)
        say(f"  [{i:{digits}d}/{len(runs)}] {label:{width}s} {time.perf_counter() - t0:6.1f} s")
    total = time.perf_counter() - start
    say(f"pliant warmup: done in {total:.1f} s")
    return total


def _warm_in_child(only: Sequence[str], ticks: int, campaign: bool, say: Callable[[str], None]) -> None:
    """``pliant warmup`` with the same items in a new interpreter, its lines passed on to ``say``."""
    from pliant.errors import ConfigError

    cmd = [sys.executable, "-m", "pliant", "warmup", "--ticks", str(ticks)]
    cmd += ["--only", *only] if only else []
    cmd += ["--campaign"] if campaign else []
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert child.stdout is not None
    lines = []
    for line in child.stdout:
        lines.append(line.rstrip("\n"))
        if not line.startswith("pliant warmup: done"):  # the parent says when it is done
            say(lines[-1])
    if child.wait() != 0:
        raise ConfigError(f"pliant warmup (after --rebuild) failed: {lines[-1] if lines else child.returncode}")
