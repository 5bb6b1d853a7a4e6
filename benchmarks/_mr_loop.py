"""The quarter car with a Spencer MR damper in closed loop, hand-written in numba: the peer
of ``bench_mr_loop.py``, by the SAME method as ours (``ocp.integrators.implicit``'s
Rodas4, ``substeps`` steps per sample) on the same model.

State ``X = [xs, ẋs, xu, ẋu, y, z, u_f]`` (car, then Spencer's internal states,
``models/dampers/spencer.py``), with the stroke ``x = xs − xu`` and ``v = ẋs − ẋu``::

    ẏ   = (α z + c0 v + k0 (x − y)) / (c0 + c1),  α = αa + αb u_f, c0 = c0a + c0b u_f,
                                                   c1 = c1a + c1b u_f
    ż   = −γ |v − ẏ| z |z| − β (v − ẏ) z² + A (v − ẏ)              (n = 2)
    u̇_f = −η (u_f − u_v)
    u   = −s (c1 ẏ + k1 (x − x0) − F_rest)                            (the car force)
    ms ẍs = −ks x − bs v + u,   mu ẍu = ks x + bs v − u − kt (xu − w(t))

with ``s`` the car force scale and ``F_rest = −k1 x0`` (``models/actuators/mr.py``), the
road linear over each substep. Per sample of ``dt``: the skyhook demand ``u* = −c_sky ẋs``;
the damper force it asks for, ``F* = F_rest − u*/s``; the inverse model — the filtered
voltage solving Spencer's force quadratic, clipped to ``[0, v_max]``
(``filtered_voltage_for_force``), and the command that brings the voltage filter there in
one sample, clipped (``command_voltage``) — held over the sample; the record
``[x, y, u, u*, u_v]`` at the sample's start; then ``substeps`` Rodas4 steps of
``h = dt/substeps``::

    G = I/(γ h) − J,   J = ∂f/∂X at the step's start (analytic, below)
    G K_i = f(t + α_i h, X + Σ_{j<i} a_ij K_j) + Σ_{j<i} (c_ij/h) K_j + γ_i h ∂f/∂t
    X_next = X + Σ_i m_i K_i

(coefficients ``ocp.integrators.implicit.RODAS4``), ``G`` factorised once per step by a
dense 7×7 LU with partial pivoting and applied to the six stages by substitution.
"""
from __future__ import annotations

import numba
import numpy as np

from ocp.integrators.implicit import RODAS4

__all__ = ["MRLoopModel", "mr_loop", "rhs_and_jacobian"]


class MRLoopModel:
    """The numbers of the car, damper, actuator and controller as the numba loop reads
    them (``P``, a flat array; order in :data:`FIELDS`) and the Rodas4 tableau."""

    FIELDS = ("ms", "mu", "ks", "kt", "bs", "alpha_a", "alpha_b", "c0a", "c0b", "c1a", "c1b",
              "k0", "k1", "x0", "gamma", "beta", "A", "eta", "v_max", "scale", "f_rest",
              "c_sky")

    def __init__(self, car, actuator, controller):
        cp, dp = car.params, actuator.damper.params
        if dp.n != 2.0:
            raise ValueError("the hand-written Spencer rates are written for n = 2")
        if getattr(controller, "mode", None) != "continuous":
            raise ValueError("the hand-written law is the continuous skyhook")
        values = dict(ms=cp.ms, mu=cp.mu, ks=cp.ks, kt=cp.kt, bs=cp.bs, scale=actuator.force_scale,
                      f_rest=actuator.rest_force, c_sky=controller.c_sky)
        values.update({k: getattr(dp, k) for k in self.FIELDS if hasattr(dp, k)})
        self.P = np.array([float(values[k]) for k in self.FIELDS])
        self.tableau = (RODAS4["A"].copy(), RODAS4["C"].copy(), RODAS4["m"].copy(),
                        RODAS4["alpha"].copy(), RODAS4["gamma"].copy())


@numba.njit(cache=False)
def _rhs(X, P, volt, w, f):
    """``f = Ẋ`` at ``X`` for the command ``volt`` [V] and road height ``w``; returns the
    quantities the Jacobian reuses ``(D, ẏ, c0, c1, α, u)``."""
    ms, mu, ks, kt, bs = P[0], P[1], P[2], P[3], P[4]
    aa, ab, c0a, c0b, c1a, c1b = P[5], P[6], P[7], P[8], P[9], P[10]
    k0, k1, x0, gam, bet, A, eta = P[11], P[12], P[13], P[14], P[15], P[16], P[17]
    scale, f_rest = P[19], P[20]
    x, v = X[0] - X[2], X[1] - X[3]
    y, z, uf = X[4], X[5], X[6]
    alpha, c0, c1 = aa + ab * uf, c0a + c0b * uf, c1a + c1b * uf
    D = c0 + c1
    yd = (alpha * z + c0 * v + k0 * (x - y)) / D
    u = -scale * (c1 * yd + k1 * (x - x0) - f_rest)
    r = v - yd
    f_susp = -ks * x - bs * v + u
    f[0] = X[1]
    f[1] = f_susp / ms
    f[2] = X[3]
    f[3] = (-f_susp - kt * (X[2] - w)) / mu
    f[4] = yd
    f[5] = -gam * abs(r) * z * abs(z) - bet * r * z * z + A * r
    f[6] = -eta * (uf - volt)
    return D, yd, c0, c1, alpha, u


