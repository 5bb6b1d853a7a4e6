"""Closed-loop simulation: the user's entry point.

Two modes give the same trajectories for the same law:

* ``horizon`` — the whole run in one call of the compiled loop (:mod:`ocp.sim.engine`:
  the closed-loop sample, metrics included, in a generated C loop), which writes the
  record straight into one numpy array;
* ``stepping`` — the compiled one-sample plant (actuators + integrator) is driven from
  Python, so a controller that is not a CasADi expression (a
  :class:`~controllers.base.NumericController` such as an OSQP MPC) can be in the loop.

Before anything large is allocated, a run is refused (``ValueError``, one line) if its
arrays would not fit in the memory available (:func:`run_memory`).
"""
from __future__ import annotations

import time
from functools import lru_cache

import numpy as np
from tqdm import tqdm

from controllers.base import Controller, NumericController
from controllers.passive import Passive
from models._validation import check_memory, check_positive, format_bytes
from models.roads import ISO8608Road
from models.vehicles import QuarterCar
from ocp.codegen import build
from ocp.codegen.kernel import VM_CHUNK
from ocp.integrators import get_integrator
from ocp.sim.assembly import actuator_state0, has_continuous, plant_function
from ocp.sim.engine import compiled_loop, run_loop
from ocp.sim.result import SimulationResult
from ocp.sim.stability import check_step_size

__all__ = ["simulate", "SimulationError", "MR_SUBSTEP", "MIN_SUBSTEP", "run_memory"]

#: default largest integrator step [s] inside a sample when an MR damper is in the loop
#: (quarter car + Spencer, ISO C, Rodas4: 3e-6 relative RMS error in body acceleration
#: against scipy's Radau at rtol 1e-11; tests/test_mr_car.py)
MR_SUBSTEP = 1e-4
#: smallest substep [s] accepted: Rodas4's error falls as h⁴, so from 3e-6 at
#: MR_SUBSTEP it reaches round-off (3e-6 · (1e-6 / 1e-4)⁴ = 3e-14) here, and finer steps
#: only cost: the substeps are unrolled into the compiled sample (about 6 ms of C
#: compilation and 0.1 MB of memory each, measured: 10 000 take a minute and 1 GB)
MIN_SUBSTEP = 1e-6
#: doubles per sample alive besides the record (states, outputs, forces, commands): time,
#: road samples, the result's road copy
_KEPT_PER_SAMPLE = 3
#: the largest transient on top of them, doubles per sample: sampling the harmonic ISO
#: road (its chirp-z buffers, before the record exists), or in stepping mode the metrics'
#: table of the recorded arrays
_TRANSIENT_PER_SAMPLE = 10
#: a NumericController's per-sample solve time: a Python float in a list
_SOLVE_TIME_BYTES = 32
#: the virtual machine's mapaccum per sample of a chunk: its output DMs and their copies,
#: and its graph [bytes] (1 kB measured per sample)
_VM_BYTES_PER_SAMPLE = 1024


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
    most = max(1, int(dt / MIN_SUBSTEP + 1e-9))
    if substeps > most:
        raise ValueError(f"substeps = {int(substeps)} makes steps of {dt / substeps:.3g} s; at "
                         f"dt = {dt:g} s use at most {most} (steps of {MIN_SUBSTEP:g} s): a "
                         f"smaller step is no more accurate (Rodas4's error is at round-off "
                         f"there) and every substep is compiled into the loop (10 000 take a "
                         f"minute and 1 GB to build)")
    return scheme, int(substeps)


def run_memory(vehicle, n: int, *, controller_bytes: int = 0, mode: str = "horizon") -> int:
    """Peak bytes [B] a run of ``n`` samples allocates (an estimate, counted array by array).

    The record (states, outputs, applied and demanded forces, commands), time and road
    stay; the largest transient on top of them is sampling the road (or, stepping, the
    metrics' table); without a C compiler the virtual machine's chunks of
    :data:`~ocp.codegen.kernel.VM_CHUNK` samples add their DMs and graph.
    ``controller_bytes`` is a numeric controller's own need (an MPC's condensed
    matrices); in ``stepping`` mode each sample's solve time is also kept.
    """
    nx, ny, nu = vehicle.nx, len(vehicle.output_names), vehicle.nu
    per_sample = 8 * (nx + ny + 3 * nu + _KEPT_PER_SAMPLE + _TRANSIENT_PER_SAMPLE)
    if mode == "horizon":
        return n * per_sample + min(n, VM_CHUNK) * _VM_BYTES_PER_SAMPLE
    return n * (per_sample + _SOLVE_TIME_BYTES) + controller_bytes


