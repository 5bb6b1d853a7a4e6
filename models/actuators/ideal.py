"""The ideal semi-active actuator: the dissipative domain (thesis Figs. 3.32–3.33).

The controllable force can only oppose the relative motion, ``u = −b·v_rel`` with
``b ∈ [b_min, b_max]``. A demanded force ``u*`` is delivered as the nearest force in
that set::

    u = clip(u*, min(−b_min v, −b_max v), max(−b_min v, −b_max v))

which equals ``−clip(−u*/v, b_min, b_max)·v`` for ``v ≠ 0``, gives ``−b_min·v`` for a
non-dissipative demand and ``0`` at ``v = 0`` — with no division, so no NaN.
Invariants: ``u·v ≤ 0`` and ``|u| ≤ b_max·|v|``.

**Actuator dynamics** (thesis: future work; real MR dampers take ~10–15 ms to change
force). With a response ``lag`` τ [s] and/or a pure ``delay`` [s], the *damping
coefficient* is what lags: the demand sets ``b* = clip(−u*·v/(v² + ε²), b_min, b_max)``
(ε = 1e-9 m/s, so no division by zero), ``b*`` reaches the damper ``d = round(delay/dt)``
samples later, and the applied coefficient follows it through the exact first-order
step ``b_{k+1} = b_k + (1 − e^{−dt/τ})(b*_{k−d} − b_k)``; the force is ``u = −b·v`` —
still dissipative at every sample. The actuator's state (the delay line and ``b``) is
carried by the closed loop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from models._validation import check_fields

__all__ = ["SemiActiveActuator"]

_EPS = 1e-9  # m/s: regularises b* = −u*/v at v = 0


@dataclass(frozen=True)
class SemiActiveActuator:
    """Ideal semi-active damper with a bounded damping coefficient.

    Attributes
    ----------
    b_min : float
        Smallest controllable damping [N·s/m] (thesis: 0, on top of the passive ``bs``).
    b_max : float
        Largest controllable damping [N·s/m] (thesis: 4000).
    lag : float
        First-order response time constant of the damping coefficient [s] (0: none).
    delay : float
        Pure delay of the damping command [s] (0: none), rounded to whole samples.
    """

    b_min: float = 0.0
    b_max: float = 4_000.0
    lag: float = 0.0
    delay: float = 0.0

    #: the force is set once per sample and held (no continuous internal states)
    continuous = False
    command_name = "damping [N·s/m]"

    def __post_init__(self):
        check_fields(self, nonnegative=("b_min", "b_max", "lag", "delay"))
        if self.b_max < self.b_min:
            raise ValueError(f"b_max ({self.b_max}) must be >= b_min ({self.b_min})")

    def delivered_force(self, u_demand, v_rel):
        """Force [N] the actuator delivers for a demand ``u_demand`` [N] at ``v_rel`` [m/s]."""
        a, b = -self.b_min * v_rel, -self.b_max * v_rel
        return ca.fmin(ca.fmax(u_demand, ca.fmin(a, b)), ca.fmax(a, b))

    def delay_samples(self, dt: float) -> int:
        """The delay in whole samples of ``dt``."""
        return int(round(self.delay / dt))

    def state_size(self, dt: float) -> int:
        """Entries of the actuator state at sample time ``dt``: the delay line and ``b``."""
        return self.delay_samples(dt) + (1 if self.lag > 0.0 else 0)

    def initial_state(self, dt: float) -> list:
        """The damper at rest at ``b_min``."""
        return [self.b_min] * self.state_size(dt)

    def step(self, u_demand, v_rel, a, dt: float):
        """Delivered force and next state ``(u, a_next)`` for the state ``a`` (CasADi).

        Without dynamics this is :meth:`delivered_force` and ``a`` is empty; with them,
        :meth:`step_command` of the demand's coefficient.
        """
        if self.delay_samples(dt) == 0 and self.lag == 0.0:
            return self.delivered_force(u_demand, v_rel), a
        return self.step_command(self.coefficient(u_demand, v_rel), v_rel, a, dt)

    def step_command(self, b_command, v_rel, a, dt: float):
        """Force and next state ``(u, a_next)`` when the damping coefficient ``b_command``
        [N·s/m] (in ``[b_min, b_max]``) is commanded: ``u = −b·v_rel`` with ``b`` the
        command itself, or its delayed and lagged response (CasADi)."""
        d = self.delay_samples(dt)
        if d == 0 and self.lag == 0.0:
            return -b_command * v_rel, a
        line = [a[i] for i in range(d)]
        arriving = line[0] if d else b_command
        line_next = line[1:] + [b_command] if d else []
        if self.lag > 0.0:
            b = a[d]
            b_next = b + (1.0 - math.exp(-dt / self.lag)) * (arriving - b)
            return -b * v_rel, ca.vertcat(*line_next, b_next)
        return -arriving * v_rel, ca.vertcat(*line_next)

    def coefficient(self, u, v_rel):
        """The damping coefficient ``b = −u·v/(v² + ε²)`` [N·s/m] of a delivered force ``u``,
        clipped to ``[b_min, b_max]`` (``b_min`` at ``v = 0``): the actuator's command."""
        return ca.fmin(ca.fmax(-u * v_rel / (v_rel * v_rel + _EPS * _EPS), self.b_min), self.b_max)

    def function(self) -> ca.Function:
        """``semiactive_actuator(u_demand, v_rel) -> u`` as a named CasADi function."""
        u, v = ca.SX.sym("u_demand"), ca.SX.sym("v_rel")
        return ca.Function("semiactive_actuator", [u, v], [self.delivered_force(u, v)],
                           ["u_demand", "v_rel"], ["u"])
