"""Hand-written closed loops on the exact discretisation, in numba: the code an engineer
writes when the simulation has to be fast (the peers of ``bench_controlled_loop.py`` and
``bench_batch.py``).

The loop integrates ``x_{k+1} = Φ x_k + Bd u_k + L0 w_k + L1 w_{k+1}`` (``Φ, Bd, L0, L1``
from ``vehicle.linear.discretize(dt)``: force held, road first-order hold) with the force

    u*_k = law(x_k, w_k),   u_k = clip(u*_k, min(−b_min v, −b_max v), max(−b_min v, −b_max v))

(``v = ẋs − ẋu``; the dissipative domain of ``SemiActiveActuator.delivered_force``) and
writes, per sample, the record our compiled loop writes (``ocp.sim.assembly.loop_step``):
``[x_k, y_k, u_k, u*_k, b_k]`` with every output of the linear model ``y = C x + D u + E w``
and the damping coefficient ``b = clip(−u·v/(v² + ε²), b_min, b_max)`` (the ideal
actuator's command). Laws (one ``kind`` code each, ``params`` a flat float array):

* 0 skyhook, continuous: ``u* = −c_sky·ẋs`` — ``params = [c_sky]``;
* 1 LQR on the deviation from the static equilibrium: ``u* = −K (x − e·w)`` —
  ``params = [K, e]``;
* 2 fuzzy smooth surface: ``u* = f_max·μxᵀ C μv / (Σμx Σμv)``, ``μ`` Gaussian sets of
  ``sat(xs/x_scale)``, ``sat(ẋs/v_scale)`` — ``params = [f_max, x_scale, v_scale, σ,
  centres(7), C(49)]``.

Two shapes of the same loop: **matrix loops** (``for i … for j …`` over ``Φ``, ``C``: the
first thing one writes) and **written out** for the quarter car (state, outputs and
sums in scalars, each product spelled out: what one writes after profiling; 2× faster
here, and summing in CasADi's order, so its states equal ours bit for bit). The
written-out loop is the peer of every comparison; the matrix loops only of the record.

**Streaming metrics** (what an engineer adds to such a loop rather than a second pass):
plain running sums of squares and fourth powers, peaks, and the ISO 2631-1 Wk filter
``x̃_{k+1} = Ad x̃_k + Bd a_k``, ``a_w = Cd x̃_k + Dd a_k`` from rest (``x̃_0 = −Γ2 a_0``) of
``WeightingFilter.discretize``: either dense (``Ad`` as it comes, 8×8) or in the real
modal form ``x̃ = V z`` that ours uses (2×2 blocks) — :class:`WkFilter`. The sums are
plain (not blocked as ours): the round-off of 10⁴ terms is ~1e-13 relative.
"""
from __future__ import annotations

import numba
import numpy as np
from scipy.linalg import cdf2rdf

from models.comfort import wk_filter

__all__ = ["SKYHOOK", "LQR", "FUZZY", "LoopModel", "WkFilter", "numba_record",
           "numba_metrics", "numba_batch_metrics", "finish_metrics", "law_params"]

SKYHOOK, LQR, FUZZY = 0, 1, 2
#: outputs the metrics read, by name (their rows of ``C, D, E``)
_METRIC_OUTPUTS = ("body_acc", "tire_deflection", "suspension_travel", "tire_load",
                   "damper_velocity")
_NM = 14  # entries of the numba accumulator (finish_metrics)


class WkFilter:
    """The discretised Wk filter as the numba loop runs it: ``(A, b, c, d, rest, lo, hi)``
    with row ``i`` of ``A`` nonzero only in columns ``lo[i] … hi[i]−1`` (dense: all)."""

    def __init__(self, dt: float, form: str = "modal"):
        wk = wk_filter()
        ad, bd, cd, dd = wk.discretize(dt)
        rest = wk.rest_state(1.0, dt)
        nf = ad.shape[0]
        if form == "modal":  # x̃ = V z: block diagonal (as ocp.sim.metrics)
            blocks, V = cdf2rdf(*np.linalg.eig(ad))
            Vi = np.linalg.inv(V)
            ad, bd, cd, rest = blocks, Vi @ bd, cd @ V, Vi @ rest
            nz = np.abs(ad) > 0
            lo = np.array([np.flatnonzero(r)[0] for r in nz])
            hi = np.array([np.flatnonzero(r)[-1] + 1 for r in nz])
        elif form == "dense":
            lo, hi = np.zeros(nf, dtype=np.int64), np.full(nf, nf, dtype=np.int64)
        else:
            raise ValueError(f"form must be 'modal' or 'dense', got {form!r}")
        self.form = form
        self.arrays = (np.ascontiguousarray(ad, dtype=float), bd[:, 0].copy(),
                       cd[0].copy(), float(dd[0, 0]), np.asarray(rest, dtype=float).copy(),
                       lo.astype(np.int64), hi.astype(np.int64))


