"""Constrained linear MPC on OSQP with the dissipative domain as constraints.

Prediction model: the exact discretisation of the vehicle's own state space
(:meth:`~models.vehicles.LinearModel.discretize`: force held, road first-order hold).
Cost: the :class:`~controllers.ride_cost.RideCost` over ``N`` samples plus the
discrete-Riccati terminal cost of the same cost (unconstrained LQR tail)::

    J = Σ_{k<N} z_kᵀ W z_k + u_kᵀ R u_k + x̃_Nᵀ P x̃_N,   z_k = Cz x_k + Dz u_k + Ez w_k

with ``x̃_N = x_N − e·w_N`` the deviation from the static equilibrium on the road at
the horizon's end (``e = −A⁻¹L``): the stage outputs are all relative (acceleration,
tyre deflection, travel), so the tail must be too, or it would pull the car towards
the road's zero height.

The states are eliminated (condensed QP in the ``N·nu`` forces), so the Hessian is
built and factorised once; each sample only updates the linear term and the bounds.

**Dissipative domain, made convex.** ``u_k`` must lie between ``−b_min v_k`` and
``−b_max v_k`` with ``v_k`` the damper velocity — bilinear in state and force. At
``k = 0`` the velocity is measured, so the bound is exact. For ``k ≥ 1`` the
velocity is taken from the previous plan (shifted one sample), which turns the
constraint into box bounds on each ``u_k``; after solving, the velocities of the new
plan replace them and the QP is solved again (``refinements`` times at most, stopping
early when no predicted velocity changed sign). Always feasible (a box), warm-started.

**Road.** With ``preview`` the road over the horizon is known (a preview sensor);
without it the road is predicted to stay at its current height.

**Fallback.** If OSQP does not report *solved* (or hits its iteration cap), the
sample uses the clipped LQR of the same cost, and :meth:`MPC.fallback_count` counts
it. Whatever the QP says, the simulator passes the demand through the actuators, so
the applied force is always dissipative.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import osqp
from scipy import sparse
from scipy.linalg import solve_discrete_are

from controllers.base import NumericController
from controllers.ride_cost import WEIGHTINGS, RideCost, wk_augmented
from models._validation import check_choice, check_memory

__all__ = ["MPCSettings", "MPC", "condensed_prediction"]

_FORCE_SCALE = 1e3  # N per QP unit: decision variables are forces in kN


def _start_bytes(n: int, nxa: int, nu: int) -> int:
    """Peak bytes of :meth:`MPC.start` for horizon ``n``, ``nxa`` prediction states.

    Counted at the OSQP setup, where all of these are alive (doubles): the stacks Sx, Su,
    Sw, ``(n+1)·nxa·(nxa + n·nu + n + 1)``; H, its scaled copy, its upper triangle and
    Vu, ``4·m²`` with ``m = n·nu``; Fx|Fw, G and V, ``3·m·(nxa + n + 1)``; the triangle in
    CSC and OSQP's copy, KKT matrix and factor, ``4·m²`` (measured 3.3–3.8·m² on the
    quarter car, the seat model and with Wk). The total is within 5 % of the peak
    resident memory measured for N = 250…2000.
    """
    m, d = n * nu, nxa + n + 1
    return 8 * ((n + 1) * nxa * (nxa + m + n + 1) + 8 * m * m + 3 * m * d)


@dataclass(frozen=True)
class MPCSettings:
    """Settings of :class:`MPC`.

    Attributes
    ----------
    horizon : int
        Prediction horizon ``N`` [samples] (default 20, i.e. 20 ms at dt = 1 ms).
    preview : bool
        Use the road over the horizon (preview sensor) instead of holding it.
    cost : RideCost
        Stage cost weights.
    refinements : int
        Extra QP solves with the re-predicted damper velocities (default 1).
    max_iter : int
        OSQP iteration cap per solve (reaching it falls back to clipped LQR).
    eps : float
        OSQP absolute and relative tolerance (in kN).
    weighting : {"none", "Wk"}
        Weight the ISO 2631-1 Wk-filtered comfort acceleration: the filter's states
        join the prediction model, and the controller runs the filter on the
        acceleration it computes with the force the actuator delivers.
    """

    horizon: int = 20
    preview: bool = False
    cost: RideCost = field(default_factory=RideCost)
    refinements: int = 1
    max_iter: int = 200
    eps: float = 1e-4
    weighting: str = "none"

    def __post_init__(self):
        for name, lo in (("horizon", 1), ("refinements", 0), ("max_iter", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
        if not isinstance(self.cost, RideCost):
            raise ValueError(f"cost must be a RideCost, got {self.cost!r}")
        if not (np.isfinite(self.eps) and 0 < self.eps < 1):
            raise ValueError(f"eps must lie in (0, 1), got {self.eps!r}")
        check_choice("weighting", self.weighting, WEIGHTINGS)


def condensed_prediction(phi, bd, l0, l1, n: int):
    """Stacked predictions ``x_k = Sx_k x0 + Su_k U + Sw_k W`` for ``k = 0 … n``.

    ``U = [u_0; …; u_{n−1}]`` (``n·nu``), ``W = [w_0; …; w_n]`` (``n + 1``).

    Returns
    -------
    Sx : ndarray, shape (n+1, nx, nx)
    Su : ndarray, shape (n+1, nx, n·nu)
    Sw : ndarray, shape (n+1, nx, n+1)
    """
    nx, nu = bd.shape
    Sx = np.zeros((n + 1, nx, nx))
    Su = np.zeros((n + 1, nx, n * nu))
    Sw = np.zeros((n + 1, nx, n + 1))
    Sx[0] = np.eye(nx)
    for k in range(n):
        Sx[k + 1] = phi @ Sx[k]
        Su[k + 1] = phi @ Su[k]
        Su[k + 1][:, k * nu:(k + 1) * nu] += bd
        Sw[k + 1] = phi @ Sw[k]
        Sw[k + 1][:, k] += l0[:, 0]
        Sw[k + 1][:, k + 1] += l1[:, 0]
    return Sx, Su, Sw


class MPC(NumericController):
    """Semi-active MPC stepped by the simulator (stepping mode)."""

    def __init__(self, settings: MPCSettings | None = None):
        self.settings = settings or MPCSettings()
        if not isinstance(self.settings, MPCSettings):
            raise ValueError(f"settings must be an MPCSettings, got {self.settings!r}")
        self.name = "mpc-preview" if self.settings.preview else "mpc"
        self.solve_times: list = []
        self._fallbacks = 0

    @property
    def label(self) -> str:
        s = self.settings
        extras = (", preview" if s.preview else "") + (", Wk" if s.weighting == "Wk" else "")
        return f"MPC (N = {s.horizon}{extras})"

    def _prediction_model(self, vehicle, dt: float):
        """``(Φ, Bd, L0, L1, Cz, Dz, Ez, e, Cv)``, augmented with the Wk filter if used.

        ``e`` is the state at rest on a road raised by 1 m, ``v = Cv·state``.
        """
        lin = vehicle.linear
        phi, bd, l0, l1 = lin.discretize(dt)
        Cz, Dz, Ez = self.settings.cost.outputs(vehicle)
        e = vehicle.road_equilibrium
        Cv = vehicle.damper_velocity_matrix()
        self._wk = None
        if self.settings.weighting == "Wk":
            aug = wk_augmented(phi, bd, (l0, l1), Cz, Dz, Ez, dt)
            nf = aug.filter_A.shape[0]
            # the filter run on the delivered force's acceleration a_k = Ca x + Da u + Ea w
            self._wk = (aug.filter_A, aug.filter_B, Cz[0], Dz[0], Ez[0, 0])
            phi, bd, (l0, l1) = aug.transition, aug.force_input, aug.road_inputs
            Cz, Dz, Ez = aug.Cz, aug.Dz, aug.Ez
            e = np.concatenate([e, np.zeros(nf)])
            Cv = np.hstack([Cv, np.zeros((vehicle.nu, nf))])
        return phi, bd, l0, l1, Cz, Dz, Ez, e, Cv

    def memory_bytes(self, vehicle, dt: float) -> int:
        """Peak bytes :meth:`start` allocates: the dense condensed QP grows with the
        horizon squared (see :func:`_start_bytes`)."""
        nxa = self._prediction_model(vehicle, dt)[0].shape[0]
        return _start_bytes(self.settings.horizon, nxa, vehicle.nu)

    def start(self, vehicle, dt: float, actuators: tuple, road_samples: np.ndarray) -> None:
        s, cost = self.settings, self.settings.cost
        n, nu = s.horizon, vehicle.nu
        phi, bd, l0, l1, Cz, Dz, Ez, e, Cv = self._prediction_model(vehicle, dt)
        check_memory(f"{self.label}'s condensed QP", _start_bytes(n, phi.shape[0], nu),
                     "shorten the horizon (the matrices grow with its square)")
        W, R = cost.W, cost.R(nu)
        # terminal cost: discrete Riccati of the same stage cost (with its cross term)
        Q, S, Rr = Cz.T @ W @ Cz, Cz.T @ W @ Dz, Dz.T @ W @ Dz + R
        P = solve_discrete_are(phi, bd, Q, Rr, s=S)
        self._K = np.linalg.solve(Rr + bd.T @ P @ bd, bd.T @ P @ phi + S.T)  # LQR fallback
        Sx, Su, Sw = condensed_prediction(phi, bd, l0, l1, n)
        # stacked outputs z_k (k < n) and terminal state, affine in U
        H = np.zeros((n * nu, n * nu))
        Fx = np.zeros((n * nu, phi.shape[0]))
        Fw = np.zeros((n * nu, n + 1))
        for k in range(n):
            Eu = np.zeros((nu, n * nu))
            Eu[:, k * nu:(k + 1) * nu] = np.eye(nu)
            Zu = Cz @ Su[k] + Dz @ Eu
            Zx = Cz @ Sx[k]
            Zw = Cz @ Sw[k]
            Zw[:, k] += Ez[:, 0]
            H += Zu.T @ W @ Zu + Eu.T @ R @ Eu
            Fx += Zu.T @ W @ Zx
            Fw += Zu.T @ W @ Zw
        # terminal cost on the deviation from the static equilibrium on the road at
        # the horizon's end, x_N − e·w_N (e: the plant at rest on a raised road)
        SwN = Sw[n].copy()
        SwN[:, n] -= e
        H += Su[n].T @ P @ Su[n]
        Fx += Su[n].T @ P @ Sx[n]
        Fw += Su[n].T @ P @ SwN
        scale = _FORCE_SCALE
        self._norm = float(np.max(np.abs(np.diag(H)))) * scale ** 2
        self._H = H * scale ** 2 / self._norm
        # damper velocities along the plan: v_k = Cv (Sx_k x0 + Su_k U + Sw_k W)
        # everything affine in the measured data d = [x; W] as one matrix each
        self._G = np.hstack([Fx, Fw]) * scale / self._norm  # linear term q = G d
        self._V = np.vstack([np.hstack([Cv @ Sx[k], Cv @ Sw[k]]) for k in range(n)])
        self._Vu = np.vstack([Cv @ Su[k] for k in range(n)]) * scale  # (n·nu, n·nu)
        self._bmin = np.tile([a.b_min for a in actuators], n) / scale
        self._bmax = np.tile([a.b_max for a in actuators], n) / scale
        self._road, self._n, self._nu = np.asarray(road_samples, float), n, nu
        self._solver = osqp.OSQP()
        self._solver.setup(sparse.csc_matrix(np.triu(self._H)), np.zeros(n * nu),
                           sparse.identity(n * nu, format="csc"), -np.ones(n * nu),
                           np.ones(n * nu), verbose=False, warm_starting=True, polishing=False,
                           eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter,
                           adaptive_rho=True, check_termination=5)
        self._plan = np.zeros(n * nu)
        self._xf = np.zeros(phi.shape[0] - vehicle.nx)  # Wk filter states (if any)
        self._e = e  # equilibrium per metre of road height (fallback LQR acts on x − e·w)
        self._cv0 = Cv[:, :vehicle.nx]
        self._limits = (np.array([a.b_min for a in actuators]),
                        np.array([a.b_max for a in actuators]))
        self.solve_times, self._fallbacks = [], 0

    def _road_window(self, k: int, w: float) -> np.ndarray:
        n = self._n
        if not self.settings.preview:
            return np.full(n + 1, w)
        window = self._road[k:k + n + 1]
        return np.concatenate([window, np.full(n + 1 - window.size, window[-1])])

    def _bounds(self, v: np.ndarray):
        """Box bounds [kN] on every u_k from the damper velocities ``v`` (n·nu,) [m/s]."""
        a, b = -self._bmin * v, -self._bmax * v
        return np.minimum(a, b), np.maximum(a, b)

    def step(self, k: int, x: np.ndarray, w: float) -> np.ndarray:
        start = time.perf_counter()
        nu = self._nu
        state = np.concatenate([x, self._xf]) if self._wk else x
        d = np.concatenate([state, self._road_window(k, w)])
        q = self._G @ d
        v_free = self._V @ d  # damper velocities along the horizon without force
        plan = np.concatenate([self._plan[nu:], self._plan[-nu:]])  # shifted previous plan
        v = v_free + self._Vu @ plan
        v[:nu] = v_free[:nu]  # measured at k = 0: the first bound is exact
        solved = None
        for i in range(self.settings.refinements + 1):
            lo, hi = self._bounds(v)
            if i == 0:
                self._solver.update(q=q, l=lo, u=hi)
            else:
                self._solver.update(l=lo, u=hi)
            self._solver.warm_start(x=np.clip(plan, lo, hi))
            res = self._solver.solve(raise_error=False)
            if res.info.status != "solved":
                solved = None
                break
            solved = plan = res.x
            v_new = v_free + self._Vu @ solved
            v_new[:nu] = v_free[:nu]
            changed = float(np.min(v_new * v)) < 0.0  # a predicted velocity changed sign
            v = v_new
            if not changed:
                break
        if solved is None:
            self._fallbacks += 1
            u = -self._K @ (state - self._e * w)
            self._plan = np.zeros_like(self._plan)
        else:
            self._plan = solved
            u = solved[:nu] * _FORCE_SCALE
        if self._wk:
            self._run_filter(x, u, w)
        self.solve_times.append(time.perf_counter() - start)
        return u

    def _run_filter(self, x, u, w) -> None:
        """Advance the Wk filter with the acceleration of the force the actuator delivers."""
        afd, bfd, ca_, da, ea = self._wk
        v = self._cv0 @ x
        a, b = -self._limits[0] * v, -self._limits[1] * v
        delivered = np.clip(u, np.minimum(a, b), np.maximum(a, b))
        acc = ca_ @ x + da @ delivered + ea * w
        self._xf = afd @ self._xf + bfd[:, 0] * acc

    def fallback_count(self) -> int:
        return self._fallbacks

    def run_info(self) -> dict:
        """Per-sample solve time [s] (median, p99, max) of the last run."""
        t = np.asarray(self.solve_times)
        if t.size == 0:
            return {}
        return {"solve_time_median": float(np.median(t)),
                "solve_time_p99": float(np.percentile(t, 99)), "solve_time_max": float(t.max())}