@numba.njit(cache=False)
def _jacobian(X, P, D, yd, c0, c1, alpha, J):
    """``J = ∂f/∂X`` written out (CasADi's convention d|r|/dr = sign r)."""
    ms, mu, ks, kt, bs = P[0], P[1], P[2], P[3], P[4]
    ab, c0b, c1b = P[6], P[8], P[10]
    k0, k1, gam, bet, A, eta, scale = P[11], P[12], P[14], P[15], P[16], P[17], P[19]
    v = X[1] - X[3]
    z = X[5]
    # ∂ẏ/∂X
    dyd = (k0 / D, c0 / D, -k0 / D, -c0 / D, -k0 / D, alpha / D,
           (ab * z + c0b * v - yd * (c0b + c1b)) / D)
    dx = (1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0)
    dv = (0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0)
    r = v - yd
    dz_dr = -gam * np.sign(r) * z * abs(z) - bet * z * z + A
    dz_dz = -gam * abs(r) * 2.0 * abs(z) - bet * r * 2.0 * z
    for j in range(7):
        dF = c1 * dyd[j] + k1 * dx[j] + (c1b * yd if j == 6 else 0.0)
        du = -scale * dF
        dfs = -ks * dx[j] - bs * dv[j] + du  # ∂f_susp/∂X_j
        J[0, j] = 1.0 if j == 1 else 0.0
        J[1, j] = dfs / ms
        J[2, j] = 1.0 if j == 3 else 0.0
        J[3, j] = (-dfs - (kt if j == 2 else 0.0)) / mu
        J[4, j] = dyd[j]
        J[5, j] = dz_dr * (dv[j] - dyd[j]) + (dz_dz if j == 5 else 0.0)
        J[6, j] = -eta if j == 6 else 0.0


@numba.njit(cache=False)
def _lu(G, piv):
    """In-place LU of the 7×7 ``G`` with partial pivoting (row swaps in ``piv``)."""
    n = G.shape[0]
    for k in range(n):
        p, big = k, abs(G[k, k])
        for i in range(k + 1, n):
            if abs(G[i, k]) > big:
                p, big = i, abs(G[i, k])
        piv[k] = p
        if p != k:
            for j in range(n):
                G[k, j], G[p, j] = G[p, j], G[k, j]
        inv = 1.0 / G[k, k]
        for i in range(k + 1, n):
            G[i, k] *= inv
            g = G[i, k]
            for j in range(k + 1, n):
                G[i, j] -= g * G[k, j]


