"""MR-damper parameter identification: Bouc-Wen and Spencer fitted to measured loops.

Given sampled piston displacement ``x`` [m], velocity ``v`` [m/s], damper force ``F``
[N] (and, for Spencer, the command voltage ``u_v`` [V]), :func:`identify` solves the
nonlinear least-squares problem ::

    min_{θ, z}  ½ · mean_k ((F_model(x_k, v_k, z_k, u_k; p(θ)) − F_k) / F_rms)²
    s.t.        Radau IIA collocation defects of ż = f(x, v, z, u_v; p) = 0 on every
                sample interval,   θ within bounds

by direct collocation over the whole record, with IPOPT through CasADi. The damper
states at the samples *and* at the interior collocation points are NLP variables and
the initial state of each record is free, so IPOPT never integrates the stiff
hysteresis (Bouc-Wen's ``z``, Spencer's ``[y, z, u_f]``) in an inner loop and an
imperfect guess need not be a consistent trajectory.

**Transcription.** One 3-stage Radau IIA collocation interval per sample (``substeps``
per sample on request), the same tableau as :func:`ocp.integrators.implicit.radau_step` (order 5,
L-stable, stiffly accurate: the last stage *is* the next sample's state, so an
interval adds ``3·nz`` variables and ``3·nz`` equality constraints). Between samples
the stroke is the cubic Hermite interpolant of ``(x_k, v_k, x_{k+1}, v_{k+1})``
(``v`` its derivative) and the command voltage is held (a digital controller's
output). The model equations are the damper classes' own (:mod:`models.dampers`)
evaluated on symbolic parameters; they are mapped over the record (``Function.map``)
in one MX graph.

**Scaling.** Each free parameter is a log-ratio to its initial value,
``p = p_init·exp(θ)``, ``θ ∈ [ln 1e-3, ln 1e3]`` (``n`` additionally ≥ 1), so every
variable is O(1) whatever the damper's size; the force offset (below) is a multiple of
the force RMS; states and defects are divided by the states' largest magnitude on the
initial guess's trajectory; residuals are divided by the measured force's RMS.

**What is identified** (defaults :data:`DEFAULT_FIXED`; ``fixed=`` replaces them).
Bouc-Wen's force ``α·z`` is invariant under ``(α, A, β, γ) → (α/s, s·A, β/s^(n−1),
γ/s^(n−1))`` (``z → s·z``), and Spencer's likewise with ``(αa, αb)`` for ``α``: **A is
fixed** at its initial value, or the problem has a one-parameter family of exact optima.
**n = 2 is fixed**: free, it trades off against β and γ (on the Bouc-Wen loops of the
tests at 1 % noise their standard errors grow from 0.8 % and 2.5 % to ~25 %). For Spencer
also **η is fixed**: at constant voltage the filter settles and η leaves no trace (free
it when the record has voltage steps — three steps in the tests' 4 s record give it a
1.1 % standard error), and **c1b is fixed**: it changes ``c1`` by ``c1b·v_max/c1a`` ≈ 2 %
over the whole voltage range and is almost perfectly correlated with ``c1a``; its
standard error at 1 % noise is 15 % on that record and 58 % on four 2.5 Hz loops.
The accumulator enters as ``k·(x − x0)`` (``k = k0`` for Bouc-Wen, ``k1`` for Spencer):
``k`` is fitted from the force in phase with ``x``, and ``x0`` **through the force
offset** ``f_off = −k·x0``, which is the NLP variable (a free-sign multiple of the force
RMS; the offset is well determined while ``x0`` alone is not); the reported
``x0 = −f_off/k``. So ``x0`` is as accurate as ``k``: ~1 % for Bouc-Wen's ``k0``,
~5–10 % for Spencer's ``k1``, whose ``k1·x`` is below 1 % of the force. With ``x0`` fixed
instead, ``k`` alone carries both the slope and the offset (exact only if ``x0`` is).

**Initial guess.** The thesis parameters (``BoucWenParams()``, ``SpencerParams()``) or
the user's ``initial``. Their internal states are simulated over each record (the
same collocation equations, solved by Newton per interval), then the parameters the
force is linear in are refined by linear least squares with those states held:
Bouc-Wen's ``c0, k0, α`` and the offset (``z`` depends on ``A, β, γ`` only), and for
Spencer a common gain on the free ones of ``αa, αb, c0a, c0b, c1a, c1b, k0, k1`` with the
offset (scaling all of them by ``s`` leaves the states unchanged and scales the force by
``s``). So a guess that is off in force scale — another damper's size — still starts
near the data (``refine_initial=False`` skips this).

**Hessian** (``hessian=``; measured on the records of ``tests/test_identify.py`` at 1 %
noise — Bouc-Wen: three loops, 3 000 samples; Spencer: 4 s at 1 kHz with voltage steps):

* ``"gauss-newton"`` (default): ``∇²L ≈ Jᵣᵀ Jᵣ / N``, the residuals' and the defects'
  curvature dropped (constrained Gauss-Newton, as in multiple-shooting parameter
  estimation; exact at a zero residual). Bouc-Wen: 10 iterations, 0.3 s in IPOPT +
  0.2 s to build; Spencer: 14 iterations, 1.6 s + 0.6 s.
* ``"exact"``: CasADi's Hessian of the Lagrangian. Bouc-Wen: the same 10 iterations and
  optimum, 0.7 s + 1.8 s to build. Spencer (the record at 4 ms, 1 000 samples): 30
  iterations against Gauss-Newton's 13, 3.6 s + 9.5 s to build (0.5 s in all for
  Gauss-Newton), and a worse local optimum (relative RMS 0.01028 against 0.01013).
* ``"limited-memory"``: IPOPT's L-BFGS. Bouc-Wen: not converged after 1 000 iterations
  (52 s); Spencer: not after 300.

The defects' Jacobian is assembled from per-interval blocks (one mapped SX function);
CasADi's own colouring of the dense parameter columns made it ~4× slower. MUMPS uses the
QAMD ordering: METIS, IPOPT's default, was ~5× slower on these arrow-shaped KKT systems.

If IPOPT ends with a status other than ``Solve_Succeeded`` / ``Solved_To_Acceptable_Level``,
or the fit is not finite, :class:`IdentificationError` (a ``RuntimeError``) is raised.
"""
from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np

