"""The MPC's per-sample step driven from Python through OSQP's interface: the reference.

One sample, given the data ``d = [x; ω]`` (:class:`~controllers.mpc.prediction.MPCProblem`)
and the previous plan ``U⁻``:

1. ``q = G d``; the previous plan moved one sample on, ``Ū = M U⁻``; the block-mean
   damper velocities it predicts, ``v̄ = V_d d + V_u Ū`` (the first block's is measured);
2. box bounds ``lo ≤ U ≤ hi`` from ``v̄`` (:meth:`MPCProblem.bounds`), OSQP warm-started
   from ``Ū`` clipped into them;
3. **refinements** (a fixed-point iteration on the bounds): re-predict ``v̄`` with the new
   plan; unless the plan meets the bounds of its own velocities (to ``tol``), solve again
   with them (at most ``refinements`` times); always feasible (a box);
4. the applied force is the first block's, ``u = unit_0·U_0`` [N], clipped into its bounds
   (exact: the measured velocity's; OSQP's ``x`` meets them only to its tolerance); if OSQP
   does not report *solved* (or hits ``max_iter``), the fallback LQR of the same cost,
   ``u = −K_f d``, and the plan restarts from zero.

:func:`osqp_settings` are OSQP's settings for both this step and the compiled one
(:mod:`ocp.codegen.mpc`, OSQP's own code generation), which must agree with it to the
QP's tolerance: rho adapts on a fixed iteration interval (deterministic, not time-based).
"""
from __future__ import annotations

import numpy as np
import osqp
from scipy import sparse

from controllers.mpc.prediction import MPCProblem

__all__ = ["OSQPStep", "osqp_settings", "ADAPTIVE_RHO_INTERVAL"]

#: OSQP iterations between rho updates (OSQP's default is time-based, not reproducible)
ADAPTIVE_RHO_INTERVAL = 25


def osqp_settings(eps: float, max_iter: int) -> dict:
    """OSQP's settings of the MPC's QPs (absolute and relative tolerance ``eps`` in QP
    units: kN for the applied force)."""
    return dict(verbose=False, warm_starting=True, polishing=False, eps_abs=eps, eps_rel=eps,
                max_iter=int(max_iter), adaptive_rho=1,
                adaptive_rho_interval=ADAPTIVE_RHO_INTERVAL, check_termination=5,
                scaled_termination=False)


class OSQPStep:
    """The step of the module docstring on ``osqp.OSQP`` (the Python-driven reference).

    Parameters
    ----------
    problem : MPCProblem
    settings : dict
        :func:`osqp_settings`.
    refinements : int
        Extra solves with re-predicted velocities (step 3).
    road : ndarray or None
        With preview, the road samples padded by the horizon (the window at sample ``k``
        is ``road[k : k + nw]``); ``None``: the road data is the current height.

    Attributes
    ----------
    solves : int
        QPs solved since construction.
    """

    backend = "python"

    def __init__(self, problem: MPCProblem, settings: dict, refinements: int,
                 road: np.ndarray | None = None):
        self.problem, self.refinements, self.road = problem, int(refinements), road
        self.tol = 10.0 * settings["eps_abs"]
        nz = problem.nz
        self._solver = osqp.OSQP()
        self._solver.setup(sparse.csc_matrix(np.triu(problem.H)), np.zeros(nz),
                           sparse.identity(nz, format="csc"), -np.ones(nz), np.ones(nz),
                           **settings)
        self.plan = np.zeros(nz)
        self.solves = 0

    def __call__(self, state: np.ndarray, k: int, w: float, band=None):
        """``(u [N] (nu,), solved)`` at sample ``k`` for the state and road height ``w``;
        ``band`` as :meth:`MPCProblem.bounds`."""
        p = self.problem
        road = self.road[k:k + p.nw] if self.road is not None else np.array([w])
        d = np.concatenate([state, road])
        q = p.G @ d
        v_free = p.Vd @ d
        plan = p.shift @ self.plan
        v = v_free + p.Vu @ plan
        solved = None
        for i in range(self.refinements + 1):
            lo, hi = p.bounds(v, band)
            if i == 0:
                self._solver.update(q=q, l=lo, u=hi)
            else:
                self._solver.update(l=lo, u=hi)
            self._solver.warm_start(x=np.clip(plan, lo, hi))
            res = self._solver.solve(raise_error=False)
            self.solves += 1
            if res.info.status != "solved":
                solved = None
                break
            solved = plan = res.x
            v = v_free + p.Vu @ solved
            lo, hi = p.bounds(v, band)
            if np.all((solved >= lo - self.tol) & (solved <= hi + self.tol)):
                break  # a fixed point: the plan meets the bounds of its own velocities
        if solved is None:
            self.plan = np.zeros(p.nz)
            return -p.fallback @ d, False
        self.plan = solved
        first = np.clip(solved[:p.nu], lo[:p.nu], hi[:p.nu])  # OSQP's x meets a bound to eps
        return first * p.unit[:p.nu], True
