"""A catalogue measurement: what was injected, what was measured, and whether the item's requirement held."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Measurement:
    """One measured catalogue item (or one case of it).

    Attributes:
        item: Catalogue number (docs/safety.md §3).
        case: Which case of the item (e.g. ``"dt=5 ms, jitter ±0.5 ms, 1 miss/100"``).
        injected: What the run injected, in words.
        values: Measured figures by name (units in the name, e.g. ``"max_dev_mm"``).
        limits: The thresholds the figures are held to, by the same names (``value <= limit`` unless the name is
            in ``lower_bounds``).
        lower_bounds: Names whose limit is a lower bound (``value >= limit``).
        notes: Anything a reader needs to judge the row.
    """

    item: int
    case: str
    injected: str
    values: dict[str, float] = field(default_factory=dict)
    limits: dict[str, float] = field(default_factory=dict)
    lower_bounds: frozenset[str] = frozenset()
    notes: str = ""

    def failures(self) -> list[str]:
        """The figures outside their limits (empty: the case held)."""
        out = []
        for name, limit in self.limits.items():
            value = self.values[name]
            ok = value >= limit if name in self.lower_bounds else value <= limit
            if not ok:
                out.append(f"{name} = {value:.4g} {'<' if name in self.lower_bounds else '>'} {limit:.4g}")
        return out

    @property
    def held(self) -> bool:
        return not self.failures()

    def summary(self) -> str:
        """``name = value (≤ limit)`` for every figure, in one line."""
        parts = []
        for name, value in self.values.items():
            if name in self.limits:
                op = "≥" if name in self.lower_bounds else "≤"
                parts.append(f"{name} = {value:.4g} ({op} {self.limits[name]:.4g})")
            else:
                parts.append(f"{name} = {value:.4g}")
        return "; ".join(parts)