from models.dampers import BoucWen, BoucWenParams, Spencer, SpencerParams
from ocp.optimize._ipopt import ACCEPTED as _ACCEPTED
from ocp.optimize._ipopt import solve as solve_ipopt
from ocp.integrators.implicit import RADAU_A, RADAU_C

__all__ = ["MODELS", "DEFAULT_FIXED", "HESSIANS", "MIN_SAMPLES", "IdentificationError",
           "IdentificationResult", "identify", "identify_csv", "load_csv"]

#: model names accepted by :func:`identify`
MODELS = ("bouc-wen", "spencer")
#: parameters held at their initial values unless ``fixed=`` says otherwise
DEFAULT_FIXED = {"bouc-wen": ("n", "A"), "spencer": ("n", "A", "eta", "c1b")}
#: choices of ``hessian``: constrained Gauss-Newton (default), CasADi's exact Hessian of
#: the Lagrangian, IPOPT's limited-memory BFGS
HESSIANS = ("gauss-newton", "exact", "limited-memory")
#: fewest samples per record (and data rows of a CSV file)
MIN_SAMPLES = 20
#: CSV columns: required, optional
CSV_COLUMNS = ("t", "x", "v", "force")
CSV_OPTIONAL = ("voltage",)

#: a free parameter may move by this factor either way from its initial value
_RATIO_BOUND = 1e3
#: the force offset's bound, in multiples of the force RMS
_OFFSET_BOUND = 100.0
#: relative tolerance on the sample spacing
_DT_RTOL = 1e-3
#: MUMPS ordering: QAMD (METIS, the default, was ~5× slower on these arrow-shaped KKT systems)
_MUMPS_ORDER = 6


class IdentificationError(RuntimeError):
    """IPOPT did not solve the identification problem (its status is in the message)."""


@dataclass(frozen=True)
class _Model:
    """What identification needs to know about one damper model."""

    name: str
    damper: type
    params: type
    #: the stiffness whose ``k·(x − x0)`` carries the force offset
    stiffness: str
    #: fields that are not model parameters (never identified)
    settings: tuple = ()
    #: parameters scaled together by the force gain of the initial refinement
    gain: tuple = ()

    def parameter_names(self) -> tuple:
        return tuple(f.name for f in fields(self.params) if f.name not in self.settings)


_MODELS = {
    "bouc-wen": _Model("bouc-wen", BoucWen, BoucWenParams, "k0",
                       gain=("alpha", "c0", "k0")),
    "spencer": _Model("spencer", Spencer, SpencerParams, "k1", settings=("v_max",),
                      gain=("alpha_a", "alpha_b", "c0a", "c0b", "c1a", "c1b", "k0", "k1")),
}


@dataclass(frozen=True)
class IdentificationResult:
    """A fitted damper and how it was obtained.

    Attributes
    ----------
    model : str
        ``"bouc-wen"`` or ``"spencer"``.
    params : BoucWenParams or SpencerParams
        The fitted parameters (fixed ones at their initial values).
    initial : BoucWenParams or SpencerParams
        The guess IPOPT started from (after the linear refinement).
    free, fixed : tuple of str
        Parameters identified / held.
    rms_residual : float
        RMS of ``F_model − F`` over all samples [N].
    relative_rms : float
        ``rms_residual / RMS(F)`` [–].
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    solve_seconds, build_seconds : float
        Wall time of the IPOPT solve, and of building the NLP and the initial guess [s].
    fitted_force, residual : ndarray
        Model force and ``F_model − F`` at every sample [N], the records concatenated
        in input order.
    at_bounds : tuple of str
        Free parameters that ended on their bounds (1e-3 or 1e3 × the initial value).
    info : dict
        ``samples``, ``records``, ``dt``, ``substeps``, ``hessian``, ``objective``,
        ``variables``, ``initial_rms_residual`` …
    """

    model: str
    params: object
    initial: object
    free: tuple
    fixed: tuple
    rms_residual: float
    relative_rms: float
    status: str
    iterations: int
    solve_seconds: float
    build_seconds: float
    fitted_force: np.ndarray = field(repr=False)
    residual: np.ndarray = field(repr=False)
    at_bounds: tuple = ()
    info: dict = field(default_factory=dict, repr=False)

    def relative_errors(self, reference) -> dict:
        """``|p − p_ref| / |p_ref|`` (``|p|`` where ``p_ref = 0``) per free parameter
        against ``reference``, a params dataclass of the same model (e.g. the truth of
        synthetic data)."""
        return {name: abs(getattr(self.params, name) - getattr(reference, name))
                / (abs(getattr(reference, name)) or 1.0) for name in self.free}

    def as_dict(self) -> dict:
        """JSON-ready summary (no time series)."""
        return {"model": self.model,
                "params": {f.name: getattr(self.params, f.name) for f in fields(self.params)},
                "initial": {f.name: getattr(self.initial, f.name)
                            for f in fields(self.initial)},
                "free": list(self.free), "fixed": list(self.fixed),
                "rms_residual": self.rms_residual, "relative_rms": self.relative_rms,
                "status": self.status, "iterations": self.iterations,
                "solve_seconds": self.solve_seconds, "build_seconds": self.build_seconds,
                "at_bounds": list(self.at_bounds), **self.info}

    def text(self) -> str:
        """A few lines for a terminal."""
        lines = [(f"{self.model} identified from {self.info.get('samples', '?')} samples "
                  f"({self.info.get('records', '?')} record(s)): IPOPT {self.status}, "
                  f"{self.iterations} iterations, {self.solve_seconds:.2f} s"),
                 (f"  RMS residual {self.rms_residual:.4g} N ({100 * self.relative_rms:.3g} % "
                  "of the force RMS)")]
        for f in fields(self.params):
            tag = ("fitted" if f.name in self.free else
                   "fixed" if f.name in self.fixed else "setting")
            mark = "  (at its bound)" if f.name in self.at_bounds else ""
            lines.append(f"  {f.name:8s} {getattr(self.params, f.name):14.6g}   {tag}{mark}")
        return "\n".join(lines)


