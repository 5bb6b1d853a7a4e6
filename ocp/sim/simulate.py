"""Closed-loop simulation: the user's entry point.

Two modes give the same trajectories for the same law:

* ``horizon`` — the whole run is one compiled CasADi function (``mapaccum`` of the
  closed-loop step), evaluated in one call;
* ``stepping`` — the compiled one-sample plant (actuators + integrator) is driven from
  Python, so a controller that is not a CasADi expression (a
  :class:`~controllers.base.NumericController` such as an OSQP MPC) can be in the loop.
"""
from __future__ import annotations

import time

import numpy as np
from tqdm import tqdm

from controllers.base import Controller, NumericController
from controllers.passive import Passive
from models._validation import check_positive
from models.roads import ISO8608Road
from models.vehicles import QuarterCar
from ocp.sim.assembly import (actuator_state0, closed_loop_step, has_continuous, horizon_function,
                             plant_function)
from ocp.codegen import build, build_cached, generated_source
from ocp.integrators import get_integrator
from ocp.sim.result import SimulationResult
from ocp.sim.stability import check_step_size

__all__ = ["simulate", "SimulationError", "MR_SUBSTEP"]

#: default largest integrator step [s] inside a sample when an MR damper is in the loop
#: (quarter car + Spencer, ISO C, Rodas4: 3e-6 relative RMS error in body acceleration
#: against scipy's Radau at rtol 1e-11; tests/test_mr_car.py)
MR_SUBSTEP = 1e-4


class SimulationError(RuntimeError):
    """A run produced non-finite values (it is reported, never returned as NaN)."""


def _time_grid(duration: float, dt: float) -> int:
    duration = check_positive("duration", duration)
    dt = check_positive("dt", dt)
    n = int(round(duration / dt))
    if n < 2:
        raise ValueError(f"dt = {dt:g} s must be smaller than half the duration {duration:g} s")
    return n


def _check_road_resolution(road, dt: float) -> None:
    f_max = road.max_frequency()
    if f_max is not None and 0.5 / dt < f_max:
        raise ValueError(f"dt = {dt:g} s cannot represent the road ({road.describe()}): it "
                         f"contains {f_max:.3g} Hz, above the Nyquist frequency "
                         f"{0.5 / dt:.3g} Hz; use dt < {0.5 / f_max:.3g} s")


def _choose_integration(vehicle, actuators, integrator, substeps, dt):
    """The integrator (default: zoh for a linear car, rk4 for a nonlinear one, rodas4 with
    an MR damper) and the substeps per sample."""
    coupled = has_continuous(actuators)
    default = "rodas4" if coupled else ("zoh" if vehicle.is_linear else "rk4")
    scheme = get_integrator(integrator or default)
    if coupled:
        if scheme.name == "zoh":
            raise ValueError("zoh integrates a held force exactly; with an MR damper the "
                             "force follows the damper's states: use rodas4 (the default)")
        if substeps is None:
            substeps = max(1, int(np.ceil(dt / MR_SUBSTEP - 1e-9)))
    elif substeps is not None:
        raise ValueError("substeps apply to a car with an MR damper (a held force is "
                         "integrated over the whole sample)")
    else:
        substeps = 1
        reason = scheme.supports(vehicle)
        if reason:
            raise ValueError(reason)
    if (isinstance(substeps, bool) or not isinstance(substeps, (int, float, np.integer))
            or not np.isfinite(substeps) or int(substeps) != substeps or substeps < 1):
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    return scheme, int(substeps)


def _check_command_input(actuators, controller) -> None:
    passive = isinstance(controller, Passive) and controller.damping == 0.0
    for act in actuators:
        if act.continuous and not act.controllable and not passive:
            raise ValueError(
                f"the {act.damper.name} damper model has no voltage input (its parameters "
                f"are fitted at one current), so it runs passive: a {controller.label} "
                f"controller cannot act on it; use the passive controller or the spencer "
                f"damper")


