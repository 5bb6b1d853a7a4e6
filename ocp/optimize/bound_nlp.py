"""The transcription of the clairvoyant bound: one sparse NLP over the whole road.

With the road known in advance, the damping coefficients ``b_k ∈ [b_min, b_max]`` (one
per controllable damper) at every sample are the decisions of ONE nonlinear program::

    min   Σ_k ℓ(z_k, u_k)·dt,     ℓ = zᵀWz + w_force·|u|²    (controllers.ride_cost)
    s.t.  x_{k+1} = Φ x_k + Bd u_k + L0 w_k + L1 w_{k+1}        (exact discretisation)
          u_k = −b_k ⊙ v_rel(x_k)                               (the dissipative domain)
          b_min ≤ b_k ≤ b_max,   x_0 = the static equilibrium on the road at t = 0

for ``k = 0 … N−1``, ``z_k = Cz x_k + Dz u_k + Ez w_k``. The transcription is direct
(multiple shooting on the exact sampled model: every ``x_1 … x_N`` is a variable and the
one-sample dynamics are equality constraints), written as whole-horizon sparse matrix
expressions in CasADi ``MX`` rather than an ``SX`` graph or a ``Function.map`` of the
one-sample step, which build and differentiate more slowly (``benchmarks/README.md``).
Variables are scaled: states by their largest magnitude on the passive run, ``b`` onto
``[0, 1]``, and the objective by the passive run's cost.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["BoundProblem", "bound_problem", "bound_solver", "scaled_guess", "decode"]


@dataclass(frozen=True)
class BoundProblem:
    """The sampled problem and its scaling (SI, ``n`` samples of ``dt`` seconds).

    Attributes
    ----------
    w : ndarray, shape (n + 1,)
        Road at the sample times [m].
    x0 : ndarray, shape (nx,)
        Initial state (the simulator's start).
    phi, bd, l0, l1 : ndarray
        Exact discretisation (:meth:`models.vehicles.LinearModel.discretize`).
    cv, cz, dz, ez : ndarray
        ``v_rel = Cv x`` and the cost's outputs ``z = Cz x + Dz u + Ez w``.
    weights : ndarray
        ``W`` of the cost; ``w_force`` its force weight [1/N²].
    b_min, b_max, b_span : ndarray, shape (nu,)
        Damping limits [N·s/m]; ``b_span`` is 1 where a coefficient is fixed.
    x_scale : ndarray, shape (nx,)
        State scale (largest magnitude on the passive run, 1 where zero).
    j_scale : float
        Objective scale (the passive run's cost, 1 if zero).
    """

    dt: float
    n: int
    w: np.ndarray
    x0: np.ndarray
    phi: np.ndarray
    bd: np.ndarray
    l0: np.ndarray
    l1: np.ndarray
    cv: np.ndarray
    cz: np.ndarray
    dz: np.ndarray
    ez: np.ndarray
    weights: np.ndarray
    w_force: float
    b_min: np.ndarray
    b_max: np.ndarray
    b_span: np.ndarray
    x_scale: np.ndarray
    j_scale: float

    @property
    def nx(self) -> int:
        return self.phi.shape[0]

    @property
    def nu(self) -> int:
        return self.bd.shape[1]

    def next_state(self, x: np.ndarray, b: np.ndarray, k: int) -> np.ndarray:
        """``x_{k+1}`` from ``x_k`` with the damping ``b_k`` held (the simulator's step)."""
        u = -b * (self.cv @ x)
        return (self.phi @ x + self.bd @ u + self.l0[:, 0] * self.w[k]
                + self.l1[:, 0] * self.w[k + 1])


def bound_problem(vehicle, actuators, cost, w: np.ndarray, dt: float, passive,
                  j_passive: float) -> BoundProblem:
    """The problem on road samples ``w`` (``n + 1``), scaled by the ``passive`` run."""
    phi, bd, l0, l1 = vehicle.linear.discretize(dt)  # the simulator's zoh step
    cz, dz, ez = cost.outputs(vehicle)
    b_min = np.array([a.b_min for a in actuators])
    b_max = np.array([a.b_max for a in actuators])
    xs = np.max(np.abs(passive.x), axis=0)
    return BoundProblem(
        dt=dt, n=w.size - 1, w=w, x0=passive.x[0], phi=phi, bd=bd, l0=l0, l1=l1,
        cv=vehicle.damper_velocity_matrix(), cz=cz, dz=dz, ez=ez, weights=cost.W,
        w_force=cost.w_force, b_min=b_min, b_max=b_max,
        b_span=np.where(b_max > b_min, b_max - b_min, 1.0),
        x_scale=np.where(xs > 0.0, xs, 1.0), j_scale=j_passive if j_passive > 0.0 else 1.0)


def _nlp(p: BoundProblem) -> dict:
    """The NLP in scaled variables: ``x = S ξ``, ``b = b_min + b_span·β``, ``β ∈ [0, 1]``."""
    n, w = p.n, p.w
    S = ca.diag(ca.DM(p.x_scale))
    S_inv = ca.diag(ca.DM(1.0 / p.x_scale))
    xi = ca.MX.sym("xi", p.nx, n)          # ξ_1 … ξ_N
    beta = ca.MX.sym("beta", p.nu, n)      # β_0 … β_{N−1}
    x_prev = ca.mtimes(S, ca.horzcat(ca.DM(p.x0 / p.x_scale), xi[:, :-1]))  # x_0 … x_{N−1}
    v = ca.mtimes(ca.DM(p.cv), x_prev)                                       # v_rel,k
    b = ca.mtimes(ca.diag(ca.DM(p.b_span)), beta) + ca.repmat(ca.DM(p.b_min), 1, n)
    u = -b * v                                                               # u_k = −b_k v_rel,k
    road_terms = ca.DM(p.l0 @ w[None, :-1] + p.l1 @ w[None, 1:])             # L0 w_k + L1 w_{k+1}
    x_next = ca.mtimes(ca.DM(p.phi), x_prev) + ca.mtimes(ca.DM(p.bd), u) + road_terms
    defects = xi - ca.mtimes(S_inv, x_next)                                  # scaled like ξ
    z = ca.mtimes(ca.DM(p.cz), x_prev) + ca.mtimes(ca.DM(p.dz), u) + ca.DM(p.ez @ w[None, :-1])
    stage = ca.sum1(z * ca.mtimes(ca.DM(p.weights), z)) + p.w_force * ca.sum1(u * u)
    objective = ca.sum2(stage) * (p.dt / p.j_scale)
    return {"x": ca.vertcat(ca.vec(xi), ca.vec(beta)), "f": objective, "g": ca.vec(defects)}


def bound_solver(p: BoundProblem, ipopt: dict, callback=None):
    """``(solver, bounds)``: the IPOPT solver of the NLP and its variable bounds
    (``lbx``, ``ubx``, ``lbg``, ``ubg``); ``ipopt`` are IPOPT's options, ``callback`` an
    optional ``casadi.Callback`` called at every iteration."""
    opts = {"print_time": False, "show_eval_warnings": False,
            "ipopt": {"print_level": 0, "sb": "yes", **ipopt}}
    if callback is not None:
        opts["iteration_callback"] = callback
    solver = ca.nlpsol("clairvoyant_bound", "ipopt", _nlp(p), opts)
    hi_beta = np.where(p.b_max > p.b_min, 1.0, 0.0)  # a fixed coefficient has β = 0
    bounds = {"lbx": np.concatenate([np.full(p.nx * p.n, -np.inf), np.zeros(p.nu * p.n)]),
              "ubx": np.concatenate([np.full(p.nx * p.n, np.inf), np.tile(hi_beta, p.n)]),
              "lbg": 0.0, "ubg": 0.0}
    return solver, bounds


def scaled_guess(p: BoundProblem, x_guess: np.ndarray, b_guess: np.ndarray) -> np.ndarray:
    """The NLP's variables for states ``x_1 … x_N`` (n, nx) and damping ``b`` (n, nu)."""
    return np.concatenate([(x_guess / p.x_scale).ravel(),
                           ((b_guess - p.b_min) / p.b_span).ravel()])


def decode(p: BoundProblem, opt: np.ndarray):
    """``(x_1 … x_N, b_0 … b_{N−1})`` in SI from the NLP's variables."""
    x = opt[:p.nx * p.n].reshape(p.n, p.nx) * p.x_scale
    b = np.clip(p.b_min + p.b_span * opt[p.nx * p.n:].reshape(p.n, p.nu), p.b_min, p.b_max)
    return x, b
