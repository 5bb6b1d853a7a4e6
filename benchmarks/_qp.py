"""The QPs our MPC solves, recorded along a closed-loop run and replayed by other solvers
(the peers of ``bench_mpc.py``).

Each sample of :class:`controllers.mpc.MPC` solves one to ``refinements + 1`` box QPs in
the condensed block forces ``U`` (Jacobi-scaled units, kN for the applied force)::

    minimise ½ Uᵀ H U + qᵀ U   subject to   l ≤ U ≤ u

with ``H`` fixed for the run (``MPC.problem``, built in ``MPC.start``) and ``q``, ``l``,
``u`` new each time, warm-started from the shifted previous plan. :class:`RecordingMPC`
runs the Python-driven reference step (:class:`controllers.mpc.OSQPStep`) and wraps its
private ``osqp.OSQP`` in a proxy that keeps every solved QP: ``q``, ``l``, ``u``, the warm
start and OSQP's answer. The replays solve exactly that sequence again, each QP timed with
``time.perf_counter`` around the solver's Python calls (data update, warm start, solve).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

from controllers.mpc import MPC, osqp_settings

__all__ = ["QP", "RecordingMPC", "replay_osqp", "replay_daqp", "objective"]


@dataclass
class QP:
    """One recorded QP: its data, the warm start and what OSQP returned in the run."""

    step: int
    q: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    warm: np.ndarray
    x: np.ndarray
    status: str
    iterations: int


class _Recorder:
    """Proxy around the MPC's ``osqp.OSQP``: forwards every call, records each solve."""

    def __init__(self, solver, log: list, step: list):
        self._s, self._log, self._step = solver, log, step
        self._q = self._l = self._u = self._warm = None

    def update(self, q=None, l=None, u=None):  # noqa: E741 (OSQP's argument names)
        if q is not None:
            self._q = np.array(q, dtype=float)
        if l is not None:
            self._l = np.array(l, dtype=float)
        if u is not None:
            self._u = np.array(u, dtype=float)
        kw = {k: v for k, v in (("q", q), ("l", l), ("u", u)) if v is not None}
        return self._s.update(**kw)

    def warm_start(self, x=None, y=None):
        self._warm = None if x is None else np.array(x, dtype=float)
        kw = {k: v for k, v in (("x", x), ("y", y)) if v is not None}
        return self._s.warm_start(**kw)

    def solve(self, *args, **kwargs):
        res = self._s.solve(*args, **kwargs)
        self._log.append(QP(self._step[0], self._q.copy(), self._l.copy(), self._u.copy(),
                            self._warm.copy(), np.array(res.x, dtype=float),
                            str(res.info.status), int(res.info.iter)))
        return res


class RecordingMPC(MPC):
    """:class:`MPC` on its Python-driven reference step, unchanged, with every QP it solves
    recorded in ``qps`` and its Hessian and OSQP settings kept (``H``, ``osqp_settings``)."""

    def start(self, *args, **kwargs):
        super().start(*args, **kwargs)
        self.qps, self._k = [], [0]
        self.H = self.problem.H.copy()
        self.osqp_settings = osqp_settings(self.settings.eps, self.settings.max_iter)
        self.backend._solver = _Recorder(self.backend._solver, self.qps, self._k)

    def step(self, k, x, w):
        self._k[0] = k
        return super().step(k, x, w)


def objective(H, qp: QP, x) -> float:
    return float(0.5 * x @ H @ x + qp.q @ x)


def replay_osqp(H, qps, settings: dict):
    """Solve the recorded sequence with a fresh ``osqp.OSQP`` set up as the MPC sets it
    up (``settings``), warm-started from each recorded warm start. Returns per-QP wall
    times [s], OSQP's own solve times [s], solutions, iterations and statuses."""
    n = H.shape[0]
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(np.triu(H)), np.zeros(n), sparse.identity(n, format="csc"),
                 -np.ones(n), np.ones(n), **settings)
    wall, inner, xs, iters, status = [], [], [], [], []
    for qp in qps:
        t0 = time.perf_counter()
        solver.update(q=qp.q, l=qp.lo, u=qp.hi)
        solver.warm_start(x=qp.warm)
        res = solver.solve(raise_error=False)
        wall.append(time.perf_counter() - t0)
        inner.append(float(res.info.solve_time))
        xs.append(np.array(res.x, dtype=float))
        iters.append(int(res.info.iter))
        status.append(str(res.info.status))
    return dict(wall=np.array(wall), inner=np.array(inner), x=xs, iterations=np.array(iters),
                status=status)


def replay_daqp(H, qps, settings: dict | None = None):
    """Solve the recorded sequence with DAQP (dense active set): one ``daqp.Model`` set up
    with ``H`` and box bounds, then ``update(f, bupper, blower)`` and ``solve()`` per QP
    (the previous active set is its warm start). Same returns as :func:`replay_osqp`."""
    import daqp

    n = H.shape[0]
    H = np.ascontiguousarray(H, dtype=float)
    model = daqp.Model()
    first = qps[0]
    model.setup(H, first.q.copy(), np.zeros((0, n)), first.hi.copy(), first.lo.copy())
    if settings:
        model.settings = settings
    wall, inner, xs, iters, status = [], [], [], [], []
    for qp in qps:
        t0 = time.perf_counter()
        model.update(f=qp.q, bupper=qp.hi, blower=qp.lo)
        x, _, flag, info = model.solve()
        wall.append(time.perf_counter() - t0)
        inner.append(float(info["solve_time"]))
        xs.append(np.array(x, dtype=float))
        iters.append(int(info["iterations"]))
        status.append("solved" if flag > 0 else f"exitflag {flag}")
    return dict(wall=np.array(wall), inner=np.array(inner), x=xs, iterations=np.array(iters),
                status=status)
