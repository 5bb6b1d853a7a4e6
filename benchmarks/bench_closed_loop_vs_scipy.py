"""Our compiled closed loop vs ``scipy.integrate.solve_ivp`` at matched accuracy.

Scenario: the passive thesis quarter car (``QuarterCar()``, ``Passive()``) over 10 s of
ISO 8608 class C road at 20 m/s (``ISO8608Road("C", speed=20.0, seed=0)``), dt = 1 ms.

Ground truth. Every method sees the same input: the road sampled every dt and linearly
interpolated between samples (what our loop integrates exactly: force held, road
first-order hold). The reference is ``solve_ivp`` DOP853 (rtol 1e-12, atol 1e-14,
max_step = dt, because the interpolated road has a kink at every sample) on
``ẋ = A x + L x_r(t)`` with ``A``, ``L`` from ``QuarterCar().linear``. All runs start
from the state ``simulate`` uses: the static equilibrium on the road height at t = 0.

Error metric: ``max_k |x_s(t_k) − x_s,ref(t_k)| / max_k |x_s,ref(t_k)|`` on the 1 ms
grid t_0 … t_{N−1} (and the same for the body acceleration).

Timed (``time.perf_counter``, median of repeats, all in this one process):

* ours, exact ZOH/FOH and RK4: ``simulate(...)`` end to end (checks, the road's samples,
  the process's compiled loop, the run with its metrics, the result) and the bare
  generated C loop, ``run_loop`` of ``compiled_loop(..., metrics=False)`` (the record
  only); the CasADi VM (``backend="vm"``: ``mapaccum`` of the same step) for context;
* ``scipy.signal.lsim(..., interp=True)``: the exact solution of this linear system
  for a first-order-hold input — the same discretisation as our zoh, so the strongest
  peer for the passive linear car; its states are compared with ours (expected ~1e-15);
* scipy ``solve_ivp`` LSODA and RK45 (``t_eval`` = the 1 ms grid), with and without
  ``max_step = dt``, swept over rtol = 1e-3 … 1e-10 (atol = rtol·1e-3); for each of our
  integrators the loosest rtol whose x_s error is ≤ ours is timed (or, if none reaches
  it, the most accurate one), and ratio = scipy time / our time; for context also RK45
  with its steps put on the sample grid by hand (``first_step = max_step = dt``)
  (the sweep lives in ``benchmarks/_ode_sweep.py``).

Timed runs are interleaved round robin so that load bursts on a shared machine hit
every variant alike; ours (sub-millisecond to a few ms) with the garbage collector off
during the rounds rather than a collection before each call (``_common.interleaved``).

Run: ``python benchmarks/bench_closed_loop_vs_scipy.py [--repeats N] [--json FILE]``.
Writes nothing except the optional ``--json`` file (compiled code goes to the normal
semiactive cache).
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import time  # noqa: E402
import timeit  # noqa: E402

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from _common import (add_repeat_arguments, interleaved, log, machine_facts,  # noqa: E402
                     scipy_repeats, timed, write_json)
from _ode_sweep import run_scipy  # noqa: E402
from controllers import Passive  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import simulate  # noqa: E402
from ocp.codegen.kernel import build_loop  # noqa: E402
from ocp.integrators import get_integrator  # noqa: E402
from ocp.sim.assembly import closed_loop_step, loop_step  # noqa: E402
from ocp.sim.engine import compiled_loop, run_loop  # noqa: E402
from ocp.sim.metrics import metric_accumulator  # noqa: E402

DURATION, DT = 10.0, 1e-3
REF = dict(method="DOP853", rtol=1e-12, atol=1e-14, max_step=DT)


class Problem:
    """The shared input: road samples, linear model, x0, the scipy right-hand side."""

    def __init__(self):
        self.car, self.controller = QuarterCar(), Passive()
        self.road = ISO8608Road("C", speed=20.0, seed=0)
        self.n = int(round(DURATION / DT))
        self.t = np.arange(self.n + 1) * DT  # t_0 … t_N (the loop integrates to t_N)
        self.w = np.array(self.road.samples(DT, self.n))  # the samples simulate() uses
        lin = self.car.linear
        self.A, self.Lv = np.ascontiguousarray(lin.A), lin.L[:, 0].copy()
        self.x0 = self.car.equilibrium(self.w[0])  # as simulate's default
        # the road as a first-order hold, evaluated in O(1) per call (no search)
        w_list, slope = self.w[:-1].tolist(), (np.diff(self.w) / DT).tolist()
        A, Lv, n, inv_dt = self.A, self.Lv, self.n, 1.0 / DT

        def rhs(tt, x):
            k = int(tt * inv_dt)
            k = 0 if k < 0 else (n - 1 if k >= n else k)
            return A @ x + Lv * (w_list[k] + (tt - k * DT) * slope[k])

        self.rhs = rhs
        self.jac = lambda tt, x: A  # exact Jacobian, for LSODA's stiff mode

    def solve(self, **kw):
        return solve_ivp(self.rhs, (0.0, self.t[-1]), self.x0, t_eval=self.t, **kw)

    def body_acc(self, x_cols: np.ndarray) -> np.ndarray:
        """Body acceleration from states (columns = time); the passive force is 0."""
        return self.A[1] @ x_cols


class Errors:
    def __init__(self, prob: Problem, ref_y: np.ndarray):
        n = prob.n
        self.prob = prob
        self.xs_ref = ref_y[0, :n]
        self.acc_ref = prob.body_acc(ref_y[:, :n])
        self.xs_scale = np.max(np.abs(self.xs_ref))
        self.acc_scale = np.max(np.abs(self.acc_ref))

    def __call__(self, xs: np.ndarray, acc: np.ndarray):
        n = self.prob.n
        return (float(np.max(np.abs(xs[:n] - self.xs_ref)) / self.xs_scale),
                float(np.max(np.abs(acc[:n] - self.acc_ref)) / self.acc_scale))


VARIANTS = (("zoh", "auto"), ("zoh", "vm"), ("rk4", "auto"))  # (integrator, backend)


def run_ours(prob: Problem, errors: Errors, repeats: int) -> tuple[list, dict]:
    """Rows for our loop (C and VM, zoh and rk4) and a breakdown of simulate()."""
    sim_kw = dict(duration=DURATION, dt=DT)
    acts = prob.car.default_actuators()
    iacc = prob.car.output_names.index("body_acc")
    tasks, info = {}, {}
    for integ, backend in VARIANTS:
        # warm-up: compiles on a cache miss, loads the library otherwise
        first = time.perf_counter()
        r0 = simulate(prob.road, prob.car, prob.controller, integrator=integ, backend=backend,
                      **sim_kw)
        first = time.perf_counter() - first
        loop, _ = compiled_loop(prob.car, acts, prob.controller, get_integrator(integ), DT, 1,
                                backend=backend, metrics=False)
        info[integ, backend] = dict(first=first, r0=r0, loop=loop)
        tasks[integ, backend, "simulate"] = (
            lambda integ=integ, backend=backend: simulate(
                prob.road, prob.car, prob.controller, integrator=integ, backend=backend,
                **sim_kw))
        tasks[integ, backend, "bare"] = lambda loop=loop: run_loop(loop, prob.x0, prob.w)
    results = interleaved(tasks, repeats, collect=False)  # sub-ms calls: see _common

    rows, states = [], {}
    for integ, backend in VARIANTS:
        r0, loop = info[integ, backend]["r0"], info[integ, backend]["loop"]
        med, times, r = results[integ, backend, "simulate"]
        assert np.array_equal(r.x, r0.x)
        e_xs, e_acc = errors(r.x[:, 0], r.outputs["body_acc"])
        be = r.info["backend"]
        rows.append(dict(method=f"simulate() {integ}", settings=f"backend={be}, end to end",
                         integrator=integ, backend=be, requested=backend, kind="simulate",
                         err_xs=e_xs, err_acc=e_acc, median_s=med, times_s=times,
                         first_call_s=info[integ, backend]["first"],
                         cache_hit=r0.info["cache_hit"]))
        med, times, rec = results[integ, backend, "bare"]
        be = loop.build.backend
        if not (np.array_equal(rec.x, r.x) and np.array_equal(rec.y[:, iacc],
                                                               r.outputs["body_acc"])):
            log(f"WARNING: bare loop and simulate() differ ({integ}, {be})")
        e_xs, e_acc = errors(rec.x[:, 0], rec.y[:, iacc])
        rows.append(dict(method=f"{'C' if be == 'c' else 'VM'} loop {integ}",
                         settings=f"backend={be}, run_loop, metrics=False",
                         integrator=integ, backend=be, requested=backend, kind="bare",
                         err_xs=e_xs, err_acc=e_acc, median_s=med, times_s=times))
        states[integ, be] = rec.x
        if (integ, backend) == ("zoh", "auto"):
            info["x_next"] = np.vstack([rec.x[1:], rec.x_final])  # x_1 … x_N
    c, v = states.get(("zoh", "c")), states.get(("zoh", "vm"))
    extra = {"c_equals_vm_bitwise": None if c is None or v is None
             else bool(np.array_equal(c, v))}
    extra["breakdown"] = simulate_breakdown(prob, repeats)
    extra["x_next"] = info["x_next"]
    return rows, extra


def run_lsim(prob: Problem, errors: Errors, x_next: np.ndarray, repeats: int) -> dict:
    """``scipy.signal.lsim`` with ``interp=True`` (first-order hold of the road): the exact
    solution of this linear system for the sampled road, the same discretisation as our
    zoh. The ``StateSpace`` is made once, outside the timed call."""
    C = np.vstack([np.eye(4), prob.A[1:2]])  # states and body acceleration (force 0)
    system = signal.StateSpace(prob.A, prob.Lv[:, None], C, np.zeros((5, 1)))
    med, times, (_, yout, xout) = timed(
        lambda: signal.lsim(system, prob.w, prob.t, X0=prob.x0, interp=True), repeats)
    e_xs, e_acc = errors(xout[:, 0], yout[:, 4])
    diff = np.abs(xout[1:] - x_next)  # x_1 … x_N against our compiled zoh call
    return dict(median_s=med, times_s=times, err_xs=e_xs, err_acc=e_acc,
                max_abs_diff=float(diff.max()),
                max_rel_diff=float(np.max(diff.max(axis=0) / np.abs(x_next).max(axis=0))))


def control_law(prob: Problem):
    """``controller.law`` as simulate() calls it."""
    return prob.controller.law(prob.car, DT, prob.car.default_actuators())


def simulate_breakdown(prob: Problem, repeats: int) -> dict:
    """Median time of the pieces of simulate() (zoh, C): those of every call, and those
    paid once per configuration and process (assembly, code generation, cache lookup)."""
    acts = prob.car.default_actuators()
    zoh = get_integrator("zoh")

    def assemble():
        law = control_law(prob)
        acc = metric_accumulator(prob.car, DT)
        return loop_step(closed_loop_step(prob.car, acts, law, zoh, DT), acc.step)[0]

    step = assemble()
    bare, _ = compiled_loop(prob.car, acts, prob.controller, zoh, DT, 1, metrics=False)
    full, _ = compiled_loop(prob.car, acts, prob.controller, zoh, DT, 1)
    def med(fn):  # sub-ms calls: the collector off (see _common.interleaved)
        return timed(fn, repeats, collect=False)[0]

    parts = {}
    parts["road.sample, 10 001 samples (a new road: no cache)"] = med(
        lambda: prob.road.sample(prob.t))
    parts["road.samples (the same road again: cache hit)"] = med(
        lambda: prob.road.samples(DT, prob.n))
    parts["once: law + closed_loop_step + loop_step (incl. expm)"] = med(assemble)
    parts["once: build_loop on a cache hit (source + hash + load)"] = med(
        lambda: build_loop(step, "closed_loop", 1))
    parts["compiled_loop: the process's loop (dict hit)"] = med(
        lambda: compiled_loop(prob.car, acts, prob.controller, zoh, DT, 1))
    parts["run_loop, bare (metrics=False)"] = med(lambda: run_loop(bare, prob.x0, prob.w))
    parts["run_loop, metrics accumulated in the loop"] = med(
        lambda: run_loop(full, prob.x0, prob.w))
    parts["simulate(), same road, end to end"] = med(
        lambda: simulate(prob.road, prob.car, prob.controller, duration=DURATION, dt=DT))
    return parts


def fmt_ms(s):
    return f"{s * 1e3:10.3f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_repeat_arguments(ap, "each of our runs")
    ap.add_argument("--check-reference", action="store_true",
                    help="also solve a tighter DOP853 reference (rtol 1e-13, atol 1e-16, "
                         "max_step dt/2) and print its distance to the reference")
    args = ap.parse_args(argv)
    n_scipy = scipy_repeats(ap, args)

    wall = time.perf_counter()
    facts = machine_facts()
    prob = Problem()
    log("reference: solve_ivp DOP853 rtol 1e-12 atol 1e-14 max_step dt ...")
    start = time.perf_counter()
    ref = prob.solve(**REF)
    ref_s = time.perf_counter() - start
    if ref.status != 0:
        raise SystemExit(f"reference failed: {ref.message}")
    errors = Errors(prob, ref.y)
    ref_check = None
    if args.check_reference:
        tight = prob.solve(method="DOP853", rtol=1e-13, atol=1e-16, max_step=DT / 2)
        ref_check = errors(tight.y[0], prob.body_acc(tight.y))

    log(f"ours ({args.repeats} repeats) ...")
    ours, extra = run_ours(prob, errors, args.repeats)
    log(f"scipy.signal.lsim interp=True ({args.repeats} repeats) ...")
    lsim = run_lsim(prob, errors, extra.pop("x_next"), args.repeats)
    targets = {integ: next(r["err_xs"] for r in ours
                           if r["integrator"] == integ and r["kind"] == "bare")
               for integ in ("zoh", "rk4")}
    log("scipy sweep (one run per tolerance) ...")
    sweep, matched = run_scipy(prob, errors, targets, n_scipy, DT)
    n = prob.n
    rhs_us = min(timeit.repeat(lambda: prob.rhs(4.2e-3 * 1001.3, prob.x0), number=20_000,
                               repeat=5)) / 20_000 * 1e6

    # ------------------------------------------------------------------ report
    print("\nClosed loop vs scipy solve_ivp at matched accuracy")
    print(f"scenario: passive QuarterCar(), {prob.road.describe()}, {DURATION:g} s, "
          f"dt = {DT * 1e3:g} ms ({n} samples); x0 = static equilibrium on w(0) = "
          f"{prob.w[0] * 1e3:.3f} mm")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    print(f"reference: DOP853 rtol 1e-12 atol 1e-14 max_step dt, {ref.nfev} rhs evaluations, "
          f"{ref_s:.2f} s; max|x_s,ref| = {errors.xs_scale * 1e3:.3f} mm, "
          f"max|a_ref| = {errors.acc_scale:.3f} m/s^2")
    if ref_check is not None:
        print(f"reference check: tighter DOP853 (rtol 1e-13, max_step dt/2) differs by "
              f"{ref_check[0]:.1e} (x_s), {ref_check[1]:.1e} (body acc)")
    print("error = max_k |x_s - x_s,ref| / max_k |x_s,ref| on the 1 ms grid (acc: the same for "
          "the body acceleration); steps/s = 1 ms samples simulated per second of wall time")
    print(f"ours: median of {args.repeats}; scipy: median of {n_scipy} (the sweep run "
          "first); atol = rtol*1e-3; LSODA gets the exact Jacobian")
    print(f"scipy right-hand side (A @ x + L * road, O(1) interpolation) costs "
          f"{rhs_us:.2f} us per call by itself")

    def ratio_pair(integ, t):
        """scipy time / our (simulate(), bare loop) time, both with the default backend."""
        sim, bare = (next(r for r in ours if r["integrator"] == integ and r["kind"] == kind
                          and r["requested"] == "auto") for kind in ("simulate", "bare"))
        return f"{t / sim['median_s']:8.1f}", f"{t / bare['median_s']:8.0f}"

    head = (f"{'method':<24} {'settings':<38} {'err x_s':>9} {'err acc':>9} "
            f"{'median ms':>10} {'steps/s':>10} {'nfev':>8} {'ratio/sim':>9} {'ratio/loop':>10}")
    print("\n" + head)
    print("-" * len(head))
    for r in ours:
        print(f"{'ours ' + r['method']:<24} {r['settings']:<38} {r['err_xs']:9.1e} "
              f"{r['err_acc']:9.1e} {fmt_ms(r['median_s'])} {n / r['median_s']:10.3g} "
              f"{'':>8} {'':>9} {'':>10}")
    rs, rb = ratio_pair("zoh", lsim["median_s"])
    print(f"{'scipy signal.lsim':<24} {'interp=True (FOH), exact':<38} {lsim['err_xs']:9.1e} "
          f"{lsim['err_acc']:9.1e} {fmt_ms(lsim['median_s'])} {n / lsim['median_s']:10.3g} "
          f"{'':>8} {rs:>9} {rb:>10}  (ratio vs our zoh)")
    for integ in ("zoh", "rk4"):
        print(f"-- scipy at our {integ} accuracy (err x_s <= {targets[integ]:.1e}); ratio = "
              f"scipy time / our {integ} time (simulate(), bare C loop)")
        for m in matched:
            if m["integrator"] != integ:
                continue
            run = m["run"]
            if m.get("context"):
                note = "  (context: steps on the sample grid by hand)"
            elif not m["reached"]:
                note = "  (never reaches it: most accurate shown)"
            elif not m["robust"]:
                note = "  (lucky: a tighter rtol misses it again)"
            else:
                note = ""
            best = "" if m["reached"] or m.get("context") else " BEST"
            settings = f"{run['max_step']}, rtol {run['rtol']:.0e}{best}"
            rs, rb = ratio_pair(integ, m["median_s"])
            print(f"{'scipy ' + run['method']:<24} {settings:<38.38} {run['err_xs']:9.1e} "
                  f"{run['err_acc']:9.1e} {fmt_ms(m['median_s'])} "
                  f"{n / m['median_s']:10.3g} {run['nfev']:8d} {rs:>9} {rb:>10}{note}")

    print(f"\nscipy.signal.lsim (interp=True) vs our C zoh loop, states x_1 … x_N: "
          f"max |diff| = {lsim['max_abs_diff']:.1e} (m, m/s), max per-state relative "
          f"{lsim['max_rel_diff']:.1e}: the same discretisation, computed independently")
    print("\nscipy sweep (one run each, atol = rtol*1e-3):")
    print(f"{'method':<6} {'max_step':<12} {'rtol':>7} {'err x_s':>9} {'err acc':>9} "
          f"{'ms':>9} {'nfev':>8}")
    for s in sweep:
        print(f"{s['method']:<6} {s['max_step']:<12} {s['rtol']:7.0e} {s['err_xs']:9.1e} "
              f"{s['err_acc']:9.1e} {s['time_s'] * 1e3:9.1f} {s['nfev']:8d}")

    print("\nwhere simulate() spends its time (zoh, C; medians; 'once' = per configuration "
          "and process):")
    for k, v in extra["breakdown"].items():
        print(f"  {k:<56} {v * 1e3:9.3f} ms")
    first = [r for r in ours if r["kind"] == "simulate"]
    print("first simulate() call (warm-up): " + ", ".join(
        f"{r['integrator']}/{r['backend']} {r['first_call_s']:.2f} s"
        f"{' (cache hit)' if r['cache_hit'] else ''}" for r in first))
    if extra["c_equals_vm_bitwise"] is not None:
        print(f"compiled C == CasADi VM bit for bit (zoh states): {extra['c_equals_vm_bitwise']}")
    total = time.perf_counter() - wall
    print(f"total benchmark wall time: {total:.1f} s")

    if args.json:
        for s in sweep:
            s.pop("kw", None)
        out = dict(facts=facts, scenario=dict(road=prob.road.describe(), duration=DURATION,
                                              dt=DT, samples=n),
                   reference=dict(REF, nfev=int(ref.nfev), seconds=ref_s, check=ref_check),
                   ours=ours, lsim=lsim, targets=targets, sweep=sweep, rhs_us=rhs_us,
                   matched=[dict({k: v for k, v in m.items() if k != "run"},
                                 method=m["run"]["method"], max_step=m["run"]["max_step"],
                                 rtol=m["run"]["rtol"], atol=m["run"]["atol"],
                                 err_xs=m["run"]["err_xs"], err_acc=m["run"]["err_acc"],
                                 nfev=m["run"]["nfev"]) for m in matched],
                   simulate_breakdown_s=extra["breakdown"],
                   c_equals_vm_bitwise=extra["c_equals_vm_bitwise"], total_seconds=total)
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
