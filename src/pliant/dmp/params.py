"""DMP parameters: the paper's Table I defaults in one frozen dataclass (docs/algorithm.md §3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from pliant.errors import ConfigError

ScalingKind = Literal["none", "diag", "rot-wb", "rot-min"]
RegressionKind = Literal["lwr", "ridge"]
ObstacleQMode = Literal["literal", "exact"]

SCALING_KINDS: tuple[str, ...] = ("none", "diag", "rot-wb", "rot-min")
REGRESSION_KINDS: tuple[str, ...] = ("lwr", "ridge")
OBSTACLE_Q_MODES: tuple[str, ...] = ("literal", "exact")


@dataclass(frozen=True)
class DMPParams:
    """Parameters of the coupled virtual DMP (paper eqs. 1–4, 15–17).

    Attributes:
        alpha_z: Transformation-system gain α_z [-] (Table I: 30).
        beta_z: Transformation-system gain β_z [-] (Table I: 7.5, critically damped with α_z/4).
        n_kernels: Number N of Gaussian kernels per dimension (paper: 80).
        alpha_x: Canonical-system decay α_x [-]; ln 100 puts the phase at 0.01 at t = τ0 (docs/algorithm.md §3.1).
        sigma_h: Kernel width factor σ_h [-]; ``h_i = 1/(σ_h (c_{i+1} − c_i))²``.
        c_sig: Sigmoid centre c_sig [m] (eq. 4; Table I: 0.07).
        a_sig: Sigmoid slope a_sig [1/m] (eq. 4; Table I: 100).
        sigmoid_normalized: Divide τ by ``1 + exp(−a_sig c_sig)`` so that τ = τ0 exactly at zero error (default),
            and a DMP learned from a T-second demonstration runs in T seconds; off = paper-literal eq. 4,
            0.09 % slower (0.5 mm and 0.04° of reproduction error on an 8 s, 0.87 m, 70° demonstration).
        c_e: Gain of the ``e_p`` coupling in eq. 1, ``−c_e e_p`` [-]. ``None`` means β_z (docs/algorithm.md §3.3: exact
            static compensation); the paper prints 1.
        k_v: Gain of the obstacle velocity in ``τ ẏ = z + k_v v_obs`` [s]. ``None`` means τ0 (docs/algorithm.md
            §3.3); the paper prints 1 (then ``v_obs`` acts divided by τ).
        obstacle_q: ``"literal"`` ``τ ė_Q = z_Q − k_v v_obs,Q`` (eq. 2) or ``"exact"`` ``z_Q − k_v J_r⁻¹ v_obs,Q``.
        scaling: Spatial scaling S: ``"none"``, ``"diag"`` (classic), ``"rot-wb"`` (default) or ``"rot-min"``.
        n_wb: Workbench normal for ``rot-wb`` (unit after normalisation).
        regression: ``"ridge"`` (default: global least squares on the normalised features of eq. 17) or ``"lwr"``
            (the paper's locally weighted regression, about 10× less accurate with the overlapping kernels of σ_h = 1).
        ridge_lambda: Ridge regulariser [-] (``regression="ridge"`` only).
        done_phase: ``done`` requires the phase below this value.
        done_tol_p: ``done`` requires ``‖g − y‖`` below this value [m].
        done_tol_o: ``done`` requires ``‖e_Q‖`` below this value [rad].
    """

    alpha_z: float = 30.0
    beta_z: float = 7.5
    n_kernels: int = 80
    alpha_x: float = math.log(100.0)
    sigma_h: float = 1.0
    c_sig: float = 0.07
    a_sig: float = 100.0
    sigmoid_normalized: bool = True
    c_e: float | None = None
    k_v: float | None = None
    obstacle_q: ObstacleQMode = "literal"
    scaling: ScalingKind = "rot-wb"
    n_wb: tuple[float, float, float] = field(default=(0.0, 0.0, 1.0))
    regression: RegressionKind = "ridge"
    ridge_lambda: float = 1e-8
    done_phase: float = 0.01
    done_tol_p: float = 1e-3
    done_tol_o: float = 1e-2

    def __post_init__(self) -> None:
        for name in ("alpha_z", "beta_z", "alpha_x", "sigma_h", "c_sig", "a_sig", "done_phase"):
            _positive(name, getattr(self, name))
        for name in ("done_tol_p", "done_tol_o"):
            _positive(name, getattr(self, name))
        if not isinstance(self.n_kernels, int) or isinstance(self.n_kernels, bool) or self.n_kernels < 2:
            raise ConfigError(f"n_kernels: expected an integer >= 2, got {self.n_kernels!r}")
        if self.c_e is not None:
            _nonnegative("c_e", self.c_e)
        if self.k_v is not None:
            _nonnegative("k_v", self.k_v)
        _nonnegative("ridge_lambda", self.ridge_lambda)
        _choice("obstacle_q", self.obstacle_q, OBSTACLE_Q_MODES)
        _choice("scaling", self.scaling, SCALING_KINDS)
        _choice("regression", self.regression, REGRESSION_KINDS)
        try:
            nwb = tuple(float(v) for v in self.n_wb)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"n_wb: expected 3 numbers, got {self.n_wb!r}") from exc
        norm = math.sqrt(sum(v * v for v in nwb)) if len(nwb) == 3 else 0.0
        if len(nwb) != 3 or not math.isfinite(norm) or norm < 1e-9:
            raise ConfigError(f"n_wb: expected a finite non-zero 3-vector, got {self.n_wb!r}")
        object.__setattr__(self, "n_wb", (nwb[0] / norm, nwb[1] / norm, nwb[2] / norm))

    @property
    def c_e_value(self) -> float:
        """Effective ``e_p`` coupling gain (β_z when ``c_e`` is None)."""
        return self.beta_z if self.c_e is None else float(self.c_e)

    def k_v_value(self, tau0: float) -> float:
        """Effective obstacle-velocity gain [s] (τ0 when ``k_v`` is None)."""
        return tau0 if self.k_v is None else float(self.k_v)

    @classmethod
    def paper_literal(cls, **overrides: object) -> DMPParams:
        """The paper as printed: ``c_e = 1``, ``k_v = 1``, literal ``−v_obs,Q``, literal eq. 4, LWR."""
        base = cls(c_e=1.0, k_v=1.0, obstacle_q="literal", sigmoid_normalized=False, regression="lwr")
        return replace(base, **overrides)  # type: ignore[arg-type]


def _positive(name: str, value: object) -> None:
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name}: expected a finite number > 0, got {value!r}")


def _nonnegative(name: str, value: object) -> None:
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value) or value < 0:
        raise ConfigError(f"{name}: expected a finite number >= 0, got {value!r}")


def _choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ConfigError(f"{name}: expected one of {choices}, got {value!r}")
