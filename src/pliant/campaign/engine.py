"""Running a campaign: every (trial, controller) pair once, in this process, on local worker processes, or on a Dask
cluster; a failed or timed-out run is a row with its error; ``resume`` skips the pairs already in the results.

The table is a function of the campaign's inputs only (seed, trial count, controllers, ranges, base scenario): rows
are sorted by trial and controller, and nothing measured on the wall clock goes into it, so 1 or 8 workers give the
same table bit for bit. Throughput (trials per minute) is returned beside it.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from pliant.campaign.controllers import variant
from pliant.campaign.metrics import trial_metrics
from pliant.campaign.trials import NominalPath, TrialRanges, sample_trial, trial_config
from pliant.errors import ConfigError
from pliant.scenarios import registry
from pliant.scenarios.config import apply_overrides, validate

#: Wall-clock limit of one run [s] (a run that takes longer is recorded as timed out).
TRIAL_TIMEOUT = 600.0


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs (everything its table depends on).

    Attributes:
        scenario: The base scenario (a shipped name or a file) whose task, robot and settings every trial keeps.
        seed: The campaign seed; trials: how many (indices 0..trials-1); controllers: variant names.
        ranges: The trial distribution.
        overrides: ``key=value`` overrides of the base scenario (before the trial's and the controller's).
    """

    scenario: str
    seed: int
    trials: int
    controllers: tuple[str, ...]
    ranges: TrialRanges = field(default_factory=TrialRanges)
    overrides: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.trials, int) and self.trials >= 1):
            raise ConfigError(f"--trials: expected an integer >= 1, got {self.trials!r}")
        for name in self.controllers:
            variant(name)

    def base(self) -> dict[str, Any]:
        """The base scenario's mapping with the overrides applied (validated once)."""
        data = apply_overrides(registry.config_data(self.scenario), list(self.overrides))
        validate(data)
        return data


def run_trial(spec: CampaignSpec, index: int, controller: str, logs: str | None = None) -> dict[str, Any]:
    """One row: trial ``index`` of ``spec`` with ``controller``; never raises (an error is the row's ``error``)."""
    from pliant.scenarios import user
    from pliant.scenarios.runner import run_config

    base = spec.base()
    path = NominalPath.of_config(base)
    trial = sample_trial(spec.seed, index, path, spec.ranges)
    row: dict[str, Any] = {**trial.parameters(), "controller": controller, "error": ""}
    try:
        data = apply_overrides(trial_config(base, trial, path), list(variant(controller).overrides))
        config = validate(data)
        log, _ = run_config(config, deadline=time.perf_counter() + TRIAL_TIMEOUT)
        report = user.report(log)
        row |= trial_metrics(log, report, path, config.checks.goal_tolerance)
        if logs is not None:
            log.save(Path(logs) / f"trial_{index:05d}_{controller}.h5")
    except Exception as exc:  # a failed run is a result, not the end of the campaign
        row["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    return row


def _key(row: dict[str, Any]) -> tuple[int, str]:
    return int(row["trial"]), str(row["controller"])


@dataclass
class CampaignResult:
    """The rows (sorted by trial, controller), how many ran now, and the wall time they took [s]."""

    rows: list[dict[str, Any]]
    ran: int
    wall_s: float

    @property
    def trials_per_minute(self) -> float:
        """Runs (trial x controller) per minute of wall time in this call."""
        return self.ran / self.wall_s * 60.0 if self.ran and self.wall_s > 0 else math.nan


def run_campaign(
    spec: CampaignSpec,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    done: Sequence[dict[str, Any]] = (),
    logs: str | Path | None = None,
    progress: bool = True,
    on_row: Callable[[list[dict[str, Any]]], object] | None = None,
) -> CampaignResult:
    """Run the pairs of ``spec`` that ``done`` does not hold (error-free rows count as done).

    Args:
        workers: 1: in this process; more: a local Dask cluster of that many single-threaded worker processes.
        scheduler: A Dask scheduler address (``tcp://host:port``): run there instead.
        done: Rows of an earlier run of the same campaign (``--resume``).
        logs: A folder for per-run logs (``--keep-logs``).
        on_row: Called with all rows so far after each finished run (to write the table as it grows).

    Raises:
        ConfigError: a bad spec, or the scheduler cannot be reached.
    """
    spec.base()  # a bad base scenario or override fails here, before any worker starts
    kept = {_key(r): r for r in done if not r.get("error")}
    todo = [(i, c) for i in range(spec.trials) for c in spec.controllers if (i, c) not in kept]
    rows = list(kept.values())
    log_dir = None
    if logs is not None:
        Path(logs).mkdir(parents=True, exist_ok=True)
        log_dir = str(logs)
    bar = tqdm(total=len(todo), desc="campaign", unit="run", disable=not progress, leave=False)
    start = time.perf_counter()

    def finished(row: dict[str, Any]) -> None:
        rows.append(row)
        bar.update(1)
        if on_row is not None:
            on_row(sorted(rows, key=_key))

    if todo and scheduler is None and workers <= 1:
        for i, c in todo:
            finished(run_trial(spec, i, c, log_dir))
    elif todo:
        with _client(scheduler, workers) as client:
            from distributed import as_completed

            futures = [client.submit(run_trial, spec, i, c, log_dir, pure=False) for i, c in todo]
            for future in as_completed(futures):
                try:
                    finished(future.result())
                except Exception as exc:  # a worker died under the run: record it against its pair
                    i, c = todo[futures.index(future)]
                    row = {"trial": i, "controller": c, "seed": spec.seed, "error": f"{type(exc).__name__}: {exc}"}
                    finished(row)
    bar.close()
    return CampaignResult(sorted(rows, key=_key), len(todo), time.perf_counter() - start)


def _client(scheduler: str | None, workers: int) -> Any:
    """A Dask client of the scheduler at ``scheduler``, or of a new loopback LocalCluster of ``workers`` processes."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - a dependency
        raise ConfigError(f"dask.distributed: expected it installed (pip install pliant), got {exc}") from None
    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: expected a reachable Dask scheduler, got {exc}") from None
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    return _OwnedClient(Client(cluster), cluster)


class _OwnedClient:
    """A client and the local cluster it owns, closed together."""

    def __init__(self, client: Any, cluster: Any) -> None:
        self.client, self.cluster = client, cluster

    def __enter__(self) -> Any:
        return self.client

    def __exit__(self, *exc: object) -> None:
        self.client.close()
        self.cluster.close()