class LoopModel:
    """The numbers the numba loops need, read from the vehicle and the actuator."""

    def __init__(self, vehicle, actuator, dt: float, wk_form: str = "modal"):
        lin = vehicle.linear
        phi, bd, l0, l1 = lin.discretize(dt)
        self.dt, self.nx, self.ny = dt, vehicle.nx, len(vehicle.output_names)
        self.lin = (np.ascontiguousarray(phi), bd[:, 0].copy(), l0[:, 0].copy(),
                    l1[:, 0].copy(), np.ascontiguousarray(lin.C), lin.D[:, 0].copy(),
                    lin.E[:, 0].copy())
        self.iy = np.array([vehicle.output_names.index(n) for n in _METRIC_OUTPUTS])
        self.act = np.array([actuator.b_min, actuator.b_max, vehicle.passive_damping[0],
                             1.0 / vehicle.static_tire_load])
        self.wk = WkFilter(dt, wk_form)
        self.record_width = vehicle.nx + self.ny + 3  # [x, y, u, u*, b]


def law_params(kind: int, controller, vehicle) -> np.ndarray:
    """The flat ``params`` of law ``kind`` for ``controller`` (module docstring)."""
    if kind == SKYHOOK:
        return np.array([controller.c_sky])
    if kind == LQR:
        K = controller.design(vehicle)[2][0]
        return np.concatenate([K, vehicle.road_equilibrium])
    from controllers.fuzzy import rule_matrix
    s = controller.settings
    return np.concatenate([[s.force_max, s.x_scale, s.v_scale, s.input_sigma], s.input_centres,
                           rule_matrix(s.output_centres).ravel()])


# --------------------------------------------------------------------------- numba


@numba.njit(cache=False)
def _law(kind, x0, x1, x2, x3, w, p, mx, mv):
    """``u*`` of law ``kind`` at the quarter car's state ``x0 … x3`` (module docstring)."""
    if kind == 0:
        return -p[0] * x1
    if kind == 1:
        return -(p[0] * (x0 - p[4] * w) + p[1] * (x1 - p[5] * w) + p[2] * (x2 - p[6] * w)
                 + p[3] * (x3 - p[7] * w))
    xn = min(max(x0 / p[1], -1.0), 1.0)
    vn = min(max(x1 / p[2], -1.0), 1.0)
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


_LOOPS: dict = {}


def _make_loop(record: bool, metrics: bool, unrolled: bool):
    """The numba loop with the record and/or the metrics (compile-time constants, so the
    loop carries no branch for what it does not do): the quarter car written out with its
    state, outputs and sums in scalars (``unrolled``), or matrix loops (record only)."""
    key = (record, metrics, unrolled)
    if key not in _LOOPS:
        if not unrolled and metrics:
            raise ValueError("the matrix-loop shape writes the record only")
        _LOOPS[key] = _unrolled(record, metrics) if unrolled else _matrix_loops()
    return _LOOPS[key]


def _matrix_loops():
    @numba.njit(cache=False)
    def loop(lin, act, kind, p, x0, w, R, wk, iy, M):
        """One run over ``w`` (n + 1 samples) from ``x0``, the record into ``R`` (n, ·);
        returns the final state."""
        phi, bd, l0, l1, C, D, E = lin
        b_min, b_max = act[0], act[1]
        n, nx, ny = w.size - 1, x0.size, C.shape[0]
        mx, mv = np.empty(7), np.empty(7)  # the fuzzy law's memberships (scratch)
        x, xn, y = x0.copy(), np.empty(nx), np.empty(ny)
        for k in range(n):
            ud = _law(kind, x[0], x[1], x[2], x[3], w[k], p, mx, mv)
            v = x[1] - x[3]
            a, b = -b_min * v, -b_max * v
            u = min(max(ud, min(a, b)), max(a, b))
            for r in range(ny):
                s = D[r] * u + E[r] * w[k]
                for j in range(nx):
                    s += C[r, j] * x[j]
                y[r] = s
            for j in range(nx):
                R[k, j] = x[j]
            for r in range(ny):
                R[k, nx + r] = y[r]
            R[k, nx + ny] = u
            R[k, nx + ny + 1] = ud
            R[k, nx + ny + 2] = min(max(-u * v / (v * v + 1e-18), b_min), b_max)
            for i in range(nx):
                s = bd[i] * u + l0[i] * w[k] + l1[i] * w[k + 1]
                for j in range(nx):
                    s += phi[i, j] * x[j]
                xn[i] = s
            x, xn = xn, x
        return x

    return loop


