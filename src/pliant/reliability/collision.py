"""The collision campaign (catalogue #19 and #20, ``pliant collide``): every ISO/TS 15066 body region hit by a robot
link at speeds 0.1-1.0 m/s, and clamped against a rigid fixture, with the proposed scheme and the stiff baseline.

The trials are :mod:`pliant.reliability.collision_rig`'s: the flange capsule moving on a straight line into the
region's spring-mass (impact, undetected, so the robot's own compliance is all that limits the force), and its tip
pressing the region onto a rigid fixture (clamp). Per region and controller the campaign gives

* the peak force of each impact against the region's *transient* limit (Table A.2; none permitted for the
  skull/forehead and the face: any contact is flagged) and the **highest safe speed**: the largest tested link speed
  whose impact, and every slower one, stays within the limit;
* the Annex A estimate F = v_rel √(μ K) from the measured link speed and the robot's effective mass at the contact,
  and the predicted v_max = F_limit / √(μ K);
* the clamp's **steady** force (the median over the episode's quasi-static part, :mod:`pliant.analysis.contact`)
  against the *quasi-static* limit, with K_d e (e: the tracking error along the normal) and the DMP's τ/τ0.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pliant.analysis.contact import steady_force
from pliant.body import iso15066
from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError
from pliant.reliability.collision_rig import PROPOSED, STIFF, Scheme, Trial, clamp, impact
from pliant.reliability.measurement import Measurement

#: The twelve regions of Table A.3, in the table's order.
REGIONS: tuple[BodyRegion, ...] = tuple(BodyRegion)
REGION_NAMES: tuple[str, ...] = tuple(region.value for region in REGIONS)
#: Robot link speeds of the impacts [m/s].
SPEEDS: tuple[float, ...] = tuple(round(0.1 * k, 1) for k in range(1, 11))
#: The speeds of ``quick`` runs (and of :func:`measure_catalogue`) [m/s].
QUICK_SPEEDS: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
#: The robot's speeds in the paper's scenarios (S1's peak: 0.24 m/s): the default gains must pass here [m/s].
SCENARIO_SPEED = 0.25
SCHEMES: tuple[Scheme, ...] = (PROPOSED, STIFF)


@dataclass
class RegionResult:
    """One region with one controller: its impacts (by target speed) and its clamp."""

    region: BodyRegion
    scheme: str
    impacts: dict[float, Trial]
    clamp: Trial | None
    steady: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def limits(self) -> tuple[float, float | None]:
        """(quasi-static, transient) force limits [N] (transient None: no transient contact permitted)."""
        return iso15066.limits(self.region)

    def safe_speed(self) -> float | None:
        """The largest measured link speed [m/s] whose impact and every slower one stay within the transient
        limit (0.0: none; None: no transient contact permitted)."""
        tr = self.limits[1]
        if tr is None:
            return None
        best = 0.0
        for v in sorted(self.impacts):
            trial = self.impacts[v]
            if not np.isfinite(trial.v_contact) or trial.peak > tr:  # no contact: that speed was not tested
                break
            best = max(best, trial.v_contact)
        return best

    def predicted_speed(self) -> float | None:
        """Annex A's v_max = F_tr / √(μ K) [m/s] with the robot's effective mass at the fastest impact's contact."""
        tr = self.limits[1]
        if tr is None or not self.impacts:
            return None
        m_r = self.impacts[max(self.impacts)].m_robot
        m_h = iso15066.effective_mass(self.region)
        return float(tr / np.sqrt(iso15066.stiffness(self.region) / (1.0 / m_h + 1.0 / m_r)))


def check_inputs(regions: Sequence[str], speeds: Sequence[float]) -> tuple[list[BodyRegion], list[float]]:
    """The regions parsed (each once) and the speeds checked (finite, 0 < v <= 1 m/s, each once).

    Raises:
        ConfigError: an unknown region or a bad speed, naming what is allowed.
    """
    parsed = []
    for name in regions:
        try:
            region = BodyRegion.parse(name)
            if region not in parsed:  # "hand" and "Hands" are one region
                parsed.append(region)
        except ConfigError:
            raise ConfigError(f"region {name!r}: expected one of {', '.join(r.value for r in REGIONS)}") from None
    for v in speeds:
        if not (np.isfinite(v) and 0.0 < v <= 1.0):  # the catalogue's range; faster lines outrun the DMP (c_sig)
            raise ConfigError(f"speed {v!r}: expected a link speed 0 < v <= 1 m/s")
    if not parsed or not speeds:
        raise ConfigError("expected at least one region and one speed")
    return parsed, sorted({float(v) for v in speeds})


