"""Ride-comfort and road-holding metrics of a run, accumulated sample by
sample.

All are computed over the whole run from samples every ``dt`` seconds, in SI units:

* ``rms_<acc>`` / ``peak_<acc>`` — body (and seat) acceleration [m/s²];
* ``rms_weighted_acc`` — ISO 2631-1 Wk-weighted RMS of the comfort acceleration
  (the seat's on a seat model, the comfort point's on a half or full car, else the
  body's) [m/s²];
* on a half or full car: ``rms_/peak_pitch_acc``, ``rms_/peak_roll_acc`` [rad/s²] and
  their ISO 2631-1 We-weighted RMS ``rms_weighted_pitch_acc``, ``rms_weighted_roll_acc``
  (the rotational weighting; ISO multiplies them by 0.4 and 0.63 m/rad for comfort);
  ``rms_/peak_comfort_acc`` at the comfort point; per corner ``rms_tire_deflection_front``
  …, and the corners' aggregate ``rms_tire_deflection`` (RMS over corners and time) and
  ``peak_tire_deflection`` (largest), the same for travel and tyre load;
* ``vdv`` — vibration dose value ``(∫ a_w⁴ dt)^¼`` of the same signal [m/s^1.75]
  (trapezoid rule);
* ``rms_tire_deflection``, ``rms_suspension_travel`` (and peaks) [m];
* ``rms_dynamic_tire_load_ratio`` — RMS dynamic tyre load / static tyre load [–];
* ``rms_<force>`` — applied controllable force [N];
* ``damper_energy`` — energy dissipated by the suspension damper(s), passive part
  included: ``Σ_i ∫ (b_i v_i² − u_i v_i) dt`` [J] (rectangle rule).

They are defined once, as a **streaming accumulator** (:func:`metric_accumulator`): a
CasADi step ``m_next = step(m, y_k, u_k)`` that keeps sums of squares and fourth powers,
peaks, the sample count and the Wk filter's state. The compiled closed loop runs it inside
its sample (:mod:`ocp.sim.assembly`), so a run's metrics cost no pass over its arrays and a
batch needs no time series at all; :func:`compute_metrics` runs the same accumulator over
recorded arrays (the bound's trajectory, a stepped run). Sums are accumulated in blocks of
:data:`BLOCK` samples added to a running total (error ~√N·ε instead of N·ε). The Wk filter
is the exact first-order-hold response of :meth:`models.comfort.WeightingFilter.discretize`
from rest.

:func:`ride_cost_of` is the quadratic ride cost of :class:`controllers.ride_cost.RideCost`
summed over a run: the objective of the output LQR, the MPC and the clairvoyant bound,
so that any run can be compared with them.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
from scipy.linalg import cdf2rdf

from controllers.ride_cost import RideCost
from models.comfort import we_filter, wk_filter
from ocp.codegen.kernel import build_loop

__all__ = ["BLOCK", "MetricAccumulator", "metric_accumulator", "compute_metrics",
           "ride_cost_of"]

#: samples per block of the accumulated sums
BLOCK = 1024


@dataclass(frozen=True, eq=False)
class MetricAccumulator:
    """The metrics of a vehicle's runs at one sample time, as a streaming accumulator.

    Attributes
    ----------
    names : tuple of str
        The metrics, in the order :meth:`finish` returns them.
    state0 : ndarray
        The accumulator before the first sample.
    step : casadi.Function
        ``metric_step(m, y, u) -> m_next`` for the outputs ``y`` (ordered as
        ``vehicle.output_names``) and applied forces ``u`` of one sample.
    dt : float
        Sample time [s].
    """

    names: tuple
    state0: np.ndarray
    step: ca.Function
    dt: float
    _layout: tuple  # (name, kind, slot, members): kind rms, peak, wrms, vdv, energy

    @property
    def size(self) -> int:
        return self.state0.size

    def finish(self, m) -> dict:
        """The metrics from the accumulator ``m`` after a run."""
        m = np.asarray(m, dtype=float).reshape(-1)
        n = m[0]
        out = {}
        for name, kind, slot, members in self._layout:
            if kind == "peak":
                out[name] = float(m[slot])
                continue
            total = m[slot] + m[slot + 1]
            if kind in ("rms", "wrms"):
                out[name] = float(np.sqrt(total / (n * members)))
            elif kind == "vdv":  # ∫ a_w⁴ dt by the trapezoid rule: ends at half weight
                ends = 0.5 * (m[slot + 2] + m[slot + 3]) if n > 1 else total
                out[name] = float((self.dt * (total - ends)) ** 0.25)
            else:  # energy
                out[name] = float(total * self.dt)
        return out


class _Slots:
    """The accumulator's entries (scalar symbols, with their start values) and updates."""

    def __init__(self):
        self.sym, self.init, self.update = [], [], {}
        self.count, left = self.take(2)  # samples so far; samples left in the open block
        self.init[1] = float(BLOCK)
        # 1.0 or 0.0; selections are blends x·f + y·(1 − f), exact for finite x, y (CasADi's
        # if_else costs two conditionals and a negation per entry)
        self.first = self.count == 0
        self.flush = left == 1  # this sample closes a block
        self.keep, self.later = 1.0 - self.flush, 1.0 - self.first  # computed once a sample
        self.update[0] = self.count + 1.0
        self.update[1] = left - 1.0 + self.flush * float(BLOCK)

    def take(self, k: int) -> list:
        new = [ca.SX.sym(f"m{len(self.sym) + i}") for i in range(k)]
        self.sym += new
        self.init += [0.0] * k
        return new

    def add_sum(self, x) -> int:
        """A blocked sum of ``x``: two entries, the total and the open block."""
        total, block = self.take(2)
        grown = block + x
        i = len(self.sym) - 2
        self.update[i] = total + self.flush * grown
        self.update[i + 1] = self.keep * grown
        return i

    def add_peak(self, x) -> int:
        (peak,) = self.take(1)
        i = len(self.sym) - 1
        self.update[i] = ca.fmax(peak, ca.fabs(x))
        return i

    def function(self, y, u) -> ca.Function:
        m = ca.vertcat(*self.sym)
        m_next = ca.vertcat(*[self.update[i] for i in range(len(self.sym))])
        f = ca.Function("metric_step", [m, y, u], [m_next], ["m", "y", "u"], ["m_next"])
        assert not f.has_free()
        return f