def _unrolled(record: bool, metrics: bool):
    @numba.njit(cache=False)
    def loop(lin, act, kind, p, x0, w, R, wk, iy, M):
        """One run over ``w`` (n + 1 samples) from ``x0`` of the quarter car (4 states;
        outputs body_acc, tire_deflection, suspension_travel, tire_load, damper_velocity):
        the record into ``R`` (n, 12), the metric sums into ``M``; the final state."""
        phi, bd, l0, l1, C, D, E = lin
        wa, wb, wc, wd, wrest, lo, hi = wk
        b_min, b_max, bs, inv_load = act[0], act[1], act[2], act[3]
        n, nf = w.size - 1, wb.size
        mx, mv = np.empty(7), np.empty(7)
        z, zn = np.empty(nf), np.empty(nf)
        m_acc = p_acc = m_w2 = m_w4 = first4 = last4 = m_td = p_td = m_tr = p_tr = 0.0
        m_ld = p_ld = m_u = energy = 0.0
        s0, s1, s2, s3 = x0[0], x0[1], x0[2], x0[3]
        for k in range(n):
            wk0, wk1 = w[k], w[k + 1]
            ud = _law(kind, s0, s1, s2, s3, wk0, p, mx, mv)
            v = s1 - s3
            a, b = -b_min * v, -b_max * v
            u = min(max(ud, min(a, b)), max(a, b))
            y0 = C[0, 0] * s0 + C[0, 1] * s1 + C[0, 2] * s2 + C[0, 3] * s3 + D[0] * u + E[0] * wk0
            y1 = C[1, 0] * s0 + C[1, 1] * s1 + C[1, 2] * s2 + C[1, 3] * s3 + D[1] * u + E[1] * wk0
            y2 = C[2, 0] * s0 + C[2, 1] * s1 + C[2, 2] * s2 + C[2, 3] * s3 + D[2] * u + E[2] * wk0
            y3 = C[3, 0] * s0 + C[3, 1] * s1 + C[3, 2] * s2 + C[3, 3] * s3 + D[3] * u + E[3] * wk0
            y4 = C[4, 0] * s0 + C[4, 1] * s1 + C[4, 2] * s2 + C[4, 3] * s3 + D[4] * u + E[4] * wk0
            if record:
                R[k, 0], R[k, 1], R[k, 2], R[k, 3] = s0, s1, s2, s3
                R[k, 4], R[k, 5], R[k, 6], R[k, 7], R[k, 8] = y0, y1, y2, y3, y4
                R[k, 9], R[k, 10] = u, ud
                R[k, 11] = min(max(-u * v / (v * v + 1e-18), b_min), b_max)
            if metrics:
                if k == 0:  # the Wk filter at rest with its input at a_0
                    for i in range(nf):
                        z[i] = wrest[i] * y0
                aw = wd * y0
                for i in range(nf):
                    aw += wc[i] * z[i]
                for i in range(nf):
                    s = wb[i] * y0
                    for j in range(lo[i], hi[i]):
                        s += wa[i, j] * z[j]
                    zn[i] = s
                for i in range(nf):
                    z[i] = zn[i]
                load = y3 * inv_load
                aw2 = aw * aw
                m_acc += y0 * y0
                p_acc = max(p_acc, abs(y0))
                m_w2 += aw2
                m_w4 += aw2 * aw2
                if k == 0:
                    first4 = aw2 * aw2
                last4 = aw2 * aw2
                m_td += y1 * y1
                p_td = max(p_td, abs(y1))
                m_tr += y2 * y2
                p_tr = max(p_tr, abs(y2))
                m_ld += load * load
                p_ld = max(p_ld, abs(load))
                m_u += u * u
                energy += bs * y4 * y4 - u * y4
            n0 = phi[0, 0] * s0 + phi[0, 1] * s1 + phi[0, 2] * s2 + phi[0, 3] * s3 \
                + bd[0] * u + l0[0] * wk0 + l1[0] * wk1
            n1 = phi[1, 0] * s0 + phi[1, 1] * s1 + phi[1, 2] * s2 + phi[1, 3] * s3 \
                + bd[1] * u + l0[1] * wk0 + l1[1] * wk1
            n2 = phi[2, 0] * s0 + phi[2, 1] * s1 + phi[2, 2] * s2 + phi[2, 3] * s3 \
                + bd[2] * u + l0[2] * wk0 + l1[2] * wk1
            n3 = phi[3, 0] * s0 + phi[3, 1] * s1 + phi[3, 2] * s2 + phi[3, 3] * s3 \
                + bd[3] * u + l0[3] * wk0 + l1[3] * wk1
            s0, s1, s2, s3 = n0, n1, n2, n3
        if metrics:
            M[0], M[1], M[2], M[3], M[4], M[5] = m_acc, p_acc, m_w2, m_w4, first4, last4
            M[6], M[7], M[8], M[9], M[10], M[11] = m_td, p_td, m_tr, p_tr, m_ld, p_ld
            M[12], M[13] = m_u, energy
        return np.array([s0, s1, s2, s3])

    return loop


