"""Hand-written closed loops on the exact discretisation, in plain numpy and in numba:
the code an engineer writes when the simulation has to be fast (the peers of
``bench_controlled_loop.py``).

Both integrate ``x_{k+1} = Φ x_k + Bd u_k + L0 w_k + L1 w_{k+1}`` (``Φ, Bd, L0, L1`` from
``vehicle.linear.discretize(dt)``: force held, road first-order hold) with the force

    u*_k = law(x_k, w_k),   u_k = clip(u*_k, min(−b_min v, −b_max v), max(−b_min v, −b_max v))

(``v = ẋs − ẋu``; the dissipative domain of ``SemiActiveActuator.delivered_force``) and
return the states ``x_0 … x_N``, the applied forces and the outputs body acceleration,
tyre deflection and suspension travel at ``t_0 … t_{N−1}`` from the linear model's
``C x + D u + E w``. Laws (one ``kind`` code each, ``params`` a flat float array):

* 0 skyhook, continuous: ``u* = −c_sky·ẋs`` — ``params = [c_sky]``;
* 1 LQR on the deviation from the static equilibrium: ``u* = −K (x − e·w)`` —
  ``params = [K, e]``;
* 2 fuzzy smooth surface: ``u* = f_max·μxᵀ C μv / (Σμx Σμv)``, ``μ`` Gaussian sets of
  ``sat(xs/x_scale)``, ``sat(ẋs/v_scale)`` — ``params = [f_max, x_scale, v_scale, σ,
  centres(7), C(49)]``.
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["OUTPUTS", "SKYHOOK", "LQR", "FUZZY", "LoopModel", "numpy_loop", "numba_loop",
           "numba_batch", "batch_outputs", "ZeroCopy"]

OUTPUTS = ("body_acc", "tire_deflection", "suspension_travel")
SKYHOOK, LQR, FUZZY = 0, 1, 2


class LoopModel:
    """The numbers both loops need, read from the vehicle and the actuator."""

    def __init__(self, vehicle, actuator, dt: float):
        lin = vehicle.linear
        phi, bd, l0, l1 = lin.discretize(dt)
        self.phi = np.ascontiguousarray(phi)
        self.bd, self.l0, self.l1 = bd[:, 0].copy(), l0[:, 0].copy(), l1[:, 0].copy()
        rows = [vehicle.output_names.index(name) for name in OUTPUTS]
        self.cy = np.ascontiguousarray(lin.C[rows])
        self.dy, self.ey = lin.D[rows, 0].copy(), lin.E[rows, 0].copy()
        self.b_min, self.b_max = float(actuator.b_min), float(actuator.b_max)

    def arrays(self):
        return self.phi, self.bd, self.l0, self.l1, self.cy, self.dy, self.ey


# --------------------------------------------------------------------------- numpy


def _numpy_law(kind: int, params: np.ndarray):
    """``law(x, w) -> u*`` as a plain Python/numpy function."""
    if kind == SKYHOOK:
        c_sky = params[0]
        return lambda x, w: -c_sky * x[1]
    if kind == LQR:
        K, e = params[:4], params[4:8]
        return lambda x, w: -(K @ (x - e * w))
    f_max, xs, vs, sigma = params[:4]
    centres, C = params[4:11], params[11:60].reshape(7, 7)
    den = 2.0 * sigma * sigma

    def fuzzy(x, w):
        mx = np.exp(-(min(max(x[0] / xs, -1.0), 1.0) - centres) ** 2 / den)
        mv = np.exp(-(min(max(x[1] / vs, -1.0), 1.0) - centres) ** 2 / den)
        return f_max * (mx @ C @ mv) / (mx.sum() * mv.sum())

    return fuzzy


def numpy_loop(m: LoopModel, kind: int, params, x0, w):
    """``(X (N+1, nx), U (N,), Y (N, 3))`` with a Python loop over the samples."""
    law = _numpy_law(kind, np.asarray(params, dtype=float))
    phi, bd, l0, l1 = m.phi, m.bd, m.l0, m.l1
    b_lo, b_hi = -m.b_min, -m.b_max
    n = w.size - 1
    X = np.empty((n + 1, x0.size))
    U = np.empty(n)
    X[0] = x = x0
    for k in range(n):
        ud = law(x, w[k])
        v = x[1] - x[3]
        a, b = b_lo * v, b_hi * v
        u = min(max(ud, min(a, b)), max(a, b))
        U[k] = u
        x = X[k + 1] = phi @ x + bd * u + l0 * w[k] + l1 * w[k + 1]
    Y = X[:-1] @ m.cy.T + np.outer(U, m.dy) + np.outer(w[:-1], m.ey)
    return X, U, Y


# --------------------------------------------------------------------------- numba


@numba.njit(cache=False)
def _law(kind, x, w, p, mx, mv):
    if kind == 0:
        return -p[0] * x[1]
    if kind == 1:
        s = 0.0
        for i in range(4):
            s += p[i] * (x[i] - p[4 + i] * w)
        return -s
    xn = min(max(x[0] / p[1], -1.0), 1.0)
    vn = min(max(x[1] / p[2], -1.0), 1.0)
    den = 2.0 * p[3] * p[3]
    sx = 0.0
    sv = 0.0
    for i in range(7):
        mx[i] = np.exp(-(xn - p[4 + i]) ** 2 / den)
        mv[i] = np.exp(-(vn - p[4 + i]) ** 2 / den)
        sx += mx[i]
        sv += mv[i]
    num = 0.0
    for i in range(7):
        row = 0.0
        for j in range(7):
            row += p[11 + 7 * i + j] * mv[j]
        num += mx[i] * row
    return p[0] * num / (sx * sv)


@numba.njit(cache=False)
def _run(phi, bd, l0, l1, cy, dy, ey, b_lo, b_hi, kind, p, x0, w, X, U, Y):
    n, nx = w.size - 1, x0.size
    mx, mv = np.empty(7), np.empty(7)  # the fuzzy law's memberships (scratch)
    for i in range(nx):
        X[0, i] = x0[i]
    for k in range(n):
        x = X[k]
        ud = _law(kind, x, w[k], p, mx, mv)
        v = x[1] - x[3]
        a, b = b_lo * v, b_hi * v
        u = min(max(ud, min(a, b)), max(a, b))
        U[k] = u
        for r in range(cy.shape[0]):
            s = dy[r] * u + ey[r] * w[k]
            for j in range(nx):
                s += cy[r, j] * x[j]
            Y[k, r] = s
        for i in range(nx):
            s = bd[i] * u + l0[i] * w[k] + l1[i] * w[k + 1]
            for j in range(nx):
                s += phi[i, j] * x[j]
            X[k + 1, i] = s


@numba.njit(parallel=True, cache=False)
def _run_batch(phi, bd, l0, l1, cy, dy, ey, b_lo, b_hi, kind, p, x0s, W, X, U, Y):
    for r in numba.prange(W.shape[0]):
        _run(phi, bd, l0, l1, cy, dy, ey, b_lo, b_hi, kind, p, x0s[r], W[r], X[r], U[r], Y[r])


def numba_loop(m: LoopModel, kind: int, params, x0, w):
    """As :func:`numpy_loop`, compiled by numba (the first call compiles)."""
    n = w.size - 1
    X, U, Y = np.empty((n + 1, x0.size)), np.empty(n), np.empty((n, len(OUTPUTS)))
    _run(*m.arrays(), -m.b_min, -m.b_max, kind, np.asarray(params, dtype=float), x0, w, X, U, Y)
    return X, U, Y


def batch_outputs(R: int, n: int, nx: int):
    """Preallocated ``(X, U, Y)`` for :func:`numba_batch` over ``R`` roads of ``n`` samples."""
    return np.empty((R, n + 1, nx)), np.empty((R, n)), np.empty((R, n, len(OUTPUTS)))


def numba_batch(m: LoopModel, kind: int, params, x0s, W, out=None):
    """Many roads at once (``W``: (R, N+1), ``x0s``: (R, nx)), ``prange`` over the roads on
    ``numba.get_num_threads()`` threads, into ``out`` (:func:`batch_outputs`) if given."""
    X, U, Y = out if out is not None else batch_outputs(W.shape[0], W.shape[1] - 1,
                                                          x0s.shape[1])
    _run_batch(*m.arrays(), -m.b_min, -m.b_max, kind, np.asarray(params, dtype=float),
               x0s, W, X, U, Y)
    return X, U, Y


class ZeroCopy:
    """Evaluate the CasADi function ``f`` on numpy inputs into preallocated numpy
    ``outputs`` (flat, column-major) through ``Function.buffer``: no conversion to or
    from ``DM``. One buffer per function: creating several buffers of one function and
    then one of its ``map`` crashed CasADi 3.8.2 here, so several inputs are run by
    rebinding them (:meth:`bind`)."""

    def __init__(self, f, inputs):
        self.f = f  # the function must outlive its buffer
        self._buf, self.run = f.buffer()
        self.inputs = [None] * f.n_in()
        for i, a in enumerate(inputs):
            self.bind(i, a)
        self.outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self.outputs):
            self._buf.set_res(i, memoryview(a))

    def bind(self, i: int, a) -> None:
        """Input ``i`` is read from ``a`` (kept alive here) from now on."""
        self.inputs[i] = np.ascontiguousarray(a, dtype=float).reshape(-1)
        self._buf.set_arg(i, memoryview(self.inputs[i]))
