"""Bingham MR-damper model (thesis §3.1, Table 3.1).

    F = fc·sgn(ẋ) + c0·ẋ + f0

A Coulomb friction element in parallel with a viscous damper and an offset force
(the accumulator). Memoryless: it cannot produce the non-one-to-one force–velocity
loop of a real MR damper.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from models._validation import check_fields
from models.dampers.base import Damper

__all__ = ["BinghamParams", "Bingham"]


@dataclass(frozen=True)
class BinghamParams:
    """Bingham parameters (defaults: thesis Table 3.1 in SI).

    Attributes
    ----------
    fc : float
        Frictional (yield) force [N].
    c0 : float
        Viscous damping [N·s/m] (thesis: 50 N·s/cm).
    f0 : float
        Offset force from the accumulator [N] (any sign).
    v_smooth : float
        Velocity scale [m/s] of a smooth sign, ``sgn(ẋ) ≈ tanh(ẋ/v_smooth)``; 0 (the
        default) keeps the exact sign. In a car the Coulomb term would make the equations
        of motion discontinuous at every stroke reversal, so
        :class:`~models.actuators.mr.MRDamperActuator` users pass a small scale.
    """

    fc: float = 670.0
    c0: float = 5_000.0
    f0: float = -95.0
    v_smooth: float = 0.0

    def __post_init__(self):
        check_fields(self, nonnegative=("fc", "c0", "v_smooth"))


class Bingham(Damper):
    """``F = fc·sgn(ẋ) + c0·ẋ + f0`` (no internal state, no voltage input)."""

    name = "bingham"

    def __init__(self, params: BinghamParams | None = None):
        super().__init__(params or BinghamParams())

    @property
    def smooth(self) -> bool:
        return self.params.v_smooth > 0.0

    def state_derivative(self, x, v, z, u_v):
        return ca.SX(0, 1)

    def force_expression(self, x, v, z, u_v):
        p = self.params
        sign = ca.tanh(v / p.v_smooth) if p.v_smooth > 0.0 else ca.sign(v)
        return p.fc * sign + p.c0 * v + p.f0