def _check_memory(vehicle, actuators, controller, n, dt, mode) -> None:
    """Refuse a run that would not fit in memory, before allocating it."""
    own = 0
    if isinstance(controller, NumericController):
        # an MPC's dense condensed QP grows with its horizon squared
        # (a NumericController without the method needs nothing of its own)
        estimate = getattr(controller, "memory_bytes", None)
        own = int(estimate(vehicle, dt)) if estimate is not None else 0
    needed = run_memory(vehicle, n, controller_bytes=own, mode=mode)
    what = f"a run of {n:,} samples ({n * dt:g} s at dt = {dt:g} s)"
    advice = "shorten the run or use a larger dt"
    if own > needed / 2:
        what = f"{what} with {controller.label} ({format_bytes(own)} for its own matrices)"
        advice = "shorten the horizon"
    check_memory(what, needed, advice)


def _checked_step_size(scheme, vehicle, actuators, dt, substeps) -> None:
    """:func:`check_step_size`, once per configuration in a process."""
    try:
        _checked_once(scheme, vehicle, actuators, dt, substeps)
    except TypeError:  # unhashable actuators
        check_step_size(scheme, vehicle, actuators, dt, substeps)


@lru_cache(maxsize=256)
def _checked_once(scheme, vehicle, actuators, dt, substeps) -> None:
    check_step_size(scheme, vehicle, actuators, dt, substeps)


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
             cache_dir=None, compiler: str | None = None, x0=None,
             progress: bool = False) -> SimulationResult:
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
        Show a progress bar in stepping mode, and a status line while compiling
        (both on a terminal only).

    Raises
    ------
    ValueError
        Bad input, including a ``dt`` the integrator cannot handle and a run whose
        arrays would not fit in the available memory (:func:`run_memory`).
    ocp.codegen.BuildError
        ``backend="c"`` and the loop could not be compiled, or its library not loaded.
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
    _checked_step_size(scheme, vehicle, actuators, dt, substeps)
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
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (vehicle.nx,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {vehicle.nx} finite numbers")
    _check_memory(vehicle, actuators, controller, n, dt, mode)
    w = road.samples(dt, n)
    x0 = vehicle.equilibrium(w[0]) if x0 is None else x0
    run = _run_horizon if mode == "horizon" else _run_stepping
    x, y, u, ud, cmd, metrics, fallbacks, (backend_used, hit, build_seconds, note), \
        run_seconds = run(vehicle, actuators, controller, scheme, substeps, dt, n, w, x0,
                          dict(backend=backend, cache_dir=cache_dir, compiler=compiler,
                               progress=progress), progress)

    bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(y).all(axis=1) & np.isfinite(u).all(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise SimulationError(f"the simulation produced non-finite values from t = {k * dt:g} s "
                              f"({controller.label}, {road.describe()}, dt = {dt:g} s)")
    info = {
        "vehicle": vehicle.name, "controller": controller.label, "road": road.describe(),
        "duration": n * dt, "dt": dt, "integrator": scheme.name, "substeps": substeps,
        "actuators": ", ".join(getattr(a, "label", "ideal") for a in actuators), "mode": mode,
        "backend": backend_used, "cache_hit": hit, "build_seconds": build_seconds,
        "run_seconds": run_seconds, "fallbacks": fallbacks,
    }
    if note and backend_used == "vm":
        info["backend_note"] = note
    if isinstance(controller, NumericController):
        info.update(controller.run_info())
    return SimulationResult.of_run(vehicle, actuators, t=np.arange(n) * dt, x=x,
                                   road=w[:-1].copy(), y=y, u=u, u_demand=ud, commands=cmd,
                                   dt=dt, info=info, metrics=metrics)


def _run_horizon(vehicle, actuators, controller, scheme, substeps, dt, n, w, x0, build_opts,
                 progress):
    start = time.perf_counter()
    loop, made = compiled_loop(vehicle, actuators, controller, scheme, dt, substeps,
                               **build_opts)
    rec = run_loop(loop, x0, w)
    build = loop.build
    # a loop this process had already is a cache hit too (no lookup at all)
    hit, seconds = (build.cache_hit, loop.seconds) if made else \
        (True, time.perf_counter() - start - rec.seconds)
    return (rec.x, rec.y, rec.u, rec.u_demand, rec.commands, rec.metrics, 0,
            (build.backend, hit, seconds, build.note), rec.seconds)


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
    return x, y, u, ud, cmd, None, fallbacks, (b.backend, b.cache_hit, b.seconds, b.note), \
        run_seconds
