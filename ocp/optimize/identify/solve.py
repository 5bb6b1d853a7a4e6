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
imperfect guess need not be a consistent trajectory. The package's modules, one job
each: :mod:`~ocp.optimize.identify.data` (records, CSV),
:mod:`~ocp.optimize.identify.transcription` (the collocation, its scaling and
Jacobian), :mod:`~ocp.optimize.identify.guess` (the model table and initial guesses),
and this one (the parameter map, IPOPT, the result).

**Parameter scaling.** Each free parameter is a log-ratio to its initial value,
``p = p_init·exp(θ)``, ``θ ∈ [ln 1e-3, ln 1e3]`` (``n`` additionally ≥ 1), so every
variable is O(1) whatever the damper's size; the force offset (below) is a multiple of
the force RMS (:func:`_parameter_map`).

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

**Hessian** (``hessian=``; measured costs on the test records: ``benchmarks/README.md``):

* ``"gauss-newton"`` (default): ``∇²L ≈ Jᵣᵀ Jᵣ / N``, the residuals' and the defects'
  curvature dropped (constrained Gauss-Newton, as in multiple-shooting parameter
  estimation; exact at a zero residual). The default because it is cheap to build
  and, on the test records, converges in as few iterations as the exact Hessian or
  fewer.
* ``"exact"``: CasADi's Hessian of the Lagrangian: much more expensive to build; on
  Bouc-Wen it reaches the same optimum, on the Spencer record it needed more
  iterations and ended in a worse local optimum.
* ``"limited-memory"``: IPOPT's L-BFGS: did not converge within the iteration limits on
  the test records.

MUMPS uses the QAMD ordering: METIS, IPOPT's default, was slower on these
arrow-shaped KKT systems.

If IPOPT ends with a status other than ``Solve_Succeeded`` / ``Solved_To_Acceptable_Level``,
or the fit is not finite, :class:`IdentificationError` (a ``RuntimeError``) is raised.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields, replace

import casadi as ca
import numpy as np

from models._validation import (check_bool, check_choice, check_memory, check_positive,
                                check_positive_int)
from ocp.optimize._ipopt import ACCEPTED as _ACCEPTED
from ocp.optimize._ipopt import IterationProgress
from ocp.optimize._ipopt import solve as solve_ipopt
from ocp.optimize.identify.data import _records, load_csv
from ocp.optimize.identify.guess import _check_start, _fixed, _guess, _initial, _model
from ocp.optimize.identify.transcription import _Parametric, _state_scale, _transcribe

__all__ = ["HESSIANS", "IdentificationError", "IdentificationResult", "identify",
           "identify_csv"]

#: choices of ``hessian``: constrained Gauss-Newton (default), CasADi's exact Hessian of
#: the Lagrangian, IPOPT's limited-memory BFGS
HESSIANS = ("gauss-newton", "exact", "limited-memory")

#: a free parameter may move by this factor either way from its initial value
_RATIO_BOUND = 1e3
#: the force offset's bound, in multiples of the force RMS
_OFFSET_BOUND = 100.0
#: MUMPS ordering: QAMD (METIS, IPOPT's default, was slower on these arrow-shaped KKT
#: systems)
_MUMPS_ORDER = 6


class IdentificationError(RuntimeError):
    """IPOPT did not solve the identification problem (its status is in the message)."""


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
        The initial guess given (default the thesis parameters).
    refined_initial : BoucWenParams or SpencerParams
        The guess IPOPT started from: ``initial`` with its force-linear parameters
        refined by linear least squares (``refine_initial``; else ``initial``).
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
    refined_initial: object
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
                **{key: {f.name: getattr(p, f.name) for f in fields(p)} for key, p in
                   (("initial", self.initial), ("refined_initial", self.refined_initial))},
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
        was, now = self.initial, self.refined_initial
        refined = [f"{n} {getattr(was, n):.4g} -> {getattr(now, n):.4g}" for n in self.free
                   if getattr(was, n) != getattr(now, n)]
        if refined:
            lines.append("  IPOPT started from the initial guess refined by linear least "
                         "squares: " + ", ".join(refined))
        return "\n".join(lines)


