"""Bouc-Wen MR-damper model (thesis §3.2, Table 3.2).

    F = c0·ẋ + k0·(x − x0) + α·z
    ż = −γ·|ẋ|·z·|z|^(n−1) − β·ẋ·|z|^n + A·ẋ

(The thesis' eq. 3.7 drops the minus sign of the β term.) For a steady ẋ > 0 the
evolutionary variable saturates at ``z = (A/(β + γ))^(1/n)``. The state is stiff:
``∂ż/∂z ≈ −n(β + γ)|ẋ||z|^(n−1)`` reaches ≈ −1.3e4 s⁻¹ at 1 m/s with the defaults.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from models._validation import check_fields
from models.dampers.base import Damper

__all__ = ["BoucWenParams", "BoucWen"]


@dataclass(frozen=True)
class BoucWenParams:
    """Bouc-Wen parameters (defaults: thesis Table 3.2 in SI).

    Attributes
    ----------
    alpha : float
        Hysteretic stiffness [N/m].
    c0 : float
        Viscous damping [N·s/m].
    k0 : float
        Stiffness [N/m] (accumulator).
    gamma, beta : float
        Shape parameters [m⁻²] (for n = 2).
    n : float
        Smoothness exponent [–], ≥ 1.
    A : float
        Hysteresis amplitude [–] (the thesis' "N/cm" is a typo).
    x0 : float
        Initial displacement of the accumulator spring [m].
    """

    alpha: float = 88_000.0
    c0: float = 5_000.0
    k0: float = 2_500.0
    gamma: float = 1.0e6
    beta: float = 1.0e6
    n: float = 2.0
    A: float = 120.0
    x0: float = 0.038

    def __post_init__(self):
        check_fields(self, positive=("n", "A"), nonnegative=("alpha", "c0", "k0", "gamma", "beta"))
        if self.n < 1.0:
            raise ValueError(f"n must be >= 1, got {self.n}")
        if self.gamma + self.beta <= 0.0:
            raise ValueError("gamma + beta must be positive (z would not saturate)")

    @property
    def z_saturation(self) -> float:
        """Steady ``z`` for a constant ẋ > 0: ``(A/(β + γ))^(1/n)`` [m]."""
        return (self.A / (self.beta + self.gamma)) ** (1.0 / self.n)


def hysteretic_rate(dx, z, gamma, beta, A, n):
    """Bouc-Wen evolution ``ż = −γ|ẋ|z|z|^(n−1) − βẋ|z|^n + Aẋ`` for the rate ``dx``."""
    az = ca.fabs(z)
    return -gamma * ca.fabs(dx) * z * az ** (n - 1) - beta * dx * az ** n + A * dx


class BoucWen(Damper):
    """Bouc-Wen damper with the evolutionary variable ``z`` as its state."""

    name = "bouc_wen"
    state_names = ("z [m]",)

    def __init__(self, params: BoucWenParams | None = None):
        super().__init__(params or BoucWenParams())

    def state_derivative(self, x, v, z, u_v):
        p = self.params
        return hysteretic_rate(v, z[0], p.gamma, p.beta, p.A, p.n)

    def force_expression(self, x, v, z, u_v):
        p = self.params
        return p.c0 * v + p.k0 * (x - p.x0) + p.alpha * z[0]

    def operating_points(self, v: float) -> list:
        """``z`` at rest and saturated in the direction of ``v``."""
        z_sat = self.params.z_saturation
        return [[0.0], [z_sat if v >= 0 else -z_sat]]