def _weighted(slots: _Slots, a, dt: float, weighting):
    """The ISO 2631-1 weighted acceleration of this sample and the filter's update:
    ``x̃_{k+1} = Ad x̃_k + Bd a_k``, ``a_w = Cd x̃_k + Dd a_k``, from rest
    (``x̃_0 = −Γ2 a_0``, :meth:`~models.comfort.WeightingFilter.rest_state`), in the real
    modal coordinates ``x̃ = V z`` of ``Ad`` (2×2 blocks: a quarter of the dense products)."""
    ad, bd, cd, dd = weighting.discretize(dt)
    lam, vec = np.linalg.eig(ad)
    blocks, V = cdf2rdf(lam, vec)
    Vi = np.linalg.inv(V)
    nf = ad.shape[0]
    state = slots.take(nf)
    start = len(slots.sym) - nf
    rest = ca.DM(Vi @ weighting.rest_state(1.0, dt)) * a
    z = slots.first * rest + slots.later * ca.vertcat(*state)
    update = ca.mtimes(ca.sparsify(ca.DM(blocks)), z) + ca.DM(Vi @ bd[:, 0]) * a
    for i, e in enumerate(ca.vertsplit(update)):
        slots.update[start + i] = e
    return ca.mtimes(ca.DM(cd @ V), z)[0] + float(dd[0, 0]) * a


def _family(vehicle, sig: dict, base: str) -> list:
    """``(suffix, signal)`` of an output family: ``base`` itself, or one per corner
    (``base_front``, ``base_rear``…) on a vehicle with corners."""
    if base in sig:
        return [("", sig[base])]
    return [(f"_{c}", sig[f"{base}_{c}"]) for c in vehicle.corner_names if f"{base}_{c}" in sig]


def _rms_and_peak(slots: _Slots, name: str, members: list) -> list:
    """RMS and peak of each member; over several members (corners) also their aggregate:
    the RMS over corners and time, and the largest peak."""
    layout = []
    for suffix, x in members:
        layout += [(f"rms_{name}{suffix}", "rms", slots.add_sum(x ** 2), 1),
                   (f"peak_{name}{suffix}", "peak", slots.add_peak(x), 1)]
    if len(members) > 1:
        squares, peak = 0.0, 0.0
        for _, x in members:
            squares, peak = squares + x ** 2, ca.fmax(peak, ca.fabs(x))
        layout += [(f"rms_{name}", "rms", slots.add_sum(squares), len(members)),
                   (f"peak_{name}", "peak", slots.add_peak(peak), 1)]
    return layout


