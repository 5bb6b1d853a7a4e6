"""Discretisation of the plant over one sample ``[t_k, t_k + dt]``.

Every integrator turns a vehicle into the named one-step function
``plant_step(x, u, w0, w1) -> x_next``: the force ``u`` is held over the sample
(the controller's zero-order hold) and the road moves linearly from ``w0`` to ``w1``
(first-order hold), so a road given as samples is reproduced exactly.

* ``zoh`` — exact discretisation of a linear plant
  (:meth:`models.vehicles.LinearModel.discretize`, a matrix exponential);
* ``rk4`` — classical fourth-order Runge–Kutta, for nonlinear plants.

A one-step method for a general ODE (:meth:`Integrator.ode_step`) also integrates the
car coupled with the internal states of an MR damper (:mod:`ocp.closed_loop`), where the
force is not held but follows the damper's state. The implicit methods for those stiff
states (Radau IIA, Rodas4 in :mod:`ocp.implicit`) register themselves with
:func:`register_integrator`.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import casadi as ca

__all__ = ["Integrator", "ExactZOH", "RK4", "register_integrator", "get_integrator",
           "integrator_names"]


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
        u, w0, w1 = ca.SX.sym("u", vehicle.nu), ca.SX.sym("w0"), ca.SX.sym("w1")
        x, x_next = self.ode_step(lambda t, xx: vehicle.ode(xx, u, w0 + (w1 - w0) * t / dt),
                                  vehicle.nx, dt)
        return ca.Function("plant_step", [x, u, w0, w1], [x_next],
                           ["x", "u", "w0", "w1"], ["x_next"])

    def supports(self, vehicle) -> str | None:
        """``None`` if this integrator can integrate ``vehicle``, else the reason why not."""
        return None


class ExactZOH(Integrator):
    """Exact discretisation of a linear plant (force held, road first-order hold)."""

    name = "zoh"

    def ode_step(self, rhs, nx: int, h: float):
        raise ValueError("the exact zoh discretisation needs a linear plant with the force "
                         "held; a car with an MR damper is nonlinear (use rodas4 or rk4)")

    def supports(self, vehicle) -> str | None:
        if not vehicle.is_linear:
            return f"{vehicle.name} is nonlinear; exact zoh needs a linear plant (use rk4)"
        return None

    def step_function(self, vehicle, dt: float) -> ca.Function:
        phi, bd, l0, l1 = vehicle.linear.discretize(dt)
        x, u = ca.SX.sym("x", vehicle.nx), ca.SX.sym("u", vehicle.nu)
        w0, w1 = ca.SX.sym("w0"), ca.SX.sym("w1")
        x_next = (ca.mtimes(ca.DM(phi), x) + ca.mtimes(ca.DM(bd), u)
                  + ca.DM(l0) * w0 + ca.DM(l1) * w1)
        return ca.Function("plant_step", [x, u, w0, w1], [x_next],
                           ["x", "u", "w0", "w1"], ["x_next"])


class RK4(Integrator):
    """Classical Runge–Kutta 4 with the road linearly interpolated inside the sample."""

    name = "rk4"
    explicit = True

    def ode_step(self, rhs, nx: int, h: float):
        x = ca.SX.sym("x", nx)
        k1 = rhs(0.0, x)
        k2 = rhs(0.5 * h, x + 0.5 * h * k1)
        k3 = rhs(0.5 * h, x + 0.5 * h * k2)
        k4 = rhs(h, x + h * k3)
        return x, x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


_INTEGRATORS: dict[str, Integrator] = {}


def register_integrator(integrator: Integrator) -> None:
    """Make ``integrator`` selectable by its ``name`` (e.g. an implicit stiff step)."""
    _INTEGRATORS[integrator.name] = integrator


def _register_builtin() -> None:
    """Register the implicit methods of :mod:`ocp.implicit` (imported here, not at module
    load: that module builds on this one)."""
    import ocp.implicit  # noqa: F401  (registers radau and rodas4 on import)


def get_integrator(name: str) -> Integrator:
    """The registered integrator called ``name``."""
    _register_builtin()
    try:
        return _INTEGRATORS[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; "
                         f"choose from {', '.join(integrator_names())}") from None


def integrator_names() -> list:
    _register_builtin()
    return sorted(_INTEGRATORS)


register_integrator(ExactZOH())
register_integrator(RK4())