def identify(model: str, t, x, v, force, voltage=None, *, initial=None, fixed=None,
             max_iter: int = 300, tol: float = 1e-9, hessian: str = "gauss-newton",
             substeps: int = 1, refine_initial: bool = True,
             ipopt_options: dict | None = None, progress: bool = False) -> IdentificationResult:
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
        or array per record. Bouc-Wen has no voltage input: one other than zero is
        refused (its parameters hold for the current the record was measured at).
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
        Second derivatives for IPOPT (module docstring).
    substeps : int
        Collocation intervals per sample (raise it for coarse samples of a stiff damper).
    refine_initial : bool
        Refine the force-linear parameters of ``initial`` by linear least squares
        first (the result reports both: ``initial``, ``refined_initial``).
    ipopt_options : dict, optional
        Further IPOPT options by name; they override the ones above.
    progress : bool
        Show IPOPT's iterations as a progress bar (on a terminal).

    Returns
    -------
    IdentificationResult

    Raises
    ------
    ValueError
        Bad input: unknown model, mismatched lengths, non-finite values, t not strictly
        increasing or not uniform, fewer than :data:`MIN_SAMPLES` samples, a value no
        damper gives (force above 1e7 N …), ``v`` not ``dx/dt`` (units), voltage
        missing (Spencer) or outside ``[0, v_max]``, unknown or all parameters fixed, a
        free parameter not positive in ``initial``, a record whose NLP would not fit in
        memory (refused before it is built).
    IdentificationError
        IPOPT did not converge, or its answer is not finite.
    """
    start = time.perf_counter()
    spec = _model(model)
    params0 = _initial(spec, initial)
    fixed = _fixed(spec, fixed)
    max_iter = check_positive_int("max_iter", max_iter)
    substeps = check_positive_int("substeps", substeps)
    check_choice("hessian", hessian, HESSIANS)
    tol = check_positive("tol", tol)
    check_bool("refine_initial", refine_initial)
    v_max = params0.v_max if spec.name == "spencer" else None
    records = _records(t, x, v, force, voltage, v_max)
    samples = sum(r.n for r in records)
    check_memory(f"identifying the {spec.name} damper on {samples:,} samples x {substeps} "
                 f"substep(s)", samples * substeps * spec.interval_bytes,
                 advice="identify on a shorter record (a few loops at each voltage are "
                        "enough), or resample it")
    names = spec.parameter_names()
    free = tuple(n for n in names if n not in fixed)
    k_name = spec.stiffness
    _check_start(spec, params0, free)
    m = substeps
    mdl = _Parametric(spec, params0, free)
    nz = mdl.nz
    F_all = np.concatenate([r.force for r in records])
    f_rms = float(np.sqrt(np.mean(F_all ** 2)))

    # ---- the initial guess: states simulated, force-linear parameters refined
    given = params0
    params0, sims, simulated = _guess(spec, mdl, params0, free, records, m, refine_initial)
    scale = _state_scale(sims, nz, v_max)

    # ---- the NLP: θ (scaled parameters), every record's initial state and stages
    theta, p_vec, lb, ub, theta0 = _parameter_map(free, params0, k_name, f_rms)
    nlp = _transcribe(mdl, records, sims, scale, m, theta, p_vec, F_all, f_rms)
    w, g, res = nlp["x"], nlp["g"], nlp["residual"]
    n_total = F_all.size
    bar = IterationProgress(w.numel(), g.numel(), max_iter, f"identifying {spec.name}",
                            enabled=progress)
    solver = _solver(nlp, n_total, hessian, max_iter, tol, ipopt_options, bar.callback)
    residual_fun = ca.Function("residual", [w], [res * f_rms])
    w0 = np.concatenate([theta0, nlp["x0"]])
    with np.errstate(over="ignore"):  # a wild guess's residual: inf, not a warning
        initial_rms = float(np.sqrt(np.mean(np.array(residual_fun(w0)) ** 2)))
    n_theta = len(free)
    lbx = np.concatenate([lb, np.full(w.numel() - n_theta, -np.inf)])
    ubx = np.concatenate([ub, np.full(w.numel() - n_theta, np.inf)])
    build_seconds = time.perf_counter() - start

    with bar:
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
        model=spec.name, params=params, initial=given, refined_initial=params0, free=free,
        fixed=fixed, rms_residual=rms, relative_rms=rms / f_rms, status=status,
        iterations=iterations, solve_seconds=solve_seconds, build_seconds=build_seconds,
        fitted_force=F_all + fitted_res, residual=fitted_res, at_bounds=at_bounds, info=info)


def _solver(nlp: dict, n_total: int, hessian: str, max_iter: int, tol: float,
            ipopt_options: dict | None, callback=None):
    """IPOPT (MUMPS, QAMD ordering) on ``½·|residual|² / N`` subject to the defects, with
    the block-assembled ``jac_g`` and, for ``"gauss-newton"``, the Hessian ``Jᵣᵀ Jᵣ / N``;
    ``callback`` is IPOPT's iteration callback (a progress bar), if any."""
    w, g, res = nlp["x"], nlp["g"], nlp["residual"]
    opts = {"print_time": False, "show_eval_warnings": False, "jac_g": nlp["jac_g"],
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": tol,
                      "mumps_pivot_order": _MUMPS_ORDER,
                      "hessian_approximation": ("limited-memory" if hessian == "limited-memory"
                                                else "exact"),
                      **dict(ipopt_options or {})}}
    if callback is not None:
        opts["iteration_callback"] = callback
    if hessian == "gauss-newton":
        # ∇²L ≈ Jᵣᵀ Jᵣ / N: the residuals' curvature and the defects' (weighted by λ_g,
        # which vanish with the residual) dropped — constrained Gauss-Newton
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        Jr = ca.jacobian(res, w)
        H = ca.triu(lam_f * ca.mtimes(Jr.T, Jr) / n_total)
        opts["hess_lag"] = ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g], [H],
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return ca.nlpsol("damper_identification", "ipopt",
                     {"x": w, "f": 0.5 * ca.sumsqr(res) / n_total, "g": g}, opts)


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


def identify_csv(model: str, path, **kw) -> IdentificationResult:
    """:func:`identify` on a record read by :func:`load_csv` (``voltage`` from its column
    when there is one, a bar over the file with ``progress=True``); keyword arguments go
    to :func:`identify`."""
    data = load_csv(path, progress=kw.get("progress", False))
    return identify(model, data["t"], data["x"], data["v"], data["force"],
                    data.get("voltage"), **kw)