def simulate(road=None, vehicle=None, controller=None, *, duration: float = 10.0,
             dt: float = 1e-3, integrator: str | None = None, actuators=None,
             substeps: int | None = None, mode: str | None = None, backend: str = "auto",
             cache_dir=None, compiler: str | None = None, x0=None, progress: bool = False) -> SimulationResult:
    """Simulate a vehicle with a controller over a road.

    Parameters
    ----------
    road : models.roads.Road, optional
        Default: ISO 8608 class C at 20 m/s (harmonic, seed 0).
    vehicle : models.vehicles.Vehicle, optional
        Default: the thesis quarter car.
    controller : Controller or NumericController, optional
        Default: :class:`~controllers.passive.Passive`.
    duration, dt : float
        Run length and sample time [s]; the run has ``round(duration / dt)`` samples
        (``info["duration"]`` is the length simulated).
    integrator : str, optional
        ``"zoh"`` (exact, linear plants with held forces; the default for them),
        ``"rk4"`` (the default for a nonlinear car), ``"rodas4"`` (L-stable Rosenbrock;
        the default with an MR damper, whose internal states are stiff), ``"radau"``,
        or any registered one.
    actuators : tuple, optional
        One per controllable force: :class:`~models.actuators.ideal.SemiActiveActuator` (ideal)
        or :class:`~models.actuators.mr.MRDamperActuator`; default
        ``vehicle.default_actuators()``.
    substeps : int, optional
        Integrator steps per sample with an MR damper (default: steps of at most
        :data:`MR_SUBSTEP`); not used otherwise.
    mode : {"horizon", "stepping"}, optional
        Default ``"horizon"`` for a :class:`Controller`, ``"stepping"`` for a
        :class:`NumericController` (which supports only that).
    backend, cache_dir, compiler
        Passed to :func:`ocp.codegen.build`.
    x0 : array_like, optional
        Initial state; default the static equilibrium on the road's height at t = 0
        (an ISO road does not start at zero), so the run starts without a transient.
    progress : bool
        Show a progress bar in stepping mode.

    Raises
    ------
    ValueError
        Bad input, including a ``dt`` the integrator cannot handle.
    SimulationError
        The run produced non-finite values.
    """
    road = road if road is not None else ISO8608Road()
    vehicle = vehicle if vehicle is not None else QuarterCar()
    controller = controller if controller is not None else Passive()
    actuators = tuple(actuators) if actuators is not None else vehicle.default_actuators()
    if len(actuators) != vehicle.nu:
        raise ValueError(f"{vehicle.name} has {vehicle.nu} controllable force(s), "
                         f"got {len(actuators)} actuator(s)")
    n = _time_grid(duration, dt)
    _check_road_resolution(road, dt)
    scheme, substeps = _choose_integration(vehicle, actuators, integrator, substeps, dt)
    check_step_size(scheme, vehicle, actuators, dt, substeps)
    _check_command_input(actuators, controller)
    if isinstance(controller, NumericController):
        mode = mode or "stepping"
        if mode != "stepping":
            raise ValueError(f"{controller.label} is numeric: it runs in stepping mode only")
    elif isinstance(controller, Controller):
        mode = mode or "horizon"
    else:
        raise TypeError(f"controller must be a Controller or NumericController, got {controller!r}")
    if mode not in ("horizon", "stepping"):
        raise ValueError(f"mode must be 'horizon' or 'stepping', got {mode!r}")
    t_full = np.arange(n + 1) * dt
    w = road.samples(dt, n)
    x0 = vehicle.equilibrium(w[0]) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if x0.shape != (vehicle.nx,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be {vehicle.nx} finite numbers")
    run = _run_horizon if mode == "horizon" else _run_stepping
    x, y, u, ud, cmd, fallbacks, b, run_seconds = run(
        vehicle, actuators, controller, scheme, substeps, dt, n, w, x0,
        dict(backend=backend, cache_dir=cache_dir, compiler=compiler), progress)

    bad = ~np.all(np.isfinite(np.column_stack([x, y, u])), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise SimulationError(f"the simulation produced non-finite values from t = {k * dt:g} s "
                              f"({controller.label}, {road.describe()}, dt = {dt:g} s)")
    info = {
        "vehicle": vehicle.name, "controller": controller.label, "road": road.describe(),
        "duration": n * dt, "dt": dt, "integrator": scheme.name, "substeps": substeps,
        "actuators": ", ".join(getattr(a, "label", "ideal") for a in actuators), "mode": mode,
        "backend": b.backend, "cache_hit": b.cache_hit, "build_seconds": b.seconds,
        "run_seconds": run_seconds, "fallbacks": fallbacks,
    }
    if b.note and b.backend == "vm":
        info["backend_note"] = b.note
    if isinstance(controller, NumericController):
        info.update(controller.run_info())
    return SimulationResult.of_run(vehicle, actuators, t=t_full[:-1], x=x, road=w[:-1].copy(),
                                   y=y, u=u, u_demand=ud, commands=cmd, dt=dt, info=info)


def _run_horizon(vehicle, actuators, controller, scheme, substeps, dt, n, w, x0, build_opts,
                 progress):
    law = controller.law(vehicle, dt, actuators)
    step = closed_loop_step(vehicle, actuators, law, scheme, dt, substeps)
    key = generated_source(step) + f"\nhorizon_function(step, {n})".encode()
    b = build_cached("closed_loop", key, lambda: horizon_function(step, n), **build_opts)
    start = time.perf_counter()
    a0 = actuator_state0(actuators, dt)
    X, _, _, Y, U, UD, CMD = (np.array(m, dtype=float) for m in
                              b.function(x0, law.c0, a0, w[:-1][None, :], w[1:][None, :]))
    run_seconds = time.perf_counter() - start
    x = np.vstack([x0[None, :], X[:, :-1].T])
    return x, Y.T, U.T, UD.T, CMD.T, 0, b, run_seconds


def _run_stepping(vehicle, actuators, controller, scheme, substeps, dt, n, w, x0, build_opts,
                  progress):
    b = build(plant_function(vehicle, actuators, scheme, dt, substeps), **build_opts)
    plant = b.function
    if isinstance(controller, NumericController):
        controller.start(vehicle, dt, actuators, w)
        demand = controller.step
    else:
        law = controller.law(vehicle, dt, actuators)
        law_fn = build(law.function, **build_opts).function
        state = [law.c0]

        def demand(k, xk, wk):
            ud, state[0] = law_fn(xk, wk, state[0])
            return np.array(ud, dtype=float).reshape(-1)

    x = np.empty((n, vehicle.nx))
    y = np.empty((n, len(vehicle.output_names)))
    u = np.empty((n, vehicle.nu))
    ud = np.empty((n, vehicle.nu))
    cmd = np.empty((n, vehicle.nu))
    xk, ak = x0, actuator_state0(actuators, dt)
    start = time.perf_counter()
    for k in tqdm(range(n), disable=None if progress else True, desc=controller.label, unit="step",
                  leave=False):
        x[k] = xk
        ud[k] = demand(k, xk, w[k])
        xn, ak, yk, uk, ck = plant(xk, ak, ud[k], w[k], w[k + 1])
        y[k], u[k] = np.asarray(yk).reshape(-1), np.asarray(uk).reshape(-1)
        cmd[k] = np.asarray(ck).reshape(-1)
        xk = np.asarray(xn).reshape(-1)
    run_seconds = time.perf_counter() - start
    fallbacks = controller.fallback_count() if isinstance(controller, NumericController) else 0
    return x, y, u, ud, cmd, fallbacks, b, run_seconds
