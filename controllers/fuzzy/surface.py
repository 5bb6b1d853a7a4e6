"""Fuzzy logic controller (thesis §6.2): Table 6.1 as a smooth Gaussian surface.

Inputs are the body position ``x_s`` [m] and velocity ``v_s`` [m/s], each normalised to
``[−1, 1]`` and described by seven Gaussian sets NB … PB; 49 rules (Table 6.1, see
:mod:`controllers.fuzzy.rules`) give a force label; the output on ``[−1, 1]`` times a
maximum force is the demanded damper force. Two encodings of the same rule base:

* :func:`exact_mamdani` — the textbook Mamdani controller in numpy: ``min`` for AND,
  ``min`` implication, ``max`` aggregation, centroid of the aggregated set on a sampled
  output universe. It is the reference: it equals scikit-fuzzy's ``skfuzzy.control`` to
  round-off (≈ 5e-14) at inputs on the universe's samples (tested to 1e-6 on a 21×21
  grid); between samples the two differ by ≤ 1.5e-6 because scikit-fuzzy interpolates
  the input sets linearly between samples where we evaluate the Gaussians exactly.
* :func:`smooth_surface` — what the controller compiles into the loop: product t-norm
  and the weighted average of the output centres,

      y = Σ_r μ_{A_r}(xn) μ_{B_r}(vn) c_r / Σ_r μ_{A_r}(xn) μ_{B_r}(vn),

  a differentiable (C^∞) surface, so its parameters can be tuned by gradient
  (:mod:`ocp.optimize.tuning`). With the default settings it deviates from the exact
  Mamdani surface by at most 0.233 and by 0.076 RMS over ``[−1, 1]²`` (201×201 grid);
  both are odd, ``y(−xn, −vn) = −y(xn, vn)``. The smooth surface is the steeper one
  near the PB/NB plateaus: the largest deviation is at ``(xn, vn) ≈ ±(0.88, 0.55)``,
  0.96 smooth vs 0.72 exact (the centroid is pulled towards zero by the partly firing
  PM and PS sets); at the corners it is 1.000 vs 0.904 (the centroid of the PB set
  truncated at the end of the universe).

Input scaling (``FuzzySettings.scaling``):

* ``"fixed"`` — ``xn = sat(x_s / x_scale)``, ``vn = sat(v_s / v_scale)``, saturated to
  ``[−1, 1]``; causal, memoryless.
* ``"adaptive"`` — causal: each signal ``s`` is divided by a running peak envelope kept
  in the law's state, ``m_k = max(|s_k|, λ m_{k−1}, m_min)`` with ``λ = exp(−dt/τ)``
  (``τ = forgetting_time``) and the floor ``m_min`` (``x_scale_min``, ``v_scale_min``),
  so it never divides by ≈ 0; ``c0 = m_min``.
* ``"thesis"`` — the thesis' Fig. 6.7: divide by the maximum ``|x_s|`` and ``|v_s|`` of the
  whole run. That is **not causal**: the maxima must be known in advance and are given as
  ``x_scale`` / ``v_scale`` (the caller obtains them from a prior run, e.g. with
  :meth:`FuzzySettings.with_run_maxima`). Numerically it is the fixed law.

With the default settings on ISO 8608 class C at 20 m/s (seeds 0–5, 10 s, dt = 1 ms) the
RMS body acceleration is 0.79–0.90 of the passive car's with fixed scaling, 0.80–0.94
with the thesis' run maxima and 0.84–1.03 adaptive (the envelope makes every new peak
a full-scale input); RMS tyre deflection 0.83–0.90 in all three. The defaults were
chosen from the physical ranges documented on :class:`FuzzySettings`, not fitted to
the thesis' ratios.

On the quarter car with seat (``vehicle.nu == 2``) the suspension force comes from
``(x_s, v_s)`` and the seat force from the seat's ``(x_p, v_p)`` with the same surface,
the seat's own maximum force and scales. The demand goes through the semi-active
actuator (dissipative clipping) in the simulator, not here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import casadi as ca
import numpy as np

from controllers.fuzzy.rules import LABELS, RULES
from controllers.base import ControlLaw, Controller
from models._validation import check_finite, check_positive

__all__ = ["FuzzySettings", "FuzzyController", "exact_mamdani", "smooth_surface",
           "smooth_surface_numpy", "surface_grid", "to_skfuzzy", "surface_expression", "rule_matrix",
           "SCALING_MODES", "LABELS", "RULES"]

SCALING_MODES = ("fixed", "adaptive", "thesis")

_DEFAULT_INPUT_CENTRES = tuple(float(c) for c in np.linspace(-1.0, 1.0, 7))
_DEFAULT_OUTPUT_CENTRES = (-1.0, -0.6, -0.3, 0.0, 0.3, 0.6, 1.0)


def _centres(name: str, value) -> tuple:
    try:
        c = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be seven real numbers, got {value!r}.") from None
    if c.size != 7:
        raise ValueError(f"{name} must have seven entries (NB … PB), got {c.size}.")
    if not np.all(np.isfinite(c)) or np.any(np.abs(c) > 1.0):
        raise ValueError(f"{name} must be finite and within [-1, 1], got {tuple(c)}.")
    if np.any(np.diff(c) <= 0.0):
        raise ValueError(f"{name} must be strictly increasing (NB < NM < … < PB), got {tuple(c)}.")
    return tuple(float(v) for v in c)


@dataclass(frozen=True)
class FuzzySettings:
    """Membership functions, scaling and force range of the fuzzy controller.

    Attributes
    ----------
    input_centres : tuple of 7 float
        Centres of the Gaussian input sets NB … PB on ``[−1, 1]`` (both inputs);
        default ``linspace(−1, 1, 7)``, as thesis Figs. 6.5–6.6.
    input_sigma : float
        Common standard deviation of the input sets; default 0.15, so neighbouring sets
        (1/3 apart) cross at membership 0.54 — about one half, the usual choice.
    output_centres : tuple of 7 float
        Centres of the output sets NB … PB on ``[−1, 1]``; default
        ``(−1, −0.6, −0.3, 0, 0.3, 0.6, 1)``: concentrated near zero as thesis Fig. 6.9
        recommends. The thesis text says both seven and nine output sets; we use seven
        because Table 6.1 uses seven labels.
    output_sigma : float
        Standard deviation of the output sets (exact Mamdani only; the smooth surface
        uses only the centres); default 0.12, so neighbours 0.3 apart cross at 0.46.
    force_max : float
        Maximum suspension force demanded [N], the output's scale; default 2000 N —
        what the thesis damper (b_max = 4000 N·s/m) delivers at 0.5 m/s, a large
        damper velocity on ISO 8608 class C at 20 m/s (RMS ≈ 0.3 m/s passive).
    x_scale, v_scale : float
        Body position [m] and velocity [m/s] mapped to ±1: fixed scales in
        ``"fixed"`` mode, the run maxima in ``"thesis"`` mode, unused when adaptive.
        Defaults 0.1 m and 0.4 m/s: just above the peaks of the passive car on ISO 8608
        class C at 20 m/s (0.072 m, 0.37 m/s on seed 0), so the fixed law seldom
        saturates and behaves like the thesis' run-maximum scaling without knowing
        the run.
    seat_force_max : float
        Maximum seat force [N] on the seat model; default 300 N: the seat damper
        (0–1000 N·s/m) delivers that at 0.3 m/s (the seat's RMS relative velocity is
        ≈ 0.2 m/s on the road above).
    seat_x_scale, seat_v_scale : float
        Seat position [m] and velocity [m/s] mapped to ±1; defaults 0.15 m and
        0.6 m/s, just above the passive seat's peaks (0.096 m, 0.50 m/s) on that road.
    scaling : {"fixed", "adaptive", "thesis"}
        Input normalisation (module docstring); default ``"fixed"``.
    forgetting_time : float
        Time constant τ [s] of the adaptive peak envelopes, ``λ = exp(−dt/τ)``;
        default 10 s (ten body periods: the envelope follows the road's roughness,
        not each stroke).
    x_scale_min, v_scale_min : float
        Floors of the adaptive envelopes [m], [m/s] (body and seat), and their initial
        value; default 0.02 m and 0.08 m/s, a fifth of the fixed scales, so a smooth
        road is not amplified to full force.
    universe_points : int
        Samples of the output universe ``[−1, 1]`` for the exact Mamdani centroid;
        default 2001 (step 1e-3).
    """

    input_centres: tuple = _DEFAULT_INPUT_CENTRES
    input_sigma: float = 0.15
    output_centres: tuple = _DEFAULT_OUTPUT_CENTRES
    output_sigma: float = 0.12
    force_max: float = 2_000.0
    x_scale: float = 0.1
    v_scale: float = 0.4
    seat_force_max: float = 300.0
    seat_x_scale: float = 0.15
    seat_v_scale: float = 0.6
    scaling: str = "fixed"
    forgetting_time: float = 10.0
    x_scale_min: float = 0.02
    v_scale_min: float = 0.08
    universe_points: int = 2001

    def __post_init__(self):
        object.__setattr__(self, "input_centres", _centres("input_centres", self.input_centres))
        object.__setattr__(self, "output_centres", _centres("output_centres", self.output_centres))
        for f in fields(self):
            if f.name in ("input_centres", "output_centres", "scaling", "universe_points"):
                continue
            object.__setattr__(self, f.name, check_positive(f.name, getattr(self, f.name)))
        if self.scaling not in SCALING_MODES:
            raise ValueError(f"scaling must be one of {', '.join(SCALING_MODES)}, "
                             f"got {self.scaling!r}.")
        n = check_finite("universe_points", self.universe_points)
        if n != int(n) or n < 101:
            raise ValueError(f"universe_points must be an integer >= 101, got {self.universe_points!r}.")
        object.__setattr__(self, "universe_points", int(n))

    def with_run_maxima(self, result, **changes) -> "FuzzySettings":
        """Settings for ``"thesis"`` scaling with the maxima of a prior run.

        Parameters
        ----------
        result : ocp.sim.result.SimulationResult
            A run of the same vehicle on the same road (any controller); its maxima of
            ``|x_s|``, ``|v_s|`` (and ``|x_p|``, ``|v_p|`` on the seat model) become the
            scales. The thesis takes them from the very run being controlled, which no
            causal controller can do.
        **changes
            Further fields to replace.
        """
        names = [n.split(" ")[0] for n in result.state_names]
        x = np.asarray(result.x, dtype=float)
        peak = {n: float(np.max(np.abs(x[:, i]))) for i, n in enumerate(names)}
        scales = {"x_scale": peak["xs"], "v_scale": peak["vs"]}
        if "xp" in peak:
            scales.update(seat_x_scale=peak["xp"], seat_v_scale=peak["vp"])
        return replace(self, scaling="thesis", **{**scales, **changes})


def rule_matrix(output_centres) -> np.ndarray:
    """``C[i, j]`` = centre of the output set rule (position i, velocity j) fires."""
    c = np.asarray(output_centres, dtype=float)
    return c[np.asarray(RULES) + 3]


def _gauss(s, centres, sigma, exp):
    # Gaussian membership exp(−(s − c)² / (2σ²)), as skfuzzy.gaussmf
    return [exp(-((s - c) ** 2) / (2.0 * sigma ** 2)) for c in centres]


def surface_expression(xn, vn, input_centres, input_sigma, output_centres):
    """The smooth surface as a CasADi expression; every argument may be symbolic.

    ``y = μA(xn)ᵀ C μB(vn) / (Σ μA · Σ μB)``: the product t-norm over the 49 rules and
    the weighted average of the output centres (the denominator is Σ_r μ_A μ_B,
    factorised). ``output_centres`` is a 7-vector (CasADi or numeric).
    """
    mu_x = ca.vertcat(*_gauss(xn, [input_centres[i] for i in range(7)], input_sigma, ca.exp))
    mu_v = ca.vertcat(*_gauss(vn, [input_centres[i] for i in range(7)], input_sigma, ca.exp))
    oc = [output_centres[i] for i in range(7)]
    C = ca.vertcat(*[ca.horzcat(*[oc[RULES[i][j] + 3] for j in range(7)]) for i in range(7)])
    return ca.mtimes([mu_x.T, C, mu_v]) / (ca.sum1(mu_x) * ca.sum1(mu_v))


def smooth_surface(settings: FuzzySettings | None = None) -> ca.Function:
    """The named CasADi function ``fuzzy_surface(xn, vn) -> y`` (all on ``[−1, 1]``).

    With the default settings its deviation from :func:`exact_mamdani` over
    ``[−1, 1]²`` is at most 0.233 and 0.076 RMS (201×201 grid).
    """
    s = settings or FuzzySettings()
    xn, vn = ca.SX.sym("xn"), ca.SX.sym("vn")
    y = surface_expression(xn, vn, s.input_centres, s.input_sigma, s.output_centres)
    f = ca.Function("fuzzy_surface", [xn, vn], [y], ["xn", "vn"], ["y"])
    assert not f.has_free()
    return f


def smooth_surface_numpy(settings: FuzzySettings | None, xn, vn) -> np.ndarray:
    """:func:`smooth_surface` evaluated in numpy, broadcast over arrays ``xn``, ``vn``."""
    s = settings or FuzzySettings()
    xn, vn = np.broadcast_arrays(np.asarray(xn, dtype=float), np.asarray(vn, dtype=float))
    ic = np.asarray(s.input_centres)
    mu_x = np.exp(-((xn[..., None] - ic) ** 2) / (2.0 * s.input_sigma ** 2))
    mu_v = np.exp(-((vn[..., None] - ic) ** 2) / (2.0 * s.input_sigma ** 2))
    num = np.einsum("...i,ij,...j->...", mu_x, rule_matrix(s.output_centres), mu_v)
    return num / (mu_x.sum(-1) * mu_v.sum(-1))


def _output_universe(s: FuzzySettings):
    u = np.linspace(-1.0, 1.0, s.universe_points)
    oc = np.asarray(s.output_centres)
    mf = np.exp(-((u[None, :] - oc[:, None]) ** 2) / (2.0 * s.output_sigma ** 2))  # (7, M)
    return u, mf


def _crossings(u, mf, cut):
    """Points where each sampled output set reaches its cut level, ``(n, 14)``, NaN if none.

    Linear interpolation between samples, as skfuzzy's ``_interp_universe_fast``. The
    sampled sets are unimodal, so each has at most one rising crossing (between the
    last sample below the cut and the first at or above it) and one falling one.
    """
    M = u.size
    pts = np.full((cut.shape[0], 7, 2), np.nan)
    for j in range(7):
        m, c = mf[j], cut[:, j]
        p = int(np.argmax(m))
        first = np.searchsorted(m[:p + 1], c, side="left")  # first sample >= c
        last = M - 1 - np.searchsorted(m[p:][::-1], c, side="left")  # last sample >= c
        found = (c > 0.0) & (first <= p)
        for k, (i, ok) in enumerate(((first - 1, found & (first > 0)),
                                     (last, found & (last < M - 1)))):
            i = np.clip(i, 0, M - 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                x = u[i] + (c - m[i]) * (u[i + 1] - u[i]) / (m[i + 1] - m[i])
            pts[:, j, k] = np.where(ok, x, np.nan)
    return pts.reshape(-1, 14)


def _piece(a, ya, b, yb):
    """Area and first moment ``∫ y μ dy`` of the linear piece (a, ya)–(b, yb)."""
    w = b - a
    area = 0.5 * w * (ya + yb)
    return area, a * area + w * w * (ya / 6.0 + yb / 3.0)


def _mamdani_chunk(s, u, mf, xn, vn):
    ic = np.asarray(s.input_centres)
    mu_x = np.exp(-((xn[:, None] - ic) ** 2) / (2.0 * s.input_sigma ** 2))  # (n, 7)
    mu_v = np.exp(-((vn[:, None] - ic) ** 2) / (2.0 * s.input_sigma ** 2))
    fire = np.minimum(mu_x[:, :, None], mu_v[:, None, :])  # AND = min, (n, 7, 7)
    labels = np.asarray(RULES) + 3
    cut = np.stack([np.max(np.where(labels == j, fire, 0.0), axis=(1, 2))  # max aggregation
                    for j in range(7)], axis=1)
    agg = np.minimum(cut[:, 0:1], mf[0])  # min implication, max aggregation on the samples
    for j in range(1, 7):
        np.maximum(agg, np.minimum(cut[:, j:j + 1], mf[j]), out=agg)
    area, moment = _piece(u[:-1], agg[:, :-1], u[1:], agg[:, 1:])
    area, moment = area.sum(axis=1), moment.sum(axis=1)
    # refine the segments that hold a cut crossing (as skfuzzy's upsampled universe)
    E = np.sort(_crossings(u, mf, cut), axis=1)  # NaN (no crossing) sorts last
    ok = ~np.isnan(E)
    E = np.where(ok, E, u[0])
    K = np.clip(np.searchsorted(u, E, side="right") - 1, 0, u.size - 2)
    slope = (mf[:, K + 1] - mf[:, K]) / (u[K + 1] - u[K])[None]  # (7, n, 14), np.interp
    FE = np.max(np.minimum(slope * (E - u[K])[None] + mf[:, K], cut.T[:, :, None]), axis=0)
    rows = np.arange(E.shape[0])[:, None]
    gl, gr = agg[rows, K], agg[rows, K + 1]
    same_prev = np.zeros_like(ok)
    same_prev[:, 1:] = ok[:, :-1] & (K[:, 1:] == K[:, :-1])
    same_next = np.zeros_like(ok)
    same_next[:, :-1] = ok[:, 1:] & (K[:, 1:] == K[:, :-1])
    prev_e = np.concatenate([E[:, :1], E[:, :-1]], axis=1)
    prev_f = np.concatenate([FE[:, :1], FE[:, :-1]], axis=1)
    a_in, m_in = _piece(np.where(same_prev, prev_e, u[K]), np.where(same_prev, prev_f, gl), E, FE)
    a_out, m_out = _piece(E, FE, u[K + 1], gr)
    a_seg, m_seg = _piece(u[K], gl, u[K + 1], gr)
    last, first = ok & ~same_next, ok & ~same_prev
    area = area + np.sum(np.where(ok, a_in, 0) + np.where(last, a_out, 0)
                         - np.where(first, a_seg, 0), axis=1)
    moment = moment + np.sum(np.where(ok, m_in, 0) + np.where(last, m_out, 0)
                             - np.where(first, m_seg, 0), axis=1)
    # centroid = ∫ y·μ / ∫ μ of the piecewise-linear aggregated set (skfuzzy's centroid)
    return moment / np.fmax(area, np.finfo(float).eps)


def exact_mamdani(settings: FuzzySettings | None, xn, vn, chunk: int = 256) -> np.ndarray:
    """The Mamdani controller's output on ``[−1, 1]`` for normalised inputs (numpy).

    Gaussian input sets, ``min`` for AND, ``min`` implication, ``max`` aggregation and
    the centroid of the aggregated set, taken as the exact integral of its piecewise-
    linear interpolant on the ``universe_points``-sample universe refined at the points
    where each clipped set reaches its cut — scikit-fuzzy's ``skfuzzy.control``
    computation, which this equals to round-off for inputs on the universe's samples
    (input memberships are exact Gaussians here, linearly interpolated samples there).
    Inputs are clipped to ``[−1, 1]`` and broadcast against each other; the result has
    their broadcast shape. About 50 µs per input (numpy, batches of ``chunk``).
    """
    s = settings or FuzzySettings()
    xn, vn = np.broadcast_arrays(np.asarray(xn, dtype=float), np.asarray(vn, dtype=float))
    shape = xn.shape
    xf, vf = np.clip(xn.reshape(-1), -1.0, 1.0), np.clip(vn.reshape(-1), -1.0, 1.0)
    u, mf = _output_universe(s)
    out = np.empty(xf.size)
    for a in range(0, xf.size, chunk):
        out[a:a + chunk] = _mamdani_chunk(s, u, mf, xf[a:a + chunk], vf[a:a + chunk])
    return out.reshape(shape)


def to_skfuzzy(settings: FuzzySettings | None = None):
    """The same rule base as a ``skfuzzy.control.ControlSystem``.

    The universes (``universe_points`` samples of ``[−1, 1]``), Gaussian sets and the 49
    rules are identical, so scikit-fuzzy's Mamdani inference (min, max, centroid) is an
    independent check of :func:`exact_mamdani`. Needs scikit-fuzzy (a test dependency).
    """
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    s = settings or FuzzySettings()
    u = np.linspace(-1.0, 1.0, s.universe_points)
    x, v = ctrl.Antecedent(u, "x"), ctrl.Antecedent(u, "v")
    f = ctrl.Consequent(u, "f", defuzzify_method="centroid")
    for k, name in enumerate(LABELS):
        x[name] = fuzz.gaussmf(u, s.input_centres[k], s.input_sigma)
        v[name] = fuzz.gaussmf(u, s.input_centres[k], s.input_sigma)
        f[name] = fuzz.gaussmf(u, s.output_centres[k], s.output_sigma)
    rules = [ctrl.Rule(x[LABELS[i]] & v[LABELS[j]], f[LABELS[RULES[i][j] + 3]])
             for i in range(7) for j in range(7)]
    return ctrl.ControlSystem(rules)


def surface_grid(settings: FuzzySettings | None = None, n: int = 41, method: str = "smooth"):
    """``(X, V, Y)`` on an ``n×n`` grid of ``[−1, 1]²`` for plotting (thesis Fig. 6.12).

    ``X`` is the normalised position, ``V`` the normalised velocity (``meshgrid``,
    ``indexing="ij"``), ``Y`` the output of the ``"smooth"`` surface or the
    ``"exact"`` Mamdani controller.
    """
    if method not in ("smooth", "exact"):
        raise ValueError(f"method must be 'smooth' or 'exact', got {method!r}.")
    g = np.linspace(-1.0, 1.0, int(n))
    X, V = np.meshgrid(g, g, indexing="ij")
    f = smooth_surface_numpy if method == "smooth" else exact_mamdani
    return X, V, f(settings, X, V)


@dataclass(frozen=True)
class FuzzyController(Controller):
    """Fuzzy logic controller of thesis §6.2 as a compiled smooth surface.

    ``u*_s = force_max · y(xn, vn)`` from the body's position and velocity; on the seat
    model also ``u*_p = seat_force_max · y(xpn, vpn)`` from the seat's.

    Attributes
    ----------
    settings : FuzzySettings
    """

    settings: FuzzySettings = field(default_factory=FuzzySettings)

    name = "fuzzy"

    def __post_init__(self):
        if not isinstance(self.settings, FuzzySettings):
            raise ValueError(f"settings must be a FuzzySettings, got {self.settings!r}.")

    @property
    def label(self) -> str:
        mode = self.settings.scaling
        return "fuzzy" if mode == "fixed" else f"fuzzy ({mode} scaling)"

    def _channels(self, vehicle):
        s = self.settings
        body = ("xs", "vs", s.force_max, s.x_scale, s.v_scale)
        if vehicle.nu == 1:
            return [body]
        if vehicle.nu == 2:
            return [body, ("xp", "vp", s.seat_force_max, s.seat_x_scale, s.seat_v_scale)]
        raise ValueError(f"FuzzyController supports one or two controllable forces "
                         f"(quarter car, seat model); {vehicle.name} has {vehicle.nu}.")

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        """The law for ``vehicle`` at sample time ``dt`` [s]; ``actuators`` are not used
        (the demand is clipped into the dissipative domain by the simulator)."""
        s = self.settings
        dt = check_positive("dt", dt)
        channels = self._channels(vehicle)
        adaptive = s.scaling == "adaptive"
        x, w = ca.SX.sym("x", vehicle.nx), ca.SX.sym("w", 1)
        c = ca.SX.sym("c", 2 * len(channels) if adaptive else 0)
        lam = math.exp(-dt / s.forgetting_time)
        floors = (s.x_scale_min, s.v_scale_min)
        forces, c_next = [], []
        for k, (pos, vel, f_max, x_scale, v_scale) in enumerate(channels):
            signals = (x[vehicle.state_index(pos)], x[vehicle.state_index(vel)])
            normalised = []
            for m, (sig, scale) in enumerate(zip(signals, (x_scale, v_scale))):
                if adaptive:
                    # running peak envelope m_k = max(|s_k|, λ m_{k−1}, m_min)
                    env = ca.fmax(ca.fmax(ca.fabs(sig), lam * c[2 * k + m]), floors[m])
                    c_next.append(env)
                    normalised.append(sig / env)
                else:  # fixed / thesis: divide by the scale, saturate to [−1, 1]
                    normalised.append(ca.fmin(ca.fmax(sig / scale, -1.0), 1.0))
            y = surface_expression(*normalised, s.input_centres, s.input_sigma, s.output_centres)
            forces.append(f_max * y)
        f = ca.Function("fuzzy_law", [x, w, c], [ca.vertcat(*forces), ca.vertcat(*c_next)],
                        ["x", "w", "c"], ["u_demand", "c_next"])
        c0 = np.tile(floors, len(channels)) if adaptive else np.zeros(0)
        return ControlLaw(f, c0)

    def surface_grid(self, n: int = 41, method: str = "smooth"):
        """``(X, V, Y)`` of the output surface for plotting; see :func:`surface_grid`."""
        return surface_grid(self.settings, n, method)
