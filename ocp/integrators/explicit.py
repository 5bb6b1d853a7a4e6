"""Explicit one-sample steps: the exact discretisation of a linear plant, and RK4.

* ``zoh`` — exact discretisation of a linear plant
  (:meth:`models.vehicles.LinearModel.discretize`, a matrix exponential);
* ``rk4`` — classical fourth-order Runge–Kutta, for nonlinear plants.
"""
from __future__ import annotations

import casadi as ca

from ocp.integrators.base import Integrator

__all__ = ["ExactZOH", "RK4"]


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
        w0, w1 = ca.SX.sym("w0", vehicle.nw), ca.SX.sym("w1", vehicle.nw)
        if vehicle.nw == 1:
            road = ca.DM(l0) * w0 + ca.DM(l1) * w1
        else:
            road = ca.mtimes(ca.DM(l0), w0) + ca.mtimes(ca.DM(l1), w1)
        x_next = ca.mtimes(ca.DM(phi), x) + ca.mtimes(ca.DM(bd), u) + road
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