@dataclass(frozen=True)
class _Record:
    """One validated, uniformly sampled record."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    voltage: np.ndarray
    dt: float

    @property
    def n(self) -> int:
        return self.t.size


# --------------------------------------------------------------------------- input
def _model(model) -> _Model:
    if not isinstance(model, str) or model.lower() not in _MODELS:
        raise ValueError(f"unknown damper model {model!r}; choose one of {', '.join(MODELS)}")
    return _MODELS[model.lower()]


def _series(name: str, values, index: int | None) -> np.ndarray:
    where = name if index is None else f"{name} (record {index})"
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where} must be a sequence of real numbers") from None
    if arr.ndim != 1:
        raise ValueError(f"{where} must be one-dimensional, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{where} has non-finite values (first at sample {bad[0]}: "
                         f"{arr[bad[0]]})")
    return arr


def _is_multi(t) -> bool:
    return isinstance(t, (list, tuple)) and len(t) > 0 and np.ndim(t[0]) == 1


def _records(spec: _Model, t, x, v, force, voltage, v_max: float | None) -> list:
    """Validate the input into a list of records (one, or several when every series is a
    list of arrays)."""
    if _is_multi(t):
        count = len(t)
        series = {}
        for name, value in (("x", x), ("v", v), ("force", force)):
            if not isinstance(value, (list, tuple)) or len(value) != count:
                raise ValueError(f"t is a list of {count} records, so {name} must be a list "
                                 f"of {count} arrays too")
            series[name] = value
        if voltage is None or np.ndim(voltage) == 0:
            volts = [voltage] * count
        elif isinstance(voltage, (list, tuple)) and len(voltage) == count:
            volts = list(voltage)
        else:
            raise ValueError(f"voltage must be one value or a list of {count} (one per record)")
        raw = [(t[i], series["x"][i], series["v"][i], series["force"][i], volts[i], i)
               for i in range(count)]
    else:
        raw = [(t, x, v, force, voltage, None)]
    records = []
    for tt, xx, vv, ff, uu, index in raw:
        where = "" if index is None else f" (record {index})"
        arrs = {name: _series(name, value, index)
                for name, value in (("t", tt), ("x", xx), ("v", vv), ("force", ff))}
        n = arrs["t"].size
        for name in ("x", "v", "force"):
            if arrs[name].size != n:
                raise ValueError(f"{name} has {arrs[name].size} samples but t has {n}{where}")
        if n < MIN_SAMPLES:
            raise ValueError(f"too few samples{where}: {n}; identification needs at least "
                             f"{MIN_SAMPLES}")
        steps = np.diff(arrs["t"])
        if np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0])
            raise ValueError(f"t must be strictly increasing{where}: t[{k + 1}] = "
                             f"{arrs['t'][k + 1]:g} s follows t[{k}] = {arrs['t'][k]:g} s")
        dt = (arrs["t"][-1] - arrs["t"][0]) / (n - 1)
        if np.max(np.abs(steps - dt)) > _DT_RTOL * dt:
            raise ValueError(f"t must be uniformly sampled{where}: steps range from "
                             f"{steps.min():g} to {steps.max():g} s (resample the record)")
        if uu is None:
            if v_max is not None:
                raise ValueError("the spencer model needs the command voltage (voltage=, or "
                                 "a 'voltage' column)")
            u = np.zeros(n)
        else:
            u = _series("voltage", np.full(n, uu, dtype=object) if np.ndim(uu) == 0 else uu,
                        index)
            if u.size != n:
                raise ValueError(f"voltage has {u.size} samples but t has {n}{where}")
            if v_max is None:  # Bouc-Wen: a fit holds for one voltage
                if np.ptp(u) > 0.0:
                    raise ValueError("the bouc-wen model has no voltage input: its parameters "
                                     "hold for one voltage; fit each voltage's records "
                                     "separately, or use the spencer model")
            elif u.min() < 0.0 or u.max() > v_max:
                raise ValueError(f"voltage must lie within [0, {v_max:g}] V{where}, got "
                                 f"{u.min():g} to {u.max():g} V")
        records.append(_Record(arrs["t"], arrs["x"], arrs["v"], arrs["force"], u, float(dt)))
    if not any(np.any(r.v != 0.0) for r in records):
        raise ValueError("the piston never moves (v = 0 throughout): nothing to identify")
    if not any(np.any(r.force != 0.0) for r in records):
        raise ValueError("the force is zero throughout: nothing to identify")
    return records


def _initial(spec: _Model, initial):
    if initial is None:
        return spec.params()
    if isinstance(initial, spec.params):
        return initial
    if isinstance(initial, dict):
        unknown = sorted(set(initial) - {f.name for f in fields(spec.params)})
        if unknown:
            raise ValueError(f"unknown {spec.name} parameter(s) in initial: {', '.join(unknown)}")
        return replace(spec.params(), **initial)
    raise ValueError(f"initial must be a {spec.params.__name__}, a dict of its fields or None, "
                     f"got {type(initial).__name__}")


def _fixed(spec: _Model, fixed) -> tuple:
    names = spec.parameter_names()
    if fixed is None:
        return DEFAULT_FIXED[spec.name]
    if isinstance(fixed, str):
        fixed = (fixed,)
    try:
        fixed = tuple(fixed)
    except TypeError:
        raise ValueError(f"fixed must be a sequence of parameter names, got {fixed!r}") from None
    unknown = [f for f in fixed if f not in names and f not in spec.settings]
    if unknown:
        raise ValueError(f"unknown {spec.name} parameter(s) in fixed: "
                         f"{', '.join(map(str, unknown))} (parameters: {', '.join(names)})")
    fixed = tuple(f for f in names if f in fixed)
    if len(fixed) == len(names):
        raise ValueError("every parameter is fixed: nothing to identify")
    return fixed


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


# --------------------------------------------------------------------------- model
class _Parametric:
    """The damper's equations with the free parameters symbolic, the fixed ones numbers.

    The model classes read their parameters as attributes of ``self.params``; handing
    them a namespace of SX symbols gives the very same expressions with the parameters
    as inputs (one source of truth for the equations). Fixed parameters stay numeric,
    so ``|z|^(n−1)`` with ``n = 2`` fixed is smooth at ``z = 0`` (a symbolic exponent's
    derivative is not)."""

    def __init__(self, spec: _Model, params, free: tuple):
        self.spec = spec
        self.names = tuple(free)
        self.p = ca.SX.sym("p", len(self.names))
        values = {f.name: getattr(params, f.name) for f in fields(params)}
        self.n = values["n"]
        values.update({n: self.p[i] for i, n in enumerate(self.names)})
        damper = spec.damper(SimpleNamespace(**values))
        self.nz = damper.nz
        x, v, z, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("z", self.nz), ca.SX.sym("u_v")
        self.dynamics = ca.Function(f"{spec.damper.name}_dynamics_p", [x, v, z, u, self.p],
                                    [ca.vertcat(damper.state_derivative(x, v, z, u))],
                                    ["x", "v", "z", "u_v", "p"], ["zdot"])
        self.force = ca.Function(f"{spec.damper.name}_force_p", [x, v, z, u, self.p],
                                 [damper.force_expression(x, v, z, u)],
                                 ["x", "v", "z", "u_v", "p"], ["F"])
        assert not self.dynamics.has_free() and not self.force.has_free()

    def vector(self, params) -> np.ndarray:
        """The free parameters of ``params`` in the order of ``p``."""
        return np.array([getattr(params, n) for n in self.names], dtype=float)

    def start_state(self, rec: _Record) -> np.ndarray:
        """A plausible initial state: the hysteresis at rest; Spencer's internal
        displacement at the piston's, its filter settled at the first voltage.

        With ``n`` free or below 2, the derivatives of ``z·|z|^(n−1)`` are not defined
        at ``z = 0`` (``ln 0``, ``0·∞``): the hysteresis then starts at 1e-12 m instead."""
        z0 = np.zeros(self.nz)
        if self.spec.name == "spencer":
            z0[0], z0[2] = rec.x[0], rec.voltage[0]
        if "n" in self.names or self.n < 2.0:
            z0[1 if self.spec.name == "spencer" else 0] = 1e-12
        return z0


def _stage_inputs(rec: _Record, m: int):
    """Piston position and velocity at the collocation points of every interval (cubic
    Hermite interpolation of the samples), and the held voltage; arrays (3, K)."""
    K = (rec.n - 1) * m
    k = np.arange(K) // m
    tau = ((np.arange(K) % m)[None, :] + RADAU_C[:, None]) / m          # (3, K) in [0, 1]
    x0, x1, v0, v1, h = rec.x[k], rec.x[k + 1], rec.v[k], rec.v[k + 1], rec.dt
    t2, t3 = tau ** 2, tau ** 3
    xs = ((2 * t3 - 3 * t2 + 1) * x0 + (t3 - 2 * t2 + tau) * h * v0
          + (-2 * t3 + 3 * t2) * x1 + (t3 - t2) * h * v1)
    vs = ((6 * t2 - 6 * tau) * (x0 - x1) / h + (3 * t2 - 4 * tau + 1) * v0
          + (3 * t2 - 2 * tau) * v1)
    us = np.broadcast_to(rec.voltage[k], (3, K))
    return xs, vs, us


def _scaled_defect(model: _Parametric, scale: np.ndarray, dp_dtheta: ca.Sparsity):
    """One interval's Radau IIA defects on states scaled by ``scale`` (``S``, ``Z`` and the
    defects all divided by it), and their Jacobian blocks.

    Returns ``defect(S, Z, xs, vs, u, h, p) -> d`` and
    ``blocks(S, Z, xs, vs, u, h, p, dp_dθ) -> (∂d/∂Z, ∂d/∂p · dp_dθ)``."""
    nz = model.nz
    S, Z = ca.SX.sym("S", nz), ca.SX.sym("Z", 3 * nz)
    xs, vs, u, h = ca.SX.sym("xs", 3), ca.SX.sym("vs", 3), ca.SX.sym("u"), ca.SX.sym("h")
    p = ca.SX.sym("p", model.p.numel())
    D = ca.SX.sym("dp_dtheta", dp_dtheta)
    sc = ca.DM(scale)
    Zs = [Z[i * nz:(i + 1) * nz] * sc for i in range(3)]
    F = [model.dynamics(xs[i], vs[i], Zs[i], u, p) for i in range(3)]
    d = ca.vertcat(*[(Zs[i] - S * sc - h * sum(RADAU_A[i, j] * F[j] for j in range(3))) / sc
                     for i in range(3)])
    args = [S, Z, xs, vs, u, h, p]
    names = ["S", "Z", "xs", "vs", "u_v", "h", "p"]
    defect = ca.Function("radau_defect", args, [d], names, ["defect"])
    blocks = ca.Function("radau_defect_jac", args + [D],
                         [ca.jacobian(d, Z), ca.mtimes(ca.jacobian(d, p), D)],
                         names + ["dp_dtheta"], ["dd_dZ", "dd_dtheta"])
    return defect, blocks


def _simulate(model: _Parametric, rec: _Record, m: int, pvec: np.ndarray):
    """The guess's states: stages ``(3, nz, K)`` and sample states ``(nz, n)``, by Newton on
    each interval's collocation equations (the NLP's own discretisation)."""
    nz = model.nz
    defect, _ = _scaled_defect(model, np.ones(nz), ca.Sparsity.dense(pvec.size, 0))
    Z, S = ca.MX.sym("Z", 3 * nz), ca.MX.sym("S", nz)
    xs, vs, u, p = ca.MX.sym("xs", 3), ca.MX.sym("vs", 3), ca.MX.sym("u"), ca.MX.sym("p", pvec.size)
    h = rec.dt / m
    g = ca.Function("g", [Z, ca.vertcat(S, xs, vs, u, p)], [defect(S, Z, xs, vs, u, h, p)])
    rf = ca.rootfinder("radau_solve", "newton", g,
                       {"abstol": 1e-13, "abstolStep": 1e-15, "max_iter": 60,
                        "error_on_fail": False})
    Zsol = rf(ca.repmat(S, 3, 1), ca.vertcat(S, xs, vs, u, p))
    step = ca.Function("step", [S, xs, vs, u, p], [Zsol[2 * nz:], Zsol])
    xs_n, vs_n, us_n = _stage_inputs(rec, m)
    K = xs_n.shape[1]
    run = step.mapaccum("run", K, [0], [0])
    _, Zall = run(model.start_state(rec), xs_n, vs_n, us_n[0:1, :], pvec)
    Zall = np.array(Zall, dtype=float)                                 # (3nz, K)
    stages = np.stack([Zall[i * nz:(i + 1) * nz, :] for i in range(3)])  # (3, nz, K)
    z0 = model.start_state(rec)
    samples = np.column_stack([z0, stages[2][:, m - 1::m]])
    return stages, samples


def _model_force(model: _Parametric, rec: _Record, samples: np.ndarray, pvec) -> np.ndarray:
    return np.array(model.force.map(rec.n)(rec.x[None, :], rec.v[None, :], samples,
                                            rec.voltage[None, :], pvec), dtype=float).ravel()


# --------------------------------------------------------------------------- guess
def _refine(spec: _Model, model: _Parametric, params, free: tuple, records, sims):
    """Linear least squares on the parameters the force is linear in, the guess's
    states held (see the module docstring); returns the refined parameters."""
    F = np.concatenate([r.force for r in records])
    if spec.name == "bouc-wen":
        p = params
        x = np.concatenate([r.x for r in records])
        v = np.concatenate([r.v for r in records])
        z = np.concatenate([s[1][0] for s in sims])
        columns, names, known = [], [], np.zeros_like(F)
        # F = c0·v + α·z + k0·x + f_off,  f_off = −k0·x0
        for name, reg in (("c0", v), ("alpha", z), ("k0", x if "x0" in free else x - p.x0)):
            if name in free:
                columns.append(reg)
                names.append(name)
            else:
                known += getattr(p, name) * reg
        if "x0" in free:
            columns.append(np.ones_like(F))
            names.append("offset")
        elif "k0" not in free:
            known -= p.k0 * p.x0
        if not columns:
            return params
        coef, *_ = np.linalg.lstsq(np.column_stack(columns), F - known, rcond=None)
        values = dict(zip(names, coef))
        if any(values[n] <= 0.0 for n in names if n != "offset"):
            return params  # not a damper: keep the user's guess
        if "offset" in values:
            values["x0"] = -values.pop("offset") / values.get("k0", p.k0)
        return replace(params, **values)
    # spencer: a common gain on the (free) force coefficients, and the offset
    if not any(n in free for n in spec.gain):
        return params
    pvec = model.vector(params)
    G = np.concatenate([_model_force(model, r, s[1], pvec) for r, s in zip(records, sims)])
    G = G + params.k1 * params.x0          # the part proportional to the gain
    if "x0" in free:
        A = np.column_stack([G, np.ones_like(F)])
        (gain, offset), *_ = np.linalg.lstsq(A, F, rcond=None)
    else:
        gain = float(np.dot(G - params.k1 * params.x0, F)
                     / np.dot(G - params.k1 * params.x0, G - params.k1 * params.x0))
        offset = None
    if not gain > 0.0:
        return params
    values = {n: getattr(params, n) * gain for n in spec.gain if n in free}
    k1 = values.get("k1", params.k1)
    if offset is not None and k1 > 0.0:
        values["x0"] = -offset / k1
    return replace(params, **values)


# --------------------------------------------------------------------------- solve
def identify(model: str, t, x, v, force, voltage=None, *, initial=None, fixed=None,
             max_iter: int = 300, tol: float = 1e-9, hessian: str = "gauss-newton",
             substeps: int = 1, refine_initial: bool = True,
             ipopt_options: dict | None = None) -> IdentificationResult:
    """Fit a Bouc-Wen or Spencer damper to measured force by IPOPT (direct collocation).

    ``x0`` is fitted through the force offset ``−k·x0`` (module docstring); ``A`` and
    ``n`` (and Spencer's ``η``, ``c1b``) are held unless ``fixed`` says otherwise.

    Parameters
    ----------
    model : {"bouc-wen", "spencer"}
    t, x, v, force : array_like, or lists of them
        Time [s] (uniform, strictly increasing), piston displacement [m], velocity
        [m/s] and damper force [N] (positive in tension, as :mod:`models.dampers`). A
        list of arrays for each is several records (e.g. loops at several voltages and
        frequencies), each with its own sample time and free initial state.
    voltage : array_like, float or list, optional
        Command voltage [V] within ``[0, v_max]`` — required for ``"spencer"``; held
        over each sample. A float is a constant voltage; with several records, one value
        or array per record. Bouc-Wen has no voltage input: a constant one is accepted
        (and ignored), a varying one rejected.
    initial : params dataclass or dict, optional
        The initial guess (a dict overrides fields of the thesis parameters); default
        the thesis parameters. Free parameters must be positive here (log scaling),
        except ``x0``.
    fixed : sequence of str, optional
        Parameters held at their initial values; default :data:`DEFAULT_FIXED`
        (Bouc-Wen: n, A; Spencer: n, A, η, c1b — see the module docstring for why);
        a given tuple replaces the default. ``v_max`` is a setting, never identified.
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT tolerance (on the scaled problem).
    hessian : {"gauss-newton", "exact", "limited-memory"}
        Second derivatives for IPOPT (module docstring: measured costs).
    substeps : int
        Collocation intervals per sample (raise it for coarse samples of a stiff damper).
    refine_initial : bool
        Refine the guess's force-linear parameters by linear least squares first.
    ipopt_options : dict, optional
        Further IPOPT options by name; they override the ones above.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    ValueError
        Bad input: unknown model, mismatched lengths, non-finite values, t not strictly
        increasing or not uniform, fewer than :data:`MIN_SAMPLES` samples, voltage
        missing (Spencer) or outside ``[0, v_max]``, unknown or all parameters fixed, a
        free parameter not positive in ``initial``.
    IdentificationError
        IPOPT did not converge, or its answer is not finite.
    """
    start = time.perf_counter()
    spec = _model(model)
    params0 = _initial(spec, initial)
    fixed = _fixed(spec, fixed)
    max_iter = _positive_int("max_iter", max_iter)
    substeps = _positive_int("substeps", substeps)
    if hessian not in HESSIANS:
        raise ValueError(f"hessian must be one of {', '.join(HESSIANS)}, got {hessian!r}")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number, got {tol!r}")
    if not isinstance(refine_initial, bool):
        raise ValueError(f"refine_initial must be True or False, got {refine_initial!r}")
    v_max = params0.v_max if spec.name == "spencer" else None
    records = _records(spec, t, x, v, force, voltage, v_max)
    names = spec.parameter_names()
    free = tuple(n for n in names if n not in fixed)
    k_name = spec.stiffness
    for name in free:
        if name != "x0" and not getattr(params0, name) > 0.0:
            raise ValueError(f"the initial {name} is {getattr(params0, name):g}: a free "
                             f"parameter must start positive (it is scaled in log space); "
                             f"give a positive guess or fix it")
    if "x0" in free and not getattr(params0, k_name) > 0.0:
        raise ValueError(f"x0 is identified through the offset −{k_name}·x0, which needs "
                         f"{k_name} > 0; fix x0 or give a positive {k_name}")
    m = substeps
    mdl = _Parametric(spec, params0, free)
    nz = mdl.nz
    F_all = np.concatenate([r.force for r in records])
    f_rms = float(np.sqrt(np.mean(F_all ** 2)))

    # ---- the initial guess: states simulated, force-linear parameters refined
    sims = [_simulate(mdl, r, m, mdl.vector(params0)) for r in records]
    simulated = all(np.all(np.isfinite(s[0])) for s in sims)
    if not simulated:
        sims = None  # Newton failed somewhere: start the states from rest instead
    if refine_initial and sims is not None:
        params0 = _refine(spec, mdl, params0, free, records, sims)
    if sims is None:
        sims = []
        for r in records:
            K = (r.n - 1) * m
            z0 = mdl.start_state(r)
            sims.append((np.repeat(z0[None, :, None], 3, axis=0) * np.ones((3, nz, K)),
                         np.repeat(z0[:, None], r.n, axis=1)))
    scale = np.max(np.abs(np.concatenate([s[0].transpose(1, 0, 2).reshape(nz, -1)
                                          for s in sims], axis=1)), axis=1)
    scale = np.where(scale > 0.0, scale, 1.0)
    if spec.name == "spencer":
        scale[2] = max(scale[2], params0.v_max)

    # ---- the NLP: θ (scaled parameters), every record's initial state and stages
    theta, p_vec, lb, ub, theta0 = _parameter_map(free, params0, k_name, f_rms)
    nlp = _transcribe(mdl, records, sims, scale, m, theta, p_vec, F_all, f_rms)
    w, g, res = nlp["x"], nlp["g"], nlp["residual"]
    n_total = F_all.size
    opts = {"print_time": False, "jac_g": nlp["jac_g"],
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": float(tol),
                      "mumps_pivot_order": _MUMPS_ORDER,
                      "hessian_approximation": ("limited-memory" if hessian == "limited-memory"
                                                else "exact"),
                      **dict(ipopt_options or {})}}
    if hessian == "gauss-newton":
        # ∇²L ≈ Jᵣᵀ Jᵣ / N: the residuals' curvature and the defects' (weighted by λ_g,
        # which vanish with the residual) dropped — constrained Gauss-Newton
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        Jr = ca.jacobian(res, w)
        H = ca.triu(lam_f * ca.mtimes(Jr.T, Jr) / n_total)
        opts["hess_lag"] = ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g], [H],
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    solver = ca.nlpsol("damper_identification", "ipopt",
                       {"x": w, "f": 0.5 * ca.sumsqr(res) / n_total, "g": g}, opts)
    residual_fun = ca.Function("residual", [w], [res * f_rms])
    w0 = np.concatenate([theta0, nlp["x0"]])
    initial_rms = float(np.sqrt(np.mean(np.array(residual_fun(w0)) ** 2)))
    n_theta = len(free)
    lbx = np.concatenate([lb, np.full(w.numel() - n_theta, -np.inf)])
    ubx = np.concatenate([ub, np.full(w.numel() - n_theta, np.inf)])
    build_seconds = time.perf_counter() - start

    sol, status, iterations, solve_seconds = solve_ipopt(solver, x0=w0, lbx=lbx, ubx=ubx,
                                                         lbg=0.0, ubg=0.0)
    if status not in _ACCEPTED:
        raise IdentificationError(
            f"IPOPT did not identify the {spec.name} damper: {status} after {iterations} "
            "iterations" + (" (raise max_iter)" if "Iterations" in status else
                            " (try another initial guess, or fix more parameters)"))
    w_opt = np.array(sol["x"], dtype=float).ravel()
    th = w_opt[:n_theta]
    p_opt = np.array(ca.Function("p", [theta], [p_vec])(th), dtype=float).ravel()
    fitted_res = np.array(residual_fun(w_opt), dtype=float).ravel()
    if not (np.all(np.isfinite(p_opt)) and np.all(np.isfinite(fitted_res))):
        raise IdentificationError(f"IPOPT reported {status} but the fit is not finite")
    try:
        params = replace(params0, **dict(zip(free, p_opt)))
    except ValueError as exc:
        raise IdentificationError(f"the fitted parameters are not a valid {spec.name} "
                                  f"damper: {exc}") from None
    at_bounds = tuple(name for i, name in enumerate(free)
                      if min(th[i] - lb[i], ub[i] - th[i]) < 1e-6)
    rms = float(np.sqrt(np.mean(fitted_res ** 2)))
    info = {"samples": int(n_total), "records": len(records),
            "dt": [r.dt for r in records], "substeps": m, "hessian": hessian,
            "objective": float(sol["f"]), "variables": int(w.numel()),
            "constraints": int(g.numel()), "initial_rms_residual": initial_rms,
            "force_rms": f_rms, "solver": "ipopt (mumps)",
            "initial_states": "simulated" if simulated else "at rest"}
    return IdentificationResult(
        model=spec.name, params=params, initial=params0, free=free, fixed=fixed,
        rms_residual=rms, relative_rms=rms / f_rms, status=status, iterations=iterations,
        solve_seconds=solve_seconds, build_seconds=build_seconds,
        fitted_force=F_all + fitted_res, residual=fitted_res, at_bounds=at_bounds, info=info)


def _parameter_map(free: tuple, params0, k_name: str, f_rms: float):
    """``θ`` and the physical free parameters ``p(θ)``: ``p = p_init·exp(θ)``, except
    ``x0 = −f_rms·θ_off / k`` (``θ_off`` the force offset ``−k·x0`` over the force RMS).
    Returns ``(θ, p(θ), lower bounds, upper bounds, θ at the initial guess)``."""
    theta = ca.MX.sym("theta", len(free))
    lb, ub, theta0, values = [], [], [], {}
    for i, name in enumerate(free):
        if name == "x0":
            lb.append(-_OFFSET_BOUND)
            ub.append(_OFFSET_BOUND)
            theta0.append(-getattr(params0, k_name) * params0.x0 / f_rms)
            continue
        low = 1.0 / _RATIO_BOUND
        if name == "n":  # n >= 1
            low = max(low, 1.0 / getattr(params0, name))
        lb.append(math.log(low))
        ub.append(math.log(_RATIO_BOUND))
        theta0.append(0.0)
        values[name] = getattr(params0, name) * ca.exp(theta[i])
    if "x0" in free:
        k = values[k_name] if k_name in free else getattr(params0, k_name)
        values["x0"] = -f_rms * theta[free.index("x0")] / k
    return theta, ca.vertcat(*[values[n] for n in free]), np.array(lb), np.array(ub), \
        np.array(theta0)


def _transcribe(mdl: _Parametric, records, sims, scale, m: int, theta, p_vec, F_all, f_rms):
    """The collocation NLP over every record: variables (after ``θ``) the initial states
    ``z0`` (nz × records) and the stages ``Z = [Z1; Z2; Z3]`` (3nz × intervals), scaled;
    the defects ``g`` of one mapped interval function; the force residuals over the force
    RMS; and ``jac_g``, the defects' Jacobian assembled from per-interval blocks (CasADi's
    own would colour the dense parameter columns into one sweep per parameter)."""
    nz, R, n_theta = mdl.nz, len(records), theta.numel()
    K_all = [(r.n - 1) * m for r in records]
    K_tot = sum(K_all)
    z0s = ca.MX.sym("z0", nz, R)
    Z = ca.MX.sym("Z", 3 * nz, K_tot)
    starts, at_samples, guess_z0, guess_Z, first = [], [], [], [], []
    col = 0
    for i, (r, K, (stages, samples)) in enumerate(zip(records, K_all, sims)):
        last = Z[2 * nz:, col:col + K]                 # Z3: the state at each interval's end
        starts.append(ca.horzcat(z0s[:, i], last[:, :-1]))
        at_samples.append(ca.horzcat(z0s[:, i], last[:, m - 1::m]))
        guess_z0.append(samples[:, 0] / scale)
        guess_Z.append((stages / scale[None, :, None]).reshape(3 * nz, K))
        first.append(col)
        col += K
    inputs = [_stage_inputs(r, m) for r in records]
    data = [ca.DM(np.hstack([i[j] for i in inputs])) for j in range(2)]
    data.append(ca.DM(np.hstack([i[2][:1] for i in inputs])))
    steps = np.concatenate([np.full(K, r.dt / m) for r, K in zip(records, K_all)])
    data.append(ca.DM(steps[None, :]))
    S = ca.horzcat(*starts)
    dp_dtheta = ca.jacobian(p_vec, theta)
    defect, blocks = _scaled_defect(mdl, scale, dp_dtheta.sparsity())
    g = ca.vec(defect.map(K_tot)(S, Z, *data, p_vec))

    # ∂g/∂w from the blocks ∂d/∂Z (3nz × 3nz) and ∂d/∂θ (3nz × nθ) of every interval
    # and ∂d/∂S = −I; rows k·3nz + i, columns θ | z0 (nθ + r·nz + j) |
    # Z (nθ + R·nz + k·3nz + c)
    JZ, Jth = blocks.map(K_tot)(S, Z, *data, p_vec, dp_dtheta)
    nr, z_base = 3 * nz, n_theta + R * nz
    k = np.arange(K_tot)[:, None]
    r_th, c_th = (np.array(a) for a in blocks.sparsity_out(1).get_triplet())
    r_z, c_z = (np.array(a) for a in blocks.sparsity_out(0).get_triplet())
    # the interval start: z0 of its record for the first interval, else Z3 before it
    start_cols = z_base + (k - 1) * nr + 2 * nz + np.arange(nz)[None, :]
    for r_index, c in enumerate(first):
        start_cols[c] = n_theta + r_index * nz + np.arange(nz)
    rows = np.concatenate([(k * nr + r_th).ravel(), (k * nr + r_z).ravel(),
                           (k[:, :, None] * nr + np.arange(3)[None, :, None] * nz
                            + np.arange(nz)[None, None, :]).ravel()])
    cols = np.concatenate([np.broadcast_to(c_th, (K_tot, c_th.size)).ravel(),
                           (z_base + k * nr + c_z).ravel(),
                           np.broadcast_to(start_cols[:, None, :], (K_tot, 3, nz)).ravel()])
    n_w = z_base + nr * K_tot
    sp, order = ca.Sparsity.triplet(g.numel(), n_w, rows.tolist(), cols.tolist(), False)
    values = ca.vertcat(Jth.nz[:], JZ.nz[:], -ca.DM.ones(3 * nz * K_tot))
    w = ca.vertcat(theta, ca.vec(z0s), ca.vec(Z))
    jac_g = ca.Function("nlp_jac_g", [w, ca.MX.sym("p", 0)], [g, ca.MX(sp, values[order])],
                        ["x", "p"], ["g", "jac_g_x"])

    n_total = F_all.size
    x_all, v_all, u_all = (ca.DM(np.concatenate([getattr(r, a) for r in records])[None, :])
                           for a in ("x", "v", "voltage"))
    zs = ca.horzcat(*at_samples) * ca.repmat(ca.DM(scale), 1, n_total)
    force = mdl.force.map(n_total)(x_all, v_all, zs, u_all, p_vec)
    residual = ca.vec(force - ca.DM(F_all[None, :])) / f_rms
    x0 = np.concatenate([np.column_stack(guess_z0).ravel(order="F"),
                         np.hstack(guess_Z).ravel(order="F")])
    return {"x": w, "g": g, "jac_g": jac_g, "residual": residual, "x0": x0}


# --------------------------------------------------------------------------- CSV
def load_csv(path) -> dict:
    """Read a record from CSV: a header row naming ``t, x, v, force`` and optionally
    ``voltage`` (SI units, any order, case-insensitive; other columns are ignored),
    then one row of numbers per sample.

    Returns
    -------
    dict of str -> ndarray
        ``t, x, v, force`` and ``voltage`` when the file has that column.

    Raises
    ------
    ValueError
        Empty file, a required column missing or repeated, a row of the wrong length,
        a non-numeric or non-finite cell (its line and column named), fewer than
        :data:`MIN_SAMPLES` data rows.
    """
    path = Path(path)
    with open(path, newline="") as fh:
        rows = [(i + 1, row) for i, row in enumerate(csv.reader(fh))
                if any(cell.strip() for cell in row)]
    if not rows:
        raise ValueError(f"{path} is empty: expected a header row {','.join(CSV_COLUMNS)}"
                         f"[,{','.join(CSV_OPTIONAL)}] and data rows")
    header = rows[0][1]
    names = [cell.strip().lower() for cell in header]
    wanted = CSV_COLUMNS + CSV_OPTIONAL
    columns = {}
    for name in wanted:
        where = [j for j, n in enumerate(names) if n == name]
        if len(where) > 1:
            raise ValueError(f"{path}: column {name!r} appears {len(where)} times in the header")
        if where:
            columns[name] = where[0]
    missing = [n for n in CSV_COLUMNS if n not in columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(repr(n) for n in missing)} "
                         f"(header: {','.join(c.strip() for c in header)}; expected "
                         f"{','.join(CSV_COLUMNS)}[,{','.join(CSV_OPTIONAL)}])")
    data = {name: [] for name in columns}
    for number, (line, row) in enumerate(rows[1:], start=1):
        where = f"{path}, data row {number} (line {line})"
        if len(row) != len(header):
            raise ValueError(f"{where}: {len(row)} cells, the header has {len(header)}")
        for name, j in columns.items():
            cell = row[j].strip()
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"{where}, column {name!r}: {cell!r} is not a number") from None
            if not math.isfinite(value):
                raise ValueError(f"{where}, column {name!r}: {cell!r} is not finite")
            data[name].append(value)
    count = len(rows) - 1
    if count < MIN_SAMPLES:
        raise ValueError(f"{path} has {count} data row(s); identification needs at least "
                         f"{MIN_SAMPLES}")
    return {name: np.array(values) for name, values in data.items()}


def identify_csv(model: str, path, **kw) -> IdentificationResult:
    """:func:`identify` on a record read by :func:`load_csv` (``voltage`` from its column
    when there is one); keyword arguments go to :func:`identify`."""
    data = load_csv(path)
    return identify(model, data["t"], data["x"], data["v"], data["force"],
                    data.get("voltage"), **kw)
