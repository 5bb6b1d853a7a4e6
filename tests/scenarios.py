"""Scenario builders shared by the suite: roads, and a reference closed loop in plain numpy.

:func:`numpy_closed_loop` is an independent path to what :func:`ocp.simulate` computes
for a linear car with ideal actuators: the exact discretisation stepped in a numpy loop,
the demand clipped into the dissipative domain by its definition, the
outputs from the linear output map. It shares only the discretisation (itself checked
against scipy's ``solve_ivp``) with the compiled loop.
"""
from __future__ import annotations

import numpy as np

from models.roads import BumpRoad, ISO8608Road, SineRoad, StepRoad

#: the thesis' four roads with our documented choices (ocp.studies.thesis.ROADS)
THESIS_ROADS = {"step": StepRoad(), "bump": BumpRoad(), "sine": SineRoad(),
                "iso_c": ISO8608Road("C", speed=20.0, seed=0)}


def iso_c(seed: int = 0) -> ISO8608Road:
    """ISO 8608 class C at 20 m/s, harmonic, seeded: the default scenario."""
    return ISO8608Road("C", speed=20.0, seed=seed)


def dissipative_clip(u_demand: np.ndarray, v: np.ndarray, b_min, b_max) -> np.ndarray:
    """``u = −clip(−u*/v, b_min, b_max)·v`` per damper; 0 where ``v = 0``."""
    safe = np.where(v == 0.0, 1.0, v)
    return np.where(v == 0.0, 0.0, -np.clip(-u_demand / safe, b_min, b_max) * v)


def numpy_closed_loop(vehicle, actuators, demand, road, duration: float, dt: float) -> dict:
    """The closed loop ``u*_k = demand(x_k, w_k)`` of a linear car stepped in numpy.

    Returns ``x`` (N, nx), ``u`` (N, nu) and the named outputs at the samples, the run
    starting at the static equilibrium on the road's height, as ``simulate`` does.
    """
    n = int(round(duration / dt))
    w = road.sample(np.arange(n + 1) * dt)
    lin = vehicle.linear
    phi, bd, l0, l1 = lin.discretize(dt)
    cv = vehicle.damper_velocity_matrix()
    b_min = np.array([a.b_min for a in actuators])
    b_max = np.array([a.b_max for a in actuators])
    x = np.linalg.solve(lin.A, -lin.L[:, 0] * w[0])
    xs, us = np.empty((n, vehicle.nx)), np.empty((n, vehicle.nu))
    for k in range(n):
        u = dissipative_clip(np.asarray(demand(x, w[k]), dtype=float), cv @ x, b_min, b_max)
        xs[k], us[k] = x, u
        x = phi @ x + bd @ u + l0[:, 0] * w[k] + l1[:, 0] * w[k + 1]
    y = xs @ lin.C.T + us @ lin.D.T + w[:-1, None] * lin.E[:, 0]
    out = {name: y[:, i] for i, name in enumerate(vehicle.output_names)}
    return {"x": xs, "u": us, **out}


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def reference_metrics(vehicle, outputs: dict, u: np.ndarray, dt: float) -> dict:
    """The metrics of a recorded run (ocp.sim.metrics), each written out in numpy over the whole
    arrays: the independent check of the streaming accumulator of ``ocp.sim.metrics``
    (the Wk filter here is ``WeightingFilter.apply``: modal ``lfilter`` recursions)."""
    from models.comfort import vdv, wk_filter

    def peak(x):
        return float(np.max(np.abs(x)))

    m = {}
    for acc in ("seat_acc", "body_acc"):
        if acc in outputs:
            m[f"rms_{acc}"], m[f"peak_{acc}"] = rms(outputs[acc]), peak(outputs[acc])
    a_w = wk_filter().apply(outputs[vehicle.comfort_output], dt)
    m["rms_weighted_acc"], m["vdv"] = rms(a_w), vdv(a_w, dt)
    for name in ("tire_deflection", "suspension_travel", "seat_travel"):
        if name in outputs:
            m[f"rms_{name}"], m[f"peak_{name}"] = rms(outputs[name]), peak(outputs[name])
    load = outputs["tire_load"] / vehicle.static_tire_load
    m["rms_dynamic_tire_load_ratio"] = rms(load)
    m["peak_dynamic_tire_load_ratio"] = peak(load)
    velocities = [outputs["damper_velocity"]] + (
        [outputs["seat_velocity"]] if "seat_velocity" in outputs else [])
    energy = 0.0
    for i, (name, b, v) in enumerate(zip(vehicle.force_names, vehicle.passive_damping,
                                         velocities)):
        m[f"rms_{name}"] = rms(u[:, i])
        energy += float(np.sum(b * v * v - u[:, i] * v) * dt)
    m["damper_energy"] = energy
    return m
