"""Two other ways to make the dissipative domain convex over a blocked horizon, as MPC step
backends (``step_factory`` of :class:`controllers.mpc.MPC`) for ``bench_mpc_horizon.py``.
Ours (``controllers.mpc``) bounds each block's held force by the dissipative interval at
the block's *mean* predicted velocity. The alternatives:

* :func:`intersect_factory` — each block's force in the dissipative interval at *every*
  predicted sample of the block (the intersection of the per-sample boxes): the plan is
  dissipative sample by sample at the predicted velocities, but where a block's velocity
  changes sign the intersection is ``{0}``;
* :func:`rti_factory` — the damping coefficient as the decision (a real-time iteration,
  one Gauss–Newton step per sample): the bilinear model ``u_k = −b_j v_k`` linearised about
  the previous plan (shifted) and its predicted trajectory,
  ``u_k ≈ −b̄_j v_k − (b_j − b̄_j) v̄_k``; the block's damping is held, so the plan is
  dissipative at every sample by construction, ``b_j ∈ [b_min, b_max]`` is a box, and the
  QP (its Hessian new every sample) is condensed and solved exactly (DAQP) each sample.

Both use the same prediction model, blocks, cost and terminal weight as the MPC (from the
MPC itself); neither is product code: they are the comparison.
"""
from __future__ import annotations

import numpy as np
import numba

from controllers.mpc import terminal_weight

__all__ = ["intersect_factory", "rti_factory"]


def _per_sample_rows(model, lengths, nw, omega_preview: bool):
    """Per-sample damper velocities ``v_k = Vx_k x + Vu_k U + Vw_k ω`` (rows k < N) for the
    block forces ``U`` (one force) and the road data (window with preview, else ``w_k``
    held)."""
    nx = model.nx
    n, nb = int(lengths.sum()), lengths.size
    block = np.repeat(np.arange(nb), lengths)
    Sx, Su, Sw = np.eye(nx), np.zeros((nx, nb)), np.zeros((nx, nw))
    Vx, Vu, Vw = np.zeros((n, nx)), np.zeros((n, nb)), np.zeros((n, nw))
    for k in range(n):
        Vx[k], Vu[k], Vw[k] = model.cv[0] @ Sx, model.cv[0] @ Su, model.cv[0] @ Sw
        Sx, Su, Sw = model.phi @ Sx, model.phi @ Su, model.phi @ Sw
        Su[:, block[k]] += model.bd[:, 0]
        if omega_preview:
            Sw[:, k] += model.l0[:, 0]
            Sw[:, k + 1] += model.l1[:, 0]
        else:
            Sw[:, 0] += model.l0[:, 0] + model.l1[:, 0]
    return np.hstack([Vx, Vw]), Vu, block


class _IntersectStep:
    """The reference step (``controllers.mpc.OSQPStep``) with the per-sample boxes
    intersected over each block (module docstring); one force."""

    def __init__(self, mpc, vehicle, dt, problem, settings, road):
        from controllers.mpc import OSQPStep
        self._inner = OSQPStep(problem, settings, 0, road)
        self.p, self.road = problem, road
        model = mpc.prediction_model(vehicle, dt)
        self.Vd, self.Vu, self.block = _per_sample_rows(model, problem.lengths, problem.nw,
                                                        road is not None)
        self.Vu = self.Vu * problem.unit
        self.solves = 0

    def _bounds(self, v):
        p = self.p
        a, b = -p.b_min[self.block] * v, -p.b_max[self.block] * v
        lo_s, hi_s = np.minimum(a, b), np.maximum(a, b)
        lo, hi = np.full(p.nz, -np.inf), np.full(p.nz, np.inf)
        np.maximum.at(lo, self.block, lo_s)
        np.minimum.at(hi, self.block, hi_s)
        return lo, hi

    def __call__(self, state, k, w, band=None):
        s, p = self._inner, self.p
        road = self.road[k:k + p.nw] if self.road is not None else np.array([w])
        d = np.concatenate([state, road])
        plan = p.shift @ s.plan
        lo, hi = self._bounds(self.Vd @ d + self.Vu @ plan)
        s._solver.update(q=p.G @ d, l=lo, u=hi)
        s._solver.warm_start(x=np.clip(plan, lo, hi))
        res = s._solver.solve(raise_error=False)
        self.solves += 1
        if res.info.status != "solved":
            s.plan = np.zeros(p.nz)
            return -p.fallback @ d, False
        s.plan = res.x
        return np.clip(res.x[:1], lo[:1], hi[:1]) * p.unit[:1], True


