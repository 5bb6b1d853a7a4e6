"""Implicit and linearly implicit one-step methods for stiff dynamics, code-generable.

**Radau IIA** (collocation, solved by Newton):

The 3-stage Radau IIA method (order 5, L-stable, stiffly accurate) advances
``ẋ = f(t, x)`` over one step ``h`` by solving for the stage derivatives ``K``::

    K_i = f(t + c_i h, x + h Σ_j a_ij K_j),   i = 1…3,    x_next = x + h Σ_j b_j K_j

with ``c = ((4 − √6)/10, (4 + √6)/10, 1)`` and ``b`` the last row of ``a``. The stage
equations are solved by a fixed number of Newton iterations (exact Jacobian, dense
linear solve), written out as one CasADi SX expression, so the step is an ordinary
function that ``mapaccum`` repeats and the C code generator compiles — no run-time
root-finder object. The Newton start is the explicit guess ``K_i = f(t, x)``.

**Rodas4** (Hairer & Wanner, *Solving ODEs II*, §IV.7; coefficients of ``rodas.f``): a
Rosenbrock method — order 4, 6 stages, L-stable and stiffly accurate — that replaces the
Newton iterations by six linear solves with ONE matrix ``G = I/(γh) − J``, ``J = ∂f/∂x``
at the step start::

    G K_i = f(t + α_i h, x + Σ_{j<i} a_ij K_j) + Σ_{j<i} (c_ij / h) K_j + γ_i h ∂f/∂t
    x_next = x + Σ_i m_i K_i

Rodas4 needs one dense factorisation per step where Radau IIA needs one per Newton
iteration on a system three times the size, so it is the closed loop's default with an
MR damper (size and speed of the two: ``benchmarks/README.md``).

:class:`RadauIIA` and :class:`Rodas4` are the ``"radau"`` and ``"rodas4"`` integrators
of :mod:`ocp.integrators.registry`.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.integrators.base import Integrator

__all__ = ["RADAU_A", "RADAU_C", "radau_step", "RadauIIA", "RODAS4", "rosenbrock_step",
           "Rodas4", "IMPLICIT_METHODS"]

#: the registered methods that stay stable on stiff damper states (L-stable)
IMPLICIT_METHODS = ("rodas4", "radau")

_S6 = np.sqrt(6.0)
#: Butcher tableau of 3-stage Radau IIA
RADAU_A = np.array([[(88 - 7 * _S6) / 360, (296 - 169 * _S6) / 1800, (-2 + 3 * _S6) / 225],
                    [(296 + 169 * _S6) / 1800, (88 + 7 * _S6) / 360, (-2 - 3 * _S6) / 225],
                    [(16 - _S6) / 36, (16 + _S6) / 36, 1 / 9]])
RADAU_C = np.array([(4 - _S6) / 10, (4 + _S6) / 10, 1.0])


def radau_step(rhs, nx: int, h: float, newton_iterations: int = 4):
    """Symbolic one-step map of Radau IIA for ``ẋ = rhs(t, x)``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> ẋ`` on CasADi SX (``t`` relative to the step start [s]).
    nx : int
        State size.
    h : float
        Step [s].
    newton_iterations : int
        Newton iterations on the stage equations.

    Returns
    -------
    x, x_next : casadi.SX
        The state symbol and the expression of the state after the step.
    """
    x = ca.SX.sym("x", nx)
    k0 = rhs(0.0, x)
    K = ca.vertcat(k0, k0, k0)

    def residual(K):
        ks = [K[i * nx:(i + 1) * nx] for i in range(3)]
        res = []
        for i in range(3):
            xi = x + h * sum(RADAU_A[i, j] * ks[j] for j in range(3))
            res.append(ks[i] - rhs(RADAU_C[i] * h, xi))
        return ca.vertcat(*res)

    Ks = ca.SX.sym("K", 3 * nx)
    r = residual(Ks)
    update = Ks - ca.solve(ca.jacobian(r, Ks), r)  # one Newton step, symbolic in Ks
    for _ in range(newton_iterations):
        K = ca.substitute(update, Ks, K)
    x_next = x + h * sum(RADAU_A[2, j] * K[j * nx:(j + 1) * nx] for j in range(3))
    return x, x_next


class RadauIIA(Integrator):
    """Radau IIA (order 5) with a fixed number of Newton iterations per step."""

    name = "radau"

    def __init__(self, newton_iterations: int = 4):
        self.newton_iterations = newton_iterations

    def ode_step(self, rhs, nx: int, h: float):
        return radau_step(rhs, nx, h, self.newton_iterations)


def _lower(values, s: int) -> np.ndarray:
    """Strictly lower-triangular ``s×s`` matrix from its row-wise entries."""
    m = np.zeros((s, s))
    m[np.tril_indices(s, -1)] = values
    return m


_A4 = [1.544, 0.9466785280815826, 0.2557011698983284, 3.314825187068521,
       2.896124015972201, 0.9986419139977817, 1.221224509226641, 6.019134481288629,
       12.53708332932087, -0.6878860361058950]
_A4 += _A4[6:10] + [1.0]
#: Rodas4 tableau (``A``, ``C`` strictly lower triangular; ``m`` weights; ``alpha`` stage
#: times; ``gamma`` the row sums of Γ, ``gamma[0]`` its diagonal)
RODAS4 = {
    "A": _lower(_A4, 6),
    "C": _lower([-5.6688, -2.430093356833875, -0.2063599157091915, -0.1073529058151375,
                 -9.594562251023355, -20.47028614809616, 7.496443313967647,
                 -10.24680431464352, -33.99990352819905, 11.70890893206160,
                 8.083246795921522, -7.981132988064893, -31.52159432874371,
                 16.31930543123136, -6.058818238834054], 6),
    "m": np.array(_A4[6:10] + [1.0, 1.0]),
    "alpha": np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0]),
    "gamma": np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0]),
}


def rosenbrock_step(rhs, nx: int, h: float, tableau: dict = RODAS4):
    """Symbolic one-step map of a Rosenbrock method for ``ẋ = rhs(t, x)``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> ẋ`` on CasADi SX (``t`` relative to the step start [s]).
    nx : int
        State size.
    h : float
        Step [s].
    tableau : dict
        ``A``, ``C``, ``m``, ``alpha``, ``gamma`` in the form of the module docstring.

    Returns
    -------
    x, x_next : casadi.SX
    """
    x, t = ca.SX.sym("x", nx), ca.SX.sym("t")
    f = rhs(t, x)  # may hold further symbols (parameters): substituted, never wrapped
    f0, jac, f_t = ca.substitute([f, ca.jacobian(f, x), ca.jacobian(f, t)], [t], [ca.SX(0.0)])
    G = ca.SX.eye(nx) / (tableau["gamma"][0] * h) - jac
    G_inv = ca.inv(G)  # factorised once, applied to every stage
    A, C = tableau["A"], tableau["C"]
    K = []
    for i in range(len(tableau["m"])):
        xi = x + sum(A[i, j] * K[j] for j in range(i)) if i else x
        fi = ca.substitute([f], [t, x], [ca.SX(tableau["alpha"][i] * h), xi])[0] if i else f0
        r = fi + sum(C[i, j] / h * K[j] for j in range(i)) + tableau["gamma"][i] * h * f_t
        K.append(ca.mtimes(G_inv, r))
    return x, x + sum(tableau["m"][j] * K[j] for j in range(len(K)))


class Rodas4(Integrator):
    """Rodas4 (order 4, L-stable, stiffly accurate), linearly implicit: no Newton loop."""

    name = "rodas4"

    def ode_step(self, rhs, nx: int, h: float):
        return rosenbrock_step(rhs, nx, h, RODAS4)