def campaign(
    regions: Sequence[str] = REGION_NAMES,
    speeds: Sequence[float] = SPEEDS,
    schemes: Sequence[Scheme] = SCHEMES,
    *,
    with_clamp: bool = True,
    progress: Callable[[int], None] | None = None,
) -> list[RegionResult]:
    """Run the impacts (and clamps) of every region x controller; ``progress(n)`` after every n trials."""
    regs, vs = check_inputs(regions, speeds)
    out = []
    for region in regs:
        for scheme in schemes:
            trials = {}
            for v in vs:
                trials[v] = impact(region, v, scheme)
                if progress is not None:
                    progress(1)
            res = RegionResult(region, scheme.name, trials, None)
            if with_clamp:
                res.clamp = clamp(region, scheme)
                res.steady = steady_force(res.clamp.force, res.clamp.t)
                if progress is not None:
                    progress(1)
            for v, trial in trials.items():
                if abs(trial.v_contact / v - 1.0) > 0.05:
                    res.notes.append(f"{v} m/s: the link reached {trial.v_contact:.2f} m/s")
            out.append(res)
    return out


def _fmt(x: float | None, digits: int = 0) -> str:
    return "—" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def markdown(results: Sequence[RegionResult]) -> str:
    """The campaign as two markdown tables: impacts per speed, then the summary with the clamp."""
    by = {(r.region, r.scheme): r for r in results}
    regions = list(dict.fromkeys(r.region for r in results))
    schemes = list(dict.fromkeys(r.scheme for r in results))
    speeds = sorted({v for r in results for v in r.impacts})
    head = " / ".join(schemes)
    lines = [
        f"Peak impact force [N] ({head}) at each link speed [m/s]; a cell '@v' where the link reached only v:",
        "",
        "| region | F_tr limit [N] | " + " | ".join(f"{v:g}" for v in speeds) + " |",
        "|---|---|" + "---|" * len(speeds),
    ]
    for reg in regions:
        tr = iso15066.limits(reg)[1]
        cells = []
        for v in speeds:
            parts = []
            for s in schemes:
                trial = by[(reg, s)].impacts.get(v) if (reg, s) in by else None
                if trial is None:
                    parts.append("—")
                    continue
                mark = "**" if tr is None or trial.peak > tr else ""
                lag = "" if abs(trial.v_contact / v - 1.0) <= 0.05 else f" @{trial.v_contact:.2f}"
                parts.append(f"{mark}{trial.peak:.0f}{mark}{lag}")
            cells.append(" / ".join(parts))
        lines.append(
            f"| {reg.value} | {_fmt(tr) if tr is not None else 'none permitted'} | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        "Bold: over the transient limit (skull/forehead, face: any transient contact). Summary per controller "
        "(Annex A ratio: peak / v_rel √(μ K) at the first contact, the worst over the speeds; the stiff robot's "
        "catch-up hits after the first contact push it above 1; clamp: steady force, median over the episode's "
        "quasi-static part):",
        "",
        "| region | controller | highest safe speed [m/s] | Annex A v_max [m/s] | worst Annex A ratio | "
        "clamp steady [N] | F_qs limit [N] | K_d e [N] | τ/τ0 at the end |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for reg in regions:
        for s in schemes:
            r = by.get((reg, s))
            if r is None:
                continue
            qs, tr = r.limits
            safe = "flagged: none permitted" if tr is None else _fmt(r.safe_speed(), 2)
            if tr is not None and all(t.peak <= tr for t in r.impacts.values()):
                safe = f"≥ {safe} (the fastest reached)"
            ratios = [t.peak / t.annex_a() for t in r.impacts.values() if t.annex_a() > 0]
            worst = max(ratios, key=lambda x: abs(x - 1.0)) if ratios else None
            c = r.clamp
            k_d = next((float(x.params().stiffness[0]) for x in SCHEMES if x.name == s), float("nan"))
            ke = None if c is None else k_d * abs(c.e_normal)
            steady = _fmt(r.steady) + (" **✗**" if r.steady is not None and r.steady > qs else "")
            lines.append(
                f"| {reg.value} | {s} | {safe} | {_fmt(r.predicted_speed(), 2)} | {_fmt(worst, 2)} | {steady} | "
                f"{qs:.0f} | {_fmt(ke)} | {_fmt(None if c is None else c.stopped, 1)} |"
            )
    return "\n".join(lines) + "\n"


def rows(results: Sequence[RegionResult]) -> list[dict[str, object]]:
    """One flat row per trial (for CSV / JSON)."""
    out: list[dict[str, object]] = []
    for r in results:
        qs, tr = r.limits
        for v, t in sorted(r.impacts.items()):
            out.append(
                {
                    "region": r.region.value, "scheme": r.scheme, "kind": "impact", "speed_mps": v,
                    "commanded_mps": t.speed, "link_speed_mps": t.v_contact, "m_robot_kg": t.m_robot,
                    "peak_N": t.peak, "annex_a_N": t.annex_a(), "steady_N": None,
                    "limit_N": tr, "within_limit": tr is not None and bool(np.isfinite(t.v_contact)) and t.peak <= tr,
                }
            )  # fmt: skip
        if r.clamp is not None:
            c = r.clamp
            out.append(
                {
                    "region": r.region.value, "scheme": r.scheme, "kind": "clamp", "speed_mps": c.speed,
                    "commanded_mps": c.speed, "link_speed_mps": c.v_contact, "m_robot_kg": c.m_robot,
                    "peak_N": c.peak, "annex_a_N": None, "steady_N": r.steady, "limit_N": qs,
                    "within_limit": r.steady is not None and r.steady <= qs, "e_normal_m": c.e_normal,
                    "time_scale": c.stopped,
                }
            )  # fmt: skip
    return out


def write(results: Sequence[RegionResult], out_dir: Path) -> list[Path]:
    """Write ``collisions.md``, ``collisions.csv`` and ``collisions.json`` into ``out_dir``; return the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    md, csv_path, js = out_dir / "collisions.md", out_dir / "collisions.csv", out_dir / "collisions.json"
    md.write_text(markdown(results))
    table = rows(results)
    keys = list(dict.fromkeys(k for row in table for k in row))
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(table)
    clean = [
        {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()} for row in table
    ]
    js.write_text(json.dumps(clean, indent=1))  # strict JSON: a NaN (no contact) is null
    return [md, csv_path, js]


#: The campaign of the last :func:`measure_catalogue` call (for :func:`last_table`).
_LAST: list[RegionResult] = []


def last_table() -> str:
    """The markdown tables (:func:`markdown`) of the last :func:`measure_catalogue` campaign, for RELIABILITY.md
    ("" before the first call)."""
    return markdown(_LAST) if _LAST else ""


def measure_catalogue(
    quick: bool = True, regions: Sequence[str] | None = None, speeds: Sequence[float] | None = None
) -> list[Measurement]:
    """Rows of catalogue items 19 (impacts) and 20 (clamp) per region for RELIABILITY.md (~1 min when ``quick``).

    #19 per region: the proposed scheme's peak at :data:`SCENARIO_SPEED` within the transient limit and the
    Annex A estimate within 20 %; the skull/forehead and the face have no transient limit: flagged in the notes.
    #20 per region: the proposed scheme's steady clamp force within the quasi-static limit, its K_d e and τ/τ0
    (the DMP halted: ≥ 10). The stiff baseline's figures come along without limits. ``regions``, ``speeds``: subsets
    (all 12 regions; :data:`QUICK_SPEEDS` or :data:`SPEEDS` by ``quick``); :data:`SCENARIO_SPEED` is always run.
    """
    speeds = sorted({SCENARIO_SPEED, *(speeds if speeds is not None else QUICK_SPEEDS if quick else SPEEDS)})
    names = [r.value for r in REGIONS] if regions is None else list(regions)
    done = campaign(names, speeds)
    _LAST[:] = done
    results = {(r.region, r.scheme): r for r in done}
    out = []
    for reg in dict.fromkeys(r.region for r in results.values()):
        p, s = results[(reg, PROPOSED.name)], results[(reg, STIFF.name)]
        qs, tr = p.limits
        at = p.impacts[SCENARIO_SPEED]
        err = max(abs(t.peak / t.annex_a() - 1.0) for t in p.impacts.values())
        values = {
            "peak_N_at_0.25mps": at.peak,
            "annex_a_error": err,
            "safe_speed_mps": p.safe_speed() or 0.0,
            "stiff_safe_speed_mps": s.safe_speed() or 0.0,
            "stiff_peak_N_at_0.25mps": s.impacts[SCENARIO_SPEED].peak,
        }
        limits = {"annex_a_error": 0.2}
        notes = f"m_R = {at.m_robot:.2f} kg at the contact; link speeds {', '.join(f'{v:g}' for v in speeds)} m/s"
        if tr is None:
            notes = "FLAGGED: ISO/TS 15066 permits no transient contact with this region; " + notes
        else:
            limits["peak_N_at_0.25mps"] = tr
        out.append(
            Measurement(19, reg.value, "undetected impact of the flange capsule, proposed scheme", values, limits,
                        notes=notes)
        )  # fmt: skip
        assert p.clamp is not None and s.clamp is not None
        out.append(
            Measurement(
                20,
                reg.value,
                "flange tip presses the region onto a rigid fixture at 0.1 m/s, reference 0.15 m past",
                {
                    "steady_N": p.steady if p.steady is not None else float("nan"),
                    "K_d_e_N": float(PROPOSED.params().stiffness[0]) * abs(p.clamp.e_normal),
                    "time_scale": p.clamp.stopped,
                    "stiff_steady_N": s.steady if s.steady is not None else float("nan"),
                },
                {"steady_N": qs, "time_scale": 10.0},
                frozenset({"time_scale"}),
                notes="steady: median over the episode's quasi-static part (after 0.5 s); stiff: 10x K, √10 D",
            )
        )
    return out