_BATCH: list = []


def _make_batch():
    if not _BATCH:
        loop = _make_loop(False, True, True)

        @numba.njit(parallel=True, cache=False)
        def batch(lin, act, kind, p, X0, W, wk, iy, MS, XF):
            for r in numba.prange(W.shape[0]):
                XF[r] = loop(lin, act, kind, p, X0[r], W[r], np.empty((1, 1)), wk, iy, MS[r])

        _BATCH.append(batch)
    return _BATCH[0]


def _check(m: LoopModel) -> None:
    if m.nx != 4 or list(m.iy) != list(range(5)):
        raise ValueError("the laws and the unrolled loop are written for the quarter car")


def numba_record(m: LoopModel, kind: int, params, x0, w, unrolled: bool = True):
    """``(R (n, nx + ny + 3), x_n)``: the record only (as ``compiled_loop(metrics=False)``),
    by the written-out loop (``unrolled``) or the matrix loops."""
    _check(m)
    R = np.empty((w.size - 1, m.record_width))
    xf = _make_loop(True, False, unrolled)(m.lin, m.act, kind, params, x0, w, R, m.wk.arrays,
                                           m.iy, np.empty(_NM))
    return R, xf


def numba_metrics(m: LoopModel, kind: int, params, x0, w, record: bool = True):
    """``(R or None, metrics dict, x_n)``: the record (if ``record``) and the streaming
    metrics, by the written-out loop."""
    _check(m)
    R = np.empty((w.size - 1, m.record_width) if record else (1, 1))
    M = np.empty(_NM)
    xf = _make_loop(record, True, True)(m.lin, m.act, kind, params, x0, w, R, m.wk.arrays,
                                            m.iy, M)
    return (R if record else None), finish_metrics(M, w.size - 1, m.dt), xf


def numba_batch_metrics(m: LoopModel, kind: int, params, X0, W):
    """``(MS (B, 14), XF (B, nx))``: every run's metric sums (``prange`` over the runs on
    ``numba.get_num_threads()`` threads) and final state; :func:`finish_metrics` per row."""
    _check(m)
    MS, XF = np.empty((W.shape[0], _NM)), np.empty((W.shape[0], X0.shape[1]))
    _make_batch()(m.lin, m.act, kind, params, X0, W, m.wk.arrays, m.iy, MS, XF)
    return MS, XF


def finish_metrics(M, n: int, dt: float) -> dict:
    """The metrics (the names and definitions of ``ocp.sim.metrics``) from the sums."""
    vdv = (dt * (M[3] - 0.5 * (M[4] + M[5]))) ** 0.25 if n > 1 else (dt * M[3]) ** 0.25
    return {"rms_body_acc": np.sqrt(M[0] / n), "peak_body_acc": M[1],
            "rms_weighted_acc": np.sqrt(M[2] / n), "vdv": vdv,
            "rms_tire_deflection": np.sqrt(M[6] / n), "peak_tire_deflection": M[7],
            "rms_suspension_travel": np.sqrt(M[8] / n), "peak_suspension_travel": M[9],
            "rms_dynamic_tire_load_ratio": np.sqrt(M[10] / n),
            "peak_dynamic_tire_load_ratio": M[11], "rms_force": np.sqrt(M[12] / n),
            "damper_energy": M[13] * dt}
