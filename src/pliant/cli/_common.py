"""What the subcommands share: the exit codes, reading a run log, checking an output path, integer arguments and
printing a report (pliant.cli's helpers; :mod:`pliant.cli` re-exports the public ones)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pliant.errors import ConfigError

if TYPE_CHECKING:
    from pliant.sim.log import RunLog

#: The exit codes of the contract.
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
SCENARIO_HELP = "a shipped scenario name (see `pliant list`) or a path to a .yaml scenario file"


def load_log(path: str | Path) -> RunLog:
    """The run log at ``path`` (a run folder with ``log.h5``, or the log file itself).

    Raises:
        ConfigError: no such file, not an HDF5 file, or an HDF5 file that is not a pliant run log.
    """
    from pliant.sim.log import RunLog

    given = Path(path)
    file = given / "log.h5" if given.is_dir() else given
    if not file.is_file():
        raise ConfigError(f"log file not found: expected an HDF5 file at {file}")
    import h5py

    try:
        hdf5 = h5py.is_hdf5(file)
    except OSError as exc:
        raise ConfigError(f"{file}: cannot read the log file ({exc})") from None
    if not hdf5:
        raise ConfigError(f"{file}: not an HDF5 file (expected the log.h5 a run writes)")
    try:
        return RunLog.load(file)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"{file}: not a pliant run log ({type(exc).__name__}: {exc})") from None


def check_out_file(path: str | Path) -> Path:
    """Check before a long command that ``path`` can be written (its folder is created). Raises ConfigError."""
    from pliant.scenarios.registry import check_out_dir

    out = Path(path)
    if out.is_dir():
        raise ConfigError(f"output file {out}: expected a file name, found a folder")
    check_out_dir(out.parent)
    return out


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
        return value

    return parse


def _flatten(key: str, value: Any) -> list[tuple[str, str]]:
    """Report rows ``(key, text)``; nested mappings become ``key.sub`` rows."""
    if isinstance(value, bool) or value is None or isinstance(value, int | str):
        return [(key, str(value))]
    if isinstance(value, float):
        return [(key, f"{value:.4g}")]
    if isinstance(value, dict):
        if not value:
            return [(key, "{}")]
        return [row for sub, v in value.items() for row in _flatten(f"{key}.{sub}", v)]
    if isinstance(value, list | tuple) and all(isinstance(v, float | int | None) for v in value):
        return [(key, "[" + ", ".join("None" if v is None else f"{v:.4g}" for v in value) + "]")]
    return [(key, json.dumps(value, default=str))]


def _print_report(report: dict[str, Any]) -> None:
    """The report as aligned ``key  value`` rows: contacts and checks summarised, nested entries dotted."""
    rows: list[tuple[str, str]] = []
    for key, value in report.items():
        if key == "contact" and isinstance(value, dict):
            for body, c in value.items():
                rows.append(
                    (
                        f"contact[{body}]",
                        f"peak {c['peak_N']:.1f} N (transient limit {c['transient_limit_N']}), "
                        f"steady {c['steady_N']:.1f} N (quasi-static limit {c['quasi_static_limit_N']})",
                    )
                )
        elif key == "passed" and isinstance(value, dict):
            rows.append(("checks", ", ".join(f"{k}: {'PASS' if v else 'FAIL'}" for k, v in value.items())))
        else:
            rows += _flatten(key, value)
    if not rows:
        return
    width = max(len(k) for k, _ in rows)
    for key, text in rows:
        print(f"  {key:{width}s}  {text}")
