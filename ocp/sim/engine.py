"""The closed loop compiled once per configuration, and run.

A configuration — vehicle, actuators, controller, integrator, sample time, substeps — is
assembled into :func:`ocp.sim.assembly.loop_step` (the sample, with the run's metrics
accumulated inside it) and compiled into a C loop (:func:`ocp.codegen.kernel.build_loop`:
the cache on disk keys it by its generated source). Within a process the compiled loop is
also kept by configuration (:func:`compiled_loop`), so a new road pays neither the
assembly, the code generation nor the cache lookup. :func:`run_loop` runs one road and
hands back the record as views into the loop's single output array (no copies);
:func:`run_batch` runs many roads on all cores and keeps only their metrics.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ocp.codegen.kernel import LoopBuild, build_loop
from ocp.sim.assembly import LoopLayout, actuator_state0, closed_loop_step, loop_step
from ocp.sim.metrics import MetricAccumulator, metric_accumulator

__all__ = ["CompiledLoop", "compiled_loop", "run_loop", "run_batch", "LoopRecord"]


@dataclass(frozen=True, eq=False)
class CompiledLoop:
    """A configuration's loop, ready to run.

    Attributes
    ----------
    build : LoopBuild
        The compiled (or VM) loop and how it was obtained.
    layout : LoopLayout
        Where the car, law, actuator and metric states and the record sit.
    tail0 : ndarray
        The carried state after the car's: ``[c0; a0; m0]``.
    metrics : MetricAccumulator
    seconds : float
        Assembly and build time [s] when it was made.
    """

    build: LoopBuild
    layout: LoopLayout
    tail0: np.ndarray
    metrics: MetricAccumulator
    seconds: float


@dataclass(frozen=True, eq=False)
class LoopRecord:
    """One run's record: views into the loop's output (``x``, ``y``, ``u``, ``u_demand``,
    ``commands``, each (N, ·)), its metrics and the state after the last sample."""

    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    u_demand: np.ndarray
    commands: np.ndarray
    metrics: dict
    x_final: np.ndarray
    seconds: float


_LOOPS: dict = {}


def compiled_loop(vehicle, actuators, controller, integrator, dt: float, substeps: int, *,
                  backend: str = "auto", cache_dir=None, compiler=None,
                  progress: bool = False, metrics: bool = True):
    """``(loop, made)``: the configuration's compiled loop, made once per process (and once
    per machine: the library is cached on disk); ``made`` is False when this process had
    it already. An unhashable controller is assembled every time. ``metrics=False`` leaves
    the metric accumulator out (the record only: what a timing of the bare loop wants)."""
    key = (vehicle, tuple(actuators), controller, integrator.name, float(dt), int(substeps),
           backend, None if cache_dir is None else str(cache_dir), compiler, metrics)
    try:
        found = _LOOPS.get(key)
    except TypeError:  # a controller with mutable settings
        key, found = None, None
    if found is not None:
        return found, False
    start = time.perf_counter()
    law = controller.law(vehicle, dt, actuators)
    acc = metric_accumulator(vehicle, dt)
    step, layout = loop_step(closed_loop_step(vehicle, actuators, law, integrator, dt,
                                              substeps), acc.step if metrics else None)
    build = build_loop(step, "closed_loop", vehicle.nw, backend=backend, cache_dir=cache_dir,
                       compiler=compiler, progress=progress)
    tail0 = np.concatenate([law.c0, actuator_state0(actuators, dt),
                            acc.state0 if metrics else np.zeros(0)])
    loop = CompiledLoop(build, layout, tail0, acc, time.perf_counter() - start)
    if key is not None:
        _LOOPS[key] = loop
    return loop, True


def run_loop(loop: CompiledLoop, x0: np.ndarray, w: np.ndarray) -> LoopRecord:
    """One run from the car state ``x0`` over the road samples ``w`` (``n + 1`` rows, one
    column per wheel)."""
    start = time.perf_counter()
    s0 = np.concatenate([x0, loop.tail0])
    r, sf = loop.build.loop.run(s0, w)
    seconds = time.perf_counter() - start
    L = loop.layout
    metrics = loop.metrics.finish(sf[L.m]) if L.m.stop > L.m.start else {}
    return LoopRecord(x=r[:, L.r_x], y=r[:, L.r_y], u=r[:, L.r_u], u_demand=r[:, L.r_ud],
                      commands=r[:, L.r_cmd], metrics=metrics, x_final=sf[L.x].copy(),
                      seconds=seconds)


def run_batch(loop: CompiledLoop, X0: np.ndarray, W: np.ndarray, workers=None):
    """Runs ``b`` from the car states ``X0[b]`` over the roads ``W[b]`` (B, n + 1[, nw]), split
    over ``workers`` threads; returns ``(metrics, finals)``: a list of metric dicts and the
    final car states (B, nx). Memory: the inputs and O(B) numbers, whatever ``n``."""
    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    S0 = np.hstack([X0, np.tile(loop.tail0, (X0.shape[0], 1))])
    SF = loop.build.loop.batch(S0, W, workers)
    L = loop.layout
    return [loop.metrics.finish(s[L.m]) for s in SF], SF[:, L.x]
