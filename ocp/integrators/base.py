"""The interface every integrator of the closed loop implements.

An integrator turns a vehicle into the named one-step function
``plant_step(x, u, w0, w1) -> x_next``: the force ``u`` is held over the sample
(the controller's zero-order hold) and the road moves linearly from ``w0`` to ``w1``
(first-order hold), so a road given as samples is reproduced exactly. A one-step method
for a general ODE (:meth:`Integrator.ode_step`) also integrates the car coupled with the
internal states of an MR damper (:mod:`ocp.sim.assembly`), where the force is not held
but follows the damper's state.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import casadi as ca

__all__ = ["Integrator"]


class Integrator(ABC):
    """How one sample of the plant is integrated."""

    name: str
    #: True for a method whose stability region is bounded (the step-size check applies)
    explicit: bool = False

    @abstractmethod
    def ode_step(self, rhs, nx: int, h: float):
        """One step ``h`` [s] of ``ẋ = rhs(t, x)`` (``t`` from the step start) as CasADi
        SX: returns the state symbol ``x`` and the expression of ``x_next``."""

    def step_function(self, vehicle, dt: float) -> ca.Function:
        """``plant_step(x, u, w0, w1) -> x_next`` for sample time ``dt`` [s]: one
        :meth:`ode_step` with ``u`` held and the road linear from ``w0`` to ``w1``."""
        u = ca.SX.sym("u", vehicle.nu)
        w0, w1 = ca.SX.sym("w0", vehicle.nw), ca.SX.sym("w1", vehicle.nw)
        x, x_next = self.ode_step(lambda t, xx: vehicle.ode(xx, u, w0 + (w1 - w0) * t / dt),
                                  vehicle.nx, dt)
        return ca.Function("plant_step", [x, u, w0, w1], [x_next],
                           ["x", "u", "w0", "w1"], ["x_next"])

    def supports(self, vehicle) -> str | None:
        """``None`` if this integrator can integrate ``vehicle``, else the reason why not."""
        return None