@lru_cache(maxsize=32)
def metric_accumulator(vehicle, dt: float) -> MetricAccumulator:
    """The streaming metrics of ``vehicle``'s runs sampled every ``dt`` [s]."""
    names = list(vehicle.output_names)
    y, u = ca.SX.sym("y", len(names)), ca.SX.sym("u", vehicle.nu)
    sig = {name: y[i] for i, name in enumerate(names)}
    slots, layout = _Slots(), []
    for acc in ("seat_acc", "body_acc", "comfort_acc", "pitch_acc", "roll_acc"):
        if acc in sig:
            layout += _rms_and_peak(slots, acc, [("", sig[acc])])
    a_w = _weighted(slots, sig[vehicle.comfort_output], dt, wk_filter())
    layout.append(("rms_weighted_acc", "wrms", slots.add_sum(a_w ** 2), 1))
    power4 = a_w ** 4
    vdv = slots.add_sum(power4)
    first_end, last_end = slots.take(2)  # a_w⁴ of the first and of the latest sample
    slots.update[vdv + 2] = slots.first * power4 + slots.later * first_end
    slots.update[vdv + 3] = power4
    layout.append(("vdv", "vdv", vdv, 1))
    for rot in ("pitch_acc", "roll_acc"):  # rotational: We (rad/s²)
        if rot in sig:
            r_w = _weighted(slots, sig[rot], dt, we_filter())
            layout.append((f"rms_weighted_{rot}", "wrms", slots.add_sum(r_w ** 2), 1))
    for name in ("tire_deflection", "suspension_travel", "seat_travel"):
        layout += _rms_and_peak(slots, name, _family(vehicle, sig, name))
    loads = [(suffix, x / static) for (suffix, x), static in
             zip(_family(vehicle, sig, "tire_load"), vehicle.static_tire_loads)]
    layout += _rms_and_peak(slots, "dynamic_tire_load_ratio", loads)
    velocities = [v for _, v in _family(vehicle, sig, "damper_velocity")] + (
        [sig["seat_velocity"]] if "seat_velocity" in sig else [])
    power = 0.0
    for i, (name, b, v) in enumerate(zip(vehicle.force_names, vehicle.passive_damping,
                                         velocities)):
        layout.append((f"rms_{name}", "rms", slots.add_sum(u[i] ** 2), 1))
        power = power + b * v * v - u[i] * v
    layout.append(("damper_energy", "energy", slots.add_sum(power), 1))
    return MetricAccumulator(names=tuple(n for n, *_ in layout),
                             state0=np.array(slots.init, dtype=float),
                             step=slots.function(y, u), dt=dt, _layout=tuple(layout))


def compute_metrics(vehicle, outputs: dict, u: np.ndarray, dt: float, *, backend: str = "auto",
                    cache_dir=None) -> dict:
    """The metrics of a recorded run: :func:`metric_accumulator` over its arrays.

    Parameters
    ----------
    vehicle : models.vehicles.Vehicle
        The simulated vehicle (names its comfort output, static load, passive damping).
    outputs : dict of str -> ndarray
        The vehicle's named outputs sampled every ``dt``.
    u : ndarray, shape (N, nu)
        Applied controllable forces [N].
    dt : float
        Sample time [s].
    backend, cache_dir
        Of the compiled accumulator loop (:func:`ocp.codegen.kernel.build_loop`).
    """
    acc = metric_accumulator(vehicle, dt)
    u = np.asarray(u, dtype=float).reshape(-1, vehicle.nu)
    table = np.column_stack([np.asarray(outputs[k], dtype=float) for k in vehicle.output_names]
                            + [u])
    loop = _array_loop(acc, backend, cache_dir)
    _, m = loop.run(acc.state0, table, outputs=False)
    return acc.finish(m)


def _array_loop(acc: MetricAccumulator, backend: str, cache_dir):
    """The accumulator as a loop step over rows ``[y_k, u_k]`` of a table, compiled once."""
    key = (acc, backend, str(cache_dir))
    if key not in _ARRAY_LOOPS:
        ny = acc.step.size1_in(1)
        m, q = ca.SX.sym("m", acc.size), ca.SX.sym("q", ny + acc.step.size1_in(2))
        step = ca.Function("metrics_over_arrays", [m, q],
                           [acc.step(m, q[:ny], q[ny:]), ca.DM(0, 1)], ["s", "q"], ["s_next", "r"])
        _ARRAY_LOOPS[key] = build_loop(step, "metrics_over_arrays", q.size1(), backend=backend,
                                       cache_dir=cache_dir).loop
    return _ARRAY_LOOPS[key]


_ARRAY_LOOPS: dict = {}


def ride_cost_of(result, cost: RideCost | None, vehicle) -> float:
    """``Σ_k ℓ(z_k, u_k)·dt`` of a run (a :class:`~ocp.sim.result.SimulationResult`).

    ``ℓ = w_acc·a² + w_tire·(x_u − x_r)² + w_travel·(x_s − x_u)² + w_force·|u|²`` with
    ``a`` the vehicle's comfort acceleration (the rows of :meth:`RideCost.rows`: per corner
    and with pitch and roll on a half or full car), from the run's outputs and forces.
    """
    cost = cost if cost is not None else RideCost()
    if not isinstance(cost, RideCost):
        raise ValueError(f"cost must be a RideCost, got {cost!r}")
    name = result.info.get("vehicle")
    if (name is not None and name != vehicle.name) or result.u.shape[1] != vehicle.nu:
        raise ValueError(f"the result is of {name or 'another vehicle'}, not {vehicle.name}")
    o = result.outputs
    (first, w_first), *rest = cost.rows(vehicle)  # the comfort acceleration, tyres, travels
    stage = w_first * o[first] ** 2
    for name, weight in rest:
        stage = stage + weight * o[name] ** 2
    stage = stage + cost.w_force * np.sum(result.u ** 2, axis=1)
    return float(np.sum(stage) * result.info["dt"])