def intersect_factory(mpc, vehicle, dt):
    """A ``step_factory`` for ``mpc`` on ``vehicle`` at ``dt``: :class:`_IntersectStep`."""
    return lambda problem, settings, refinements, road: _IntersectStep(
        mpc, vehicle, dt, problem, settings, road)


@numba.njit(cache=False)
def _rti_qp(phi, bd, cv, cz, dz, ez, W, wf, x0, window, road_terms, bk, block, nb):
    """Nominal trajectory with the damping ``bk`` per sample (``x_{k+1} = Φx_k + Bd u_k +
    road_terms_k``, ``u_k = −b_k v_k``) and the Gauss–Newton QP in the block damping steps
    ``δb``: ``(x_N, ∂x_N/∂δb, H, f)`` with the stage cost ``½δbᵀHδb + fᵀδb`` (+ const)."""
    n, nx = bk.size, x0.size
    X = x0.copy()
    M = np.zeros((nx, nb))
    H, f = np.zeros((nb, nb)), np.zeros(nb)
    for i in range(n):
        v = cv @ X
        u = -bk[i] * v
        z = cz @ X + dz * u + ez * window[i]
        ub = -bk[i] * (cv @ M)
        ub[block[i]] -= v
        zb = cz @ M + np.outer(dz, ub)
        for a in range(nb):
            for b in range(a, nb):
                acc = wf * ub[a] * ub[b]
                for r in range(z.size):
                    acc += W[r] * zb[r, a] * zb[r, b]
                H[a, b] += acc
            acc = wf * ub[a] * u
            for r in range(z.size):
                acc += W[r] * zb[r, a] * z[r]
            f[a] += acc
        X = phi @ X + bd * u + road_terms[i]
        M = phi @ M + np.outer(bd, ub)
    for a in range(nb):
        for b in range(a):
            H[a, b] = H[b, a]
    return X, M, H, f


class _RTIStep:
    """The damping-coefficient real-time iteration (module docstring); one force."""

    def __init__(self, mpc, vehicle, dt, problem, road):
        s = mpc.settings
        m = mpc.prediction_model(vehicle, dt)
        self.m, self.road, self.p = m, road, problem
        W = s.cost.weights(vehicle)
        self.W, self.wf = np.diag(W).copy(), float(s.cost.w_force)
        self.P = terminal_weight(m, W, s.cost.R(1))[0]
        self.lengths = problem.lengths
        self.block = np.repeat(np.arange(problem.lengths.size), problem.lengths)
        self.n = int(problem.lengths.sum())
        self.b_min = float(problem.b_min[0] * problem.unit[0])
        self.b_max = float(problem.b_max[0] * problem.unit[0])
        self.b = np.full(problem.lengths.size, self.b_min)
        self.solves = 0

    def __call__(self, state, k, w, band=None):
        import daqp

        m, n, nb = self.m, self.n, self.lengths.size
        window = self.road[k:k + n + 1] if self.road is not None else np.full(n + 1, w)
        per = self.b[self.block]
        b = np.bincount(self.block, np.concatenate([per[1:], per[-1:]])) / self.lengths
        terms = np.outer(window[:-1], m.l0[:, 0]) + np.outer(window[1:], m.l1[:, 0])
        xN, MN, H, f = _rti_qp(m.phi, m.bd[:, 0], m.cv[0], m.cz, m.dz[:, 0], m.ez[:, 0],
                               self.W, self.wf, np.ascontiguousarray(state, dtype=float),
                               window, terms, b[self.block], self.block, nb)
        Mx = np.vstack([MN, np.zeros((1, nb))])
        H = H + Mx.T @ self.P @ Mx
        f = f + Mx.T @ self.P @ np.concatenate([xN, [window[-1]]])
        scale = 1e3                                  # δb in kN·s/m, H normalised
        norm = float(np.max(np.diag(H))) * scale ** 2
        x, _, flag, _ = daqp.solve(np.ascontiguousarray(H * scale ** 2 / norm), f * scale / norm,
                                   np.zeros((0, nb)), (self.b_max - b) / scale,
                                   (self.b_min - b) / scale, np.zeros(0, dtype=np.intc))
        self.solves += 1
        if flag <= 0:
            self.b = np.full(nb, self.b_min)
            return -self.p.fallback @ np.concatenate([state, window[:self.p.nw]]), False
        self.b = np.clip(b + np.asarray(x) * scale, self.b_min, self.b_max)
        return np.array([-self.b[0] * float(m.cv[0] @ state)]), True


def rti_factory(mpc, vehicle, dt):
    """A ``step_factory`` for ``mpc`` on ``vehicle`` at ``dt``: :class:`_RTIStep`."""
    return lambda problem, settings, refinements, road: _RTIStep(mpc, vehicle, dt, problem,
                                                                 road)
