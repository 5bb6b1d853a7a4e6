"""Controlled closed loop: our compiled whole-horizon call and ``simulate()`` vs a
hand-written loop on the SAME exact discretisation, in plain numpy and in numba.

Scenario: the thesis quarter car (``QuarterCar()``, default actuator b ∈ [0, 4000] N·s/m
on top of bs), 10 s of ISO 8608 class C at 20 m/s (seed 0), dt = 1 ms (10 000 samples),
three controllers whose demand the actuator clips into the dissipative domain:
continuous skyhook (``Skyhook("continuous", c_sky=2500)``), clipped LQR on the ride
cost (``OutputLQR()``), and the fuzzy controller's smooth surface (``FuzzyController()``).

The peers (``benchmarks/_loops.py``) are what an engineer writes when the simulation
must be fast: ``x_{k+1} = Φ x_k + Bd u_k + L0 w_k + L1 w_{k+1}`` with ``Φ, Bd, L0, L1``
from ``vehicle.linear.discretize(dt)`` (the matrices our zoh step uses), the law, the
clip, and the outputs (body acceleration, tyre deflection, suspension travel) from the
linear ``C x + D u + E w`` — in a Python loop over numpy arrays, and the same loop in
numba ``@njit`` (compile time reported apart, excluded from the timings), and numba
``prange`` over 200 roads (seeds 0–199) on ``numba.set_num_threads(2)``.

Ours: the compiled whole-horizon function that ``simulate`` calls (``closed_loop_step``
→ ``horizon_function`` → ``build_cached``, as ``ocp.sim.simulate._run_horizon``), timed
three ways: the call plus the conversion of its outputs to numpy (what ``simulate``
does), the call alone (``DM`` outputs), and the same compiled C evaluated through
``Function.buffer`` on preallocated numpy arrays (no ``DM`` conversion either way: what
the generated code itself costs; ``simulate`` does not do this today); ``simulate()``
end to end on the same road again (its samples and library are cached) and on a new
road each run (seed 1000, 1001, …: the road is sampled, ~15 ms). Over the 200 roads:
200 zero-copy calls in a Python loop, and ``function.map(200, "thread", 2)`` (CasADi's
own threads) zero-copy; numba's batch writes into preallocated arrays too.

Agreement: ``max |a − b| / max |b|`` per quantity (states, force, each output) of every
peer against our compiled call, the worst reported (expected ~1e-12 or below).

Timed with ``time.perf_counter``, medians of ``--repeats``, interleaved round robin.

Run: ``python benchmarks/bench_controlled_loop.py [--repeats N] [--roads R] [--json FILE]``
(about 1–2 minutes on 2 cores). Writes nothing except the optional ``--json`` file.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import itertools  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402

from _common import build_horizon, interleaved, log, machine_facts, table, write_json  # noqa: E402
from _loops import (FUZZY, LQR, OUTPUTS, SKYHOOK, LoopModel, batch_outputs,  # noqa: E402
                    numba_batch, numba_loop, numpy_loop, ZeroCopy)
from controllers import OutputLQR, Skyhook  # noqa: E402
from controllers.fuzzy import FuzzyController, rule_matrix  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import simulate  # noqa: E402
from ocp.integrators import get_integrator  # noqa: E402
from ocp.sim.assembly import actuator_state0, closed_loop_step  # noqa: E402

DURATION, DT, THREADS = 10.0, 1e-3, 2
CALL = "ours: compiled call + numpy outputs (as simulate)"
BUFFER = "ours: compiled call, Function.buffer (zero-copy)"
NUMBA = "numba loop (@njit)"


def road(seed: int) -> ISO8608Road:
    return ISO8608Road("C", speed=20.0, seed=seed)


def controllers(car):
    """``(name, controller, law kind, law params)`` for the hand-written loops."""
    sky = Skyhook("continuous", c_sky=2500.0)
    lqr = OutputLQR()
    K = lqr.design(car)[2][0]
    fuzzy = FuzzyController()
    s = fuzzy.settings
    fz = np.concatenate([[s.force_max, s.x_scale, s.v_scale, s.input_sigma], s.input_centres,
                         rule_matrix(s.output_centres).ravel()])
    return [("skyhook (continuous, c_sky 2500)", sky, SKYHOOK, np.array([sky.c_sky])),
            ("clipped LQR (OutputLQR)", lqr, LQR, np.concatenate([K, car.road_equilibrium])),
            ("fuzzy (smooth surface)", fuzzy, FUZZY, fz)]


def ours_arrays(out):
    """``(X (N+1, nx), U (N,), Y (N, 3))`` from the compiled call's outputs."""
    X, _, _, Y, U, _, _ = (np.array(m, dtype=float) for m in out)
    return X, U, Y


