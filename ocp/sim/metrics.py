"""Ride-comfort and road-holding metrics of a simulated run (DESIGN.md §6).

All are computed over the whole run from samples every ``dt`` seconds, in SI units:

* ``rms_<acc>`` / ``peak_<acc>`` — body (and seat) acceleration [m/s²];
* ``rms_weighted_acc`` — ISO 2631-1 Wk-weighted RMS of the comfort acceleration
  (the seat's on a seat model, else the body's) [m/s²];
* ``vdv`` — vibration dose value ``(∫ a_w⁴ dt)^¼`` of the same signal [m/s^1.75];
* ``rms_tire_deflection``, ``rms_suspension_travel`` (and peaks) [m];
* ``rms_dynamic_tire_load_ratio`` — RMS dynamic tyre load / static tyre load [–];
* ``rms_<force>`` — applied controllable force [N];
* ``damper_energy`` — energy dissipated by the suspension damper(s), passive part
  included: ``Σ_i ∫ (b_i v_i² − u_i v_i) dt`` [J] (rectangle rule).

:func:`ride_cost_of` is the quadratic ride cost of :class:`controllers.ride_cost.RideCost`
summed over a run: the objective of the output LQR, the MPC and the clairvoyant bound,
so that any run can be compared with them.
"""
from __future__ import annotations

import numpy as np

from controllers.ride_cost import RideCost
from models.comfort import rms, vdv, wk_filter

__all__ = ["compute_metrics", "ride_cost_of"]


def _peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x)))


def compute_metrics(vehicle, outputs: dict, u: np.ndarray, dt: float) -> dict:
    """Metrics of one run.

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
    """
    m = {}
    for acc in ("seat_acc", "body_acc"):
        if acc in outputs:
            m[f"rms_{acc}"] = rms(outputs[acc])
            m[f"peak_{acc}"] = _peak(outputs[acc])
    a = outputs[vehicle.comfort_output]
    a_w = wk_filter().apply(a, dt)
    m["rms_weighted_acc"] = rms(a_w)
    m["vdv"] = vdv(a_w, dt)
    for name in ("tire_deflection", "suspension_travel", "seat_travel"):
        if name in outputs:
            m[f"rms_{name}"] = rms(outputs[name])
            m[f"peak_{name}"] = _peak(outputs[name])
    load = outputs["tire_load"] / vehicle.static_tire_load
    m["rms_dynamic_tire_load_ratio"] = rms(load)
    m["peak_dynamic_tire_load_ratio"] = _peak(load)
    velocities = [outputs["damper_velocity"]] + (
        [outputs["seat_velocity"]] if "seat_velocity" in outputs else [])
    energy = 0.0
    for i, (name, b, v) in enumerate(zip(vehicle.force_names, vehicle.passive_damping,
                                         velocities)):
        m[f"rms_{name}"] = rms(u[:, i])
        energy += float(np.sum(b * v * v - u[:, i] * v) * dt)
    m["damper_energy"] = energy
    return m


def ride_cost_of(result, cost: RideCost | None, vehicle) -> float:
    """``Σ_k ℓ(z_k, u_k)·dt`` of a run (a :class:`~ocp.sim.result.SimulationResult`).

    ``ℓ = w_acc·a² + w_tire·(x_u − x_r)² + w_travel·(x_s − x_u)² + w_force·|u|²`` with
    ``a`` the vehicle's comfort acceleration, from the run's outputs and applied forces.
    """
    cost = cost if cost is not None else RideCost()
    if not isinstance(cost, RideCost):
        raise ValueError(f"cost must be a RideCost, got {cost!r}")
    name = result.info.get("vehicle")
    if (name is not None and name != vehicle.name) or result.u.shape[1] != vehicle.nu:
        raise ValueError(f"the result is of {name or 'another vehicle'}, not {vehicle.name}")
    o = result.outputs
    stage = (cost.w_acc * o[vehicle.comfort_output] ** 2
             + cost.w_tire * o["tire_deflection"] ** 2
             + cost.w_travel * o["suspension_travel"] ** 2
             + cost.w_force * np.sum(result.u ** 2, axis=1))
    return float(np.sum(stage) * result.info["dt"])
