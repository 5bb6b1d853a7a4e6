"""Solve time of the clairvoyant bound (IPOPT), and the bound beside the causal controllers.

Scenario: the thesis quarter car (``QuarterCar()``, default actuator 0–4000 N·s/m) on
10 s of ISO 8608 class C road at 20 m/s (``ISO8608Road("C", speed=20.0, seed=0)``),
dt = 2 ms (5 000 samples: 25 000 variables, 20 000 equality constraints), the default
``RideCost()``.

Timed (``time.perf_counter``; medians of ``--repeats`` runs, interleaved round robin so
a burst of load on a shared machine hits every variant alike), per variant of
``clairvoyant_bound``:

* **solve** — the IPOPT call alone (``info["solve_seconds"]``);
* **total** — the whole ``clairvoyant_bound`` call: passive and warm-start runs
  (compiled, cache hits after the first), NLP construction, solve, outputs, metrics;
* **CPU** — process CPU time of the whole call (less sensitive to other jobs than wall
  time, but it counts BLAS threads);
* iterations, IPOPT status, objective and its distance to the best objective found.

Variants: exact Hessian vs limited-memory BFGS, each warm-started from clipped LQR or
cold (the equilibrium held still, every ``b`` mid-range). L-BFGS needs ~10× the
iterations, so it gets ``--lbfgs-repeats`` runs (default 1; 0 skips it).

Then one table of the bound beside passive, clipped LQR and skyhook on the same road
(RMS body acceleration, tyre deflection, travel, ride cost, and the fraction of the
passive-to-bound gain each controller achieves), and with ``--finer`` the bound at
dt/2 (10 000 samples) and its relative difference.

Run: ``python benchmarks/bench_bound.py [--repeats R] [--lbfgs-repeats M] [--finer]
[--duration S] [--dt S] [--json FILE]`` (defaults R = 3, M = 1: about 5 minutes on 2
cores, 3 of them L-BFGS). Writes nothing except the optional ``--json`` file
(compiled code goes to the normal semiactive cache). Progress on stderr, report on stdout.

Results (2 shared cores, load average ~3, Python 3.11, casadi 3.8.2 with its IPOPT
3.14.19 / MUMPS 5.8.2, ``--finer``)::

    Hessian         start        runs  status                      iter  solve [s]  CPU [s]  objective  vs best
    exact           clipped LQR  3     Solve_Succeeded             71    5.47       6.00     13.1657    +0.0e+00
    exact           cold         3     Solve_Succeeded             84    5.83       6.39     13.1665    +6.0e-05
    limited-memory  clipped LQR  1     Solved_To_Acceptable_Level  643   81.64      69.75    13.1665    +6.1e-05
    limited-memory  cold         1     Solved_To_Acceptable_Level  734   86.03      126.59   13.1665    +6.1e-05

    controller            RMS body acc    RMS tyre defl      ride cost      gain (cost)  gain (acc)
    passive               1.3970 (1.000)  5.430e-03 (1.000)  26.6 (1.000)   0.000        0.000
    LQR (output weights)  1.1206 (0.802)  4.666e-03 (0.859)  17.75 (0.668)  0.658        0.673
    skyhook (continuous)  1.0862 (0.778)  4.618e-03 (0.850)  16.6 (0.624)   0.744        0.757
    skyhook (on-off)      1.3092 (0.937)  4.597e-03 (0.847)  22.25 (0.837)  0.323        0.214
    clairvoyant bound     0.9864 (0.706)  3.908e-03 (0.720)  13.17 (0.495)  1.000        1.000

    dt = 1 ms (89 iterations, solve 11.8 s) vs 2 ms: RMS body acc +0.17 %, tyre deflection
    −0.00 %, travel −0.09 %, Wk-weighted acc +0.31 %, ride cost +0.25 %.

On a quieter machine (load ~1) the exact, warm-started solve takes 4.0–4.5 s. The exact
Hessian is ~15× faster than L-BFGS; the warm start saves ~15 % of the iterations, and the
cold start lands on a local optimum 6e-5 above it (the program is nonconvex).
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import os  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from controllers import OutputLQR, Passive, Skyhook  # noqa: E402
from controllers.ride_cost import RideCost  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp.optimize.bound import BoundError, clairvoyant_bound, gain_fraction, ride_cost_of  # noqa: E402
from ocp.sim.simulate import simulate  # noqa: E402

from _common import write_json  # noqa: E402

VARIANTS = (("exact", True), ("exact", False), ("limited-memory", True),
            ("limited-memory", False))
LBFGS_MAX_ITER = 3000


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _timed_bound(road, car, duration, dt, hessian, warm):
    start, cpu = time.perf_counter(), time.process_time()
    try:
        b = clairvoyant_bound(road, car, duration=duration, dt=dt, hessian=hessian,
                              warm_start=warm,
                              max_iter=LBFGS_MAX_ITER if hessian != "exact" else 500)
    except BoundError as exc:
        return {"status": str(exc), "total": time.perf_counter() - start,
                "cpu": time.process_time() - cpu}, None
    return {"status": b.status, "iterations": b.info["iterations"],
            "solve": b.info["solve_seconds"], "total": time.perf_counter() - start,
            "cpu": time.process_time() - cpu, "objective": b.objective}, b


def _median(runs, key):
    values = [r[key] for r in runs if key in r]
    return statistics.median(values) if values else float("nan")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--lbfgs-repeats", type=int, default=1)
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--dt", type=float, default=2e-3)
    p.add_argument("--finer", action="store_true", help="also solve at dt/2")
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args(argv)

    road, car, cost = ISO8608Road("C", speed=20.0, seed=0), QuarterCar(), RideCost()
    report = {"machine": {"cores": os.cpu_count(), "load": os.getloadavg()[0],
                          "python": platform.python_version(), "casadi": ca.__version__,
                          "numpy": np.__version__},
              "scenario": {"road": road.describe(), "duration": args.duration, "dt": args.dt}}

    _log("warming the compiled-code cache")
    clairvoyant_bound(road, car, duration=args.duration, dt=args.dt, max_iter=1000)

    runs = {v: [] for v in VARIANTS}
    best = {}
    for i in range(max(args.repeats, args.lbfgs_repeats)):
        for hessian, warm in VARIANTS:
            limit = args.repeats if hessian == "exact" else args.lbfgs_repeats
            if i >= limit:
                continue
            _log(f"run {i + 1}: {hessian} Hessian, {'warm' if warm else 'cold'} start")
            row, b = _timed_bound(road, car, args.duration, args.dt, hessian, warm)
            runs[(hessian, warm)].append(row)
            if b is not None and ("objective" not in best or b.objective < best["objective"]):
                best = {"objective": b.objective, "bound": b}

    print(f"{road.describe()}, {car.name}, {args.duration:g} s at dt = {args.dt:g} s "
          f"({round(args.duration / args.dt)} samples); {os.cpu_count()} cores, "
          f"load {report['machine']['load']:.2f}, casadi {ca.__version__}\n")
    head = ("Hessian", "start", "runs", "status", "iter", "solve [s]", "total [s]", "CPU [s]",
            "objective", "vs best")
    rows = []
    for (hessian, warm), rs in runs.items():
        if not rs:
            continue
        obj = _median(rs, "objective")
        rows.append((hessian, "clipped LQR" if warm else "cold", str(len(rs)),
                     rs[-1]["status"][:40], f"{_median(rs, 'iterations'):.0f}",
                     f"{_median(rs, 'solve'):.2f}", f"{_median(rs, 'total'):.2f}",
                     f"{_median(rs, 'cpu'):.2f}", f"{obj:.6g}",
                     f"{obj / best['objective'] - 1:+.1e}" if best else "-"))
    _table(head, rows)
    report["solves"] = {f"{h}/{'warm' if w else 'cold'}": rs for (h, w), rs in runs.items()}

    if not best:
        print("\nno variant solved")
        return 1
    bound = best["bound"]
    results = [simulate(road, car, c, duration=args.duration, dt=args.dt)
               for c in (Passive(), OutputLQR(cost), Skyhook("continuous"), Skyhook("on-off"))]
    results.append(bound.result)
    passive = results[0]
    print()
    head = ("controller", "RMS body acc [m/s²]", "RMS tyre defl [m]", "RMS travel [m]",
            "ride cost", "gain (cost)", "gain (acc)")
    rows, report["controllers"] = [], {}
    j_passive = ride_cost_of(passive, cost, car)
    for r in results:
        m, j = r.metrics, ride_cost_of(r, cost, car)

        def cell(key, fmt, m=m):
            return f"{m[key]:{fmt}} ({m[key] / passive.metrics[key]:.3f})"

        g_cost = gain_fraction(r, passive, bound, "cost")
        g_acc = gain_fraction(r, passive, bound, "rms_body_acc")
        rows.append((r.info["controller"], cell("rms_body_acc", ".4f"),
                     cell("rms_tire_deflection", ".3e"), cell("rms_suspension_travel", ".3e"),
                     f"{j:.4g} ({j / j_passive:.3f})", f"{g_cost:.3f}", f"{g_acc:.3f}"))
        report["controllers"][r.info["controller"]] = {**m, "ride_cost": j,
                                                        "gain_cost": g_cost, "gain_acc": g_acc}
    _table(head, rows)
    print("(ratio to passive in brackets; gain = (passive − controller)/(passive − bound))")

    if args.finer:
        _log(f"the bound at dt = {args.dt / 2:g} s")
        row, fine = _timed_bound(road, car, args.duration, args.dt / 2, "exact", True)
        report["finer"] = row
        if fine is None:
            print(f"\ndt = {args.dt / 2:g} s: {row['status']}")
        else:
            print(f"\nthe bound at dt = {args.dt / 2:g} s ({row['iterations']} iterations, "
                  f"solve {row['solve']:.2f} s) vs dt = {args.dt:g} s:")
            for key in ("rms_body_acc", "rms_tire_deflection", "rms_suspension_travel",
                        "rms_weighted_acc"):
                a, b = bound.metrics[key], fine.metrics[key]
                print(f"  {key:24s} {a:.6g}  {b:.6g}  ({b / a - 1:+.2%})")
            print(f"  {'ride cost':24s} {bound.objective:.6g}  {fine.objective:.6g}  "
                  f"({fine.objective / bound.objective - 1:+.2%})")
            report["finer"]["metrics"] = fine.metrics

    if args.json:
        write_json(args.json, report)
    return 0


def _table(head, rows) -> None:
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    print("  ".join(str(c).ljust(w) for c, w in zip(head, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)))


if __name__ == "__main__":
    sys.exit(main())