def disagreement(a, b):
    """Worst ``max|a − b| / max|b|`` over the states (each), the force and the three
    outputs; ``(X, U, Y)`` as the loops return them (``X`` may lack ``x_N``)."""
    m = min(a[0].shape[0], b[0].shape[0])
    pairs = [(a[0][:m, i], b[0][:m, i]) for i in range(a[0].shape[1])]
    pairs += [(a[1], b[1])] + [(a[2][:, j], b[2][:, j]) for j in range(len(OUTPUTS))]
    return max(float(np.max(np.abs(p - q)) / np.max(np.abs(q))) for p, q in pairs)


def ours_full(X, U, Y, x0):
    """Our compiled call's X (x_1 … x_N columns) with x_0 prepended, as the loops return."""
    return np.vstack([x0[None, :], X.T]), U.reshape(-1), Y.T[:, :len(OUTPUTS)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per method (default 7)")
    ap.add_argument("--roads", type=int, default=200, help="roads of the batched runs")
    ap.add_argument("--json", metavar="FILE", help="write every number to FILE as JSON")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.roads < 1:
        ap.error("--repeats and --roads must be >= 1")
    wall = time.perf_counter()
    numba.set_num_threads(min(THREADS, numba.config.NUMBA_NUM_THREADS))
    car = QuarterCar()
    acts = car.default_actuators()
    n = int(round(DURATION / DT))
    model = LoopModel(car, acts[0], DT)
    w = np.array(road(0).samples(DT, n))
    x0 = car.equilibrium(w[0])
    a0 = actuator_state0(acts, DT)
    log(f"sampling {args.roads} roads …")
    W = np.array([road(s).samples(DT, n) for s in range(args.roads)])
    x0s = np.array([car.equilibrium(v) for v in W[:, 0]])
    seeds = itertools.count(1000)

    log("numba: compiling (first calls) …")
    t0 = time.perf_counter()
    numba_loop(model, SKYHOOK, [1.0], x0, w)
    compile_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    numba_batch(model, SKYHOOK, [1.0], x0s[:2], W[:2])
    compile_batch = time.perf_counter() - t0

    report, results = {}, {}
    for name, ctrl, kind, params in controllers(car):
        log(f"{name}: build and time …")
        law = ctrl.law(car, DT, acts)
        step = closed_loop_step(car, acts, law, get_integrator("zoh"), DT)
        f = build_horizon(step, n).function
        W0, W1 = w[:-1][None, :], w[1:][None, :]
        R = args.roads
        one = ZeroCopy(f, [x0, law.c0, a0, W0, W1])
        fmap = ZeroCopy(f.map(R, "thread", THREADS),
                        [x0s, np.tile(law.c0, R), np.zeros(0), W[:, :-1], W[:, 1:]])
        roads_in = [[np.ascontiguousarray(a) for a in (x0s[r], W[r, :-1], W[r, 1:])]
                    for r in range(R)]

        def loop_of_calls():
            for x0r, w0r, w1r in roads_in:
                one.bind(0, x0r)
                one.bind(3, w0r)
                one.bind(4, w1r)
                one.run()
            for i, a in ((0, x0), (3, W0), (4, W1)):  # back to road 0
                one.bind(i, a)

        nb_out = batch_outputs(R, n, car.nx)
        simulate(road(0), car, ctrl, duration=DURATION, dt=DT)  # warm: library loaded
        tasks = {
            CALL: lambda: ours_arrays(f(x0, law.c0, a0, W0, W1)),
            "ours: compiled call, DM outputs": lambda: f(x0, law.c0, a0, W0, W1),
            BUFFER: one.run,
            "ours: simulate(), same road": lambda: simulate(road(0), car, ctrl,
                                                            duration=DURATION, dt=DT),
            "ours: simulate(), new road": lambda: simulate(road(next(seeds)), car, ctrl,
                                                           duration=DURATION, dt=DT),
            "numpy loop": lambda: numpy_loop(model, kind, params, x0, w),
            NUMBA: lambda: numba_loop(model, kind, params, x0, w),
            f"[{R} roads] ours: Function.buffer calls in a loop": loop_of_calls,
            f"[{R} roads] ours: map(R, 'thread', {THREADS}), Function.buffer": fmap.run,
            f"[{R} roads] numba prange, {THREADS} threads": lambda: numba_batch(
                model, kind, params, x0s, W, nb_out),
        }
        res = interleaved(tasks, args.repeats)
        results[name] = res

        # agreement against our compiled call
        ours = ours_full(*res[CALL][2], x0)
        sim = res["ours: simulate(), same road"][2]
        sim_arr = (sim.x, sim.u[:, 0], np.column_stack([sim.outputs[o] for o in OUTPUTS]))
        one.run()
        Xz = one.outputs[0].reshape(n, car.nx)
        agree = {
            "simulate()": disagreement(sim_arr, ours),
            "Function.buffer": float(np.max(np.abs(Xz - ours[0][1:]))),
            "numpy loop": disagreement(res["numpy loop"][2], ours),
            "numba loop": disagreement(res[NUMBA][2], ours),
        }
        last = R - 1
        XL, UL, YL = ours_arrays(f(x0s[last], law.c0, a0, W[last, :-1][None, :],
                                   W[last, 1:][None, :]))
        agree[f"numba prange, road {last}"] = disagreement(
            tuple(o[last] for o in nb_out), ours_full(XL, UL, YL, x0s[last]))
        Xm = fmap.outputs[0].reshape(R * n, car.nx)[last * n:]
        agree[f"ours map, road {last}"] = float(np.max(np.abs(Xm - XL.T)))
        rms = float(np.sqrt(np.mean(ours[2][:, 0] ** 2)))
        report[name] = {"agreement": agree, "rms_body_acc": rms,
                        "timings": {k: {"median_s": v[0], "times_s": v[1]}
                                    for k, v in res.items()}}

    # ----------------------------------------------------------------- report
    facts = machine_facts()
    print("\nControlled closed loop: ours vs a hand-written loop on the same exact "
          "discretisation (numpy, numba)")
    print(f"QuarterCar(), {road(0).describe()}, {DURATION:g} s at dt = {DT * 1e3:g} ms "
          f"({n} samples); medians of {args.repeats}, interleaved; batched: {args.roads} "
          f"roads (seeds 0–{args.roads - 1}) on {THREADS} threads")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    print(f"numba compile time (excluded from the timings): loop {compile_loop:.2f} s, "
          f"prange batch {compile_batch:.2f} s (once for all three laws)")
    for name, res in results.items():
        call, nb = res[CALL][0], res[NUMBA][0]
        rows = []
        for key, (med, _, _) in res.items():
            per_run = med / args.roads if key.startswith("[") else med
            rows.append((key, f"{med * 1e3:.3f}", f"{per_run * 1e3:.4f}", f"{n / per_run:.3g}",
                         f"{per_run / call:.3g}", f"{per_run / nb:.3g}"))
        print(f"\n{name}: RMS body acc {report[name]['rms_body_acc']:.4f} m/s²")
        table(("method", "median [ms]", "per run [ms]", "samples/s", "/ ours call",
               "/ numba"), rows)
        print("agreement with our compiled call (worst max|Δ|/max|ref| over states, force, "
              "body acc, tyre defl., travel; buffer and map: max|Δx|): " + ", ".join(
                  f"{k} {v:.1e}" for k, v in report[name]["agreement"].items()))
        R = args.roads
        bt = res[f"[{R} roads] numba prange, {THREADS} threads"][0]
        om = res[f"[{R} roads] ours: map(R, 'thread', {THREADS}), Function.buffer"][0]
        verdict = "WE ARE SLOWER THAN NUMBA" if call > nb else "we are faster than numba"
        print(f"=> {verdict}: our compiled call as simulate() makes it takes "
              f"{call / nb:.0f}× the numba loop; the same C called zero-copy "
              f"{res[BUFFER][0] / nb:.1f}×; over {R} roads our threaded map takes "
              f"{om / bt:.1f}× numba's prange. simulate() end to end: "
              f"{res['ours: simulate(), same road'][0] / nb:.0f}× (same road), "
              f"{res['ours: simulate(), new road'][0] / nb:.0f}× (new road). The numpy loop "
              f"takes {res['numpy loop'][0] / call:.1f}× our compiled call.")
    total = time.perf_counter() - wall
    print(f"\ntotal wall time {total:.0f} s")
    if args.json:
        write_json(args.json, {"machine": facts, "compile_s": {"loop": compile_loop,
                                                               "batch": compile_batch},
                               "roads": args.roads, "results": report, "total_s": total})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
