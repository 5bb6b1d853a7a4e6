"""Acceleration-driven damper (ADD, thesis eq. 2.10) and mixed skyhook–ADD (SH-ADD).

Both switch each damper between ``b_min`` and ``b_max`` (``u* = −b·v_rel``) from the
absolute acceleration ``a`` of the mass above it. An accelerometer at sample ``k``
reads the force still held from sample ``k − 1``, so the law keeps the coefficient it
chose last in its state ``c`` and evaluates ``a`` with the force ``−b_{k−1}·v_rel``
(within the actuator's range, so it is exactly the force delivered) — no algebraic loop.

* ADD (Savaresi et al. 2005): ``b = b_max`` if ``a·v_rel > 0`` else ``b_min``.
* SH-ADD (Savaresi & Spelta 2007): a frequency selector picks skyhook at low
  frequency and ADD at high frequency: ``b = b_max`` if
  ``(a² − α²v_a² ≤ 0 and v_a·v_rel > 0)`` or ``(a² − α²v_a² > 0 and a·v_rel > 0)``,
  else ``b_min``, with ``α = 2π f_cross``.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers._measurements import damper_channels, upper_acceleration
from controllers.base import ControlLaw, Controller
from models._validation import check_positive

__all__ = ["ADD", "SHADD"]


def _switching_law(name, vehicle, actuators, rule) -> ControlLaw:
    """Law whose state is the last coefficient per damper; ``rule(a, va, v) -> bool``."""
    x, w, c = ca.SX.sym("x", vehicle.nx), ca.SX.sym("w", vehicle.nw), ca.SX.sym("c", vehicle.nu)
    channels = damper_channels(vehicle, x)
    u_prev = ca.vertcat(*[-c[i] * v for i, (_, _, v) in enumerate(channels)])
    accel = upper_acceleration(vehicle, x, u_prev, w)
    b = ca.vertcat(*[ca.if_else(rule(a, va, v), act.b_max, act.b_min)
                     for a, (va, _, v), act in zip(accel, channels, actuators)])
    u = ca.vertcat(*[-b[i] * v for i, (_, _, v) in enumerate(channels)])
    f = ca.Function(name, [x, w, c], [u, b], ["x", "w", "c"], ["u_demand", "c_next"])
    return ControlLaw(f, np.array([a.b_min for a in actuators]))


@dataclass(frozen=True)
class ADD(Controller):
    """Acceleration-driven damper, on-off (eq. 2.10)."""

    name = "add"

    @property
    def label(self) -> str:
        return "ADD"

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        return _switching_law("add_law", vehicle, actuators, lambda a, va, v: a * v > 0)


@dataclass(frozen=True)
class SHADD(Controller):
    """Mixed skyhook–ADD with a crossover frequency.

    Attributes
    ----------
    f_cross : float
        Crossover frequency [Hz] of the selector ``|a| ≶ 2π f_cross |v_a|``: skyhook
        below, ADD above. Default 2 Hz, between the body (≈1.2 Hz) and wheel-hop
        (≈10.6 Hz) modes of the thesis car, near where on-off skyhook and ADD trade
        places in body-acceleration filtering (Savaresi & Spelta 2007 put it between
        the two resonances).
    """

    f_cross: float = 2.0

    name = "sh-add"

    def __post_init__(self):
        object.__setattr__(self, "f_cross", check_positive("f_cross", self.f_cross))

    @property
    def label(self) -> str:
        return "SH-ADD"

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        alpha = 2.0 * np.pi * self.f_cross

        def rule(a, va, v):
            high = a * a - alpha * alpha * va * va > 0
            return ca.if_else(high, a * v > 0, va * v > 0)

        return _switching_law("sh_add_law", vehicle, actuators, rule)