@numba.njit(cache=False)
def _solve(LU, piv, b):
    """``b ← G⁻¹ b`` from :func:`_lu`."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(1, n):
        s = b[i]
        for j in range(i):
            s -= LU[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= LU[i, j] * b[j]
        b[i] = s / LU[i, i]


@numba.njit(cache=False)
def _rodas4(X, P, volt, wa, wb, h, tab, K, G, piv, f, Xi):
    """One Rodas4 step ``h`` of the coupled system in place on ``X``, the road linear from
    ``wa`` to ``wb`` over the step."""
    TA, TC, Tm, Talpha, Tgamma = tab
    nX = X.size
    D, yd, c0, c1, alpha, _ = _rhs(X, P, volt, wa, f)
    _jacobian(X, P, D, yd, c0, c1, alpha, G)
    ft3 = P[3] * (wb - wa) / h / P[1]  # ∂f/∂t: only ẍu, through the road
    g = 1.0 / (Tgamma[0] * h)
    for i in range(nX):
        for j in range(nX):
            G[i, j] = -G[i, j]
        G[i, i] += g
    _lu(G, piv)
    for s in range(6):
        if s == 0:
            for i in range(nX):
                K[0, i] = f[i]
        else:
            for i in range(nX):
                acc = X[i]
                for j in range(s):
                    acc += TA[s, j] * K[j, i]
                Xi[i] = acc
            _rhs(Xi, P, volt, wa + (wb - wa) * Talpha[s], K[s])
        for i in range(nX):
            acc = K[s, i]
            for j in range(s):
                acc += TC[s, j] / h * K[j, i]
            K[s, i] = acc
        K[s, 3] += Tgamma[s] * h * ft3
        _solve(G, piv, K[s])
    for i in range(nX):
        acc = X[i]
        for s in range(6):
            acc += Tm[s] * K[s, i]
        X[i] = acc


@numba.njit(cache=False)
def _command(X, P, ud, dt):
    """The inverse model: command voltage for the car-force demand ``ud``."""
    aa, ab, c0a, c0b, c1a, c1b = P[5], P[6], P[7], P[8], P[9], P[10]
    k0, k1, x0, eta, vmax, scale, f_rest = P[11], P[12], P[13], P[17], P[18], P[19], P[20]
    x, v = X[0] - X[2], X[1] - X[3]
    y, z, uf = X[4], X[5], X[6]
    force = f_rest - ud / scale
    # filtered_voltage_for_force: the quadratic a u² + b u + c = 0 in the filtered voltage
    G = force - k1 * (x - x0)
    P0 = aa * z + c0a * v + k0 * (x - y)
    P1 = ab * z + c0b * v
    D0, D1 = c0a + c1a, c0b + c1b
    lo = (c1a + c1b * 0.0) * (P0 + P1 * 0.0) / (D0 + D1 * 0.0) - G
    hi = (c1a + c1b * vmax) * (P0 + P1 * vmax) / (D0 + D1 * vmax) - G
    a, b, c = c1b * P1, c1a * P1 + c1b * P0 - G * D1, c1a * P0 - G * D0
    sgn = 1.0 if b >= 0 else -1.0
    q = -0.5 * (b + sgn * np.sqrt(max(b * b - 4.0 * a * c, 0.0)))
    r1 = q / a if abs(a) > 1e-300 else -1.0
    r2 = c / q if abs(q) > 1e-300 else -1.0
    root = r1 if (r1 >= 0.0 and r1 <= vmax) else r2
    nearer = 0.0 if abs(lo) <= abs(hi) else vmax
    target = min(max(root if lo * hi <= 0.0 else nearer, 0.0), vmax)
    # command_voltage: the filter u̇_f = −η(u_f − v) from u_f to the target in one sample
    decay = np.exp(-eta * dt)
    return min(max((target - uf * decay) / (1.0 - decay), 0.0), vmax)


@numba.njit(cache=False)
def _loop(P, tab, X0, w, dt, substeps, R):
    n, nX = w.size - 1, X0.size
    X = X0.copy()
    K, G = np.empty((6, nX)), np.empty((nX, nX))
    piv = np.empty(nX, dtype=np.int64)
    f, Xi = np.empty(nX), np.empty(nX)
    ms, kt, c_sky = P[0], P[3], P[21]
    h = dt / substeps
    for k in range(n):
        ud = -c_sky * X[1]  # continuous skyhook
        volt = _command(X, P, ud, dt)
        _, _, _, _, _, u = _rhs(X, P, volt, w[k], f)
        x, v = X[0] - X[2], X[1] - X[3]
        for i in range(4):
            R[k, i] = X[i]
        R[k, 4] = (-P[2] * x - P[4] * v + u) / ms  # body_acc
        R[k, 5] = X[2] - w[k]  # tire_deflection
        R[k, 6] = x  # suspension_travel
        R[k, 7] = -kt * (X[2] - w[k])  # tire_load
        R[k, 8] = v  # damper_velocity
        R[k, 9], R[k, 10], R[k, 11] = u, ud, volt
        for s in range(substeps):
            wa = w[k] + (w[k + 1] - w[k]) * (s / substeps)
            wb = w[k] + (w[k + 1] - w[k]) * ((s + 1) / substeps)
            _rodas4(X, P, volt, wa, wb, h, tab, K, G, piv, f, Xi)
    return X


def mr_loop(m: MRLoopModel, X0, w, dt: float, substeps: int):
    """``(R (n, 12), X_n)``: the record ``[x (4), y (5), u, u*, u_v]`` per sample and the
    final coupled state (car and damper)."""
    R = np.empty((w.size - 1, 12))
    X = _loop(m.P, m.tableau, np.asarray(X0, dtype=float), np.asarray(w, dtype=float), dt,
              substeps, R)
    return R, X


def rhs_and_jacobian(m: MRLoopModel, X, volt: float, w: float):
    """``(f, J)`` at ``X`` (for checking the Jacobian against finite differences)."""
    f, J = np.empty(7), np.empty((7, 7))
    D, yd, c0, c1, alpha, _ = _rhs(np.asarray(X, dtype=float), m.P, volt, w, f)
    _jacobian(np.asarray(X, dtype=float), m.P, D, yd, c0, c1, alpha, J)
    return f, J
