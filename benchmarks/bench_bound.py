"""The clairvoyant bound is a LOCAL optimum of a nonconvex NLP: IPOPT from several starts
on several roads, the spread of what it finds, its solve times, and exact Hessian vs
L-BFGS.

Scenario: the thesis quarter car (``QuarterCar()``, default actuator 0–4000 N·s/m), ISO
8608 class C at 20 m/s, seeds ``--seeds`` (default 0 1 2), ``--duration`` s (default 10)
at ``--dt`` (default 2 ms: 5 000 samples, 25 000 variables, 20 000 equality
constraints), the default ``RideCost()``; IPOPT (MUMPS), tol 1e-8, max_iter 500.

Starts, per road (``clairvoyant_bound(..., start=…)``):

* ``"lqr"`` (clipped LQR on the same cost, the default), ``"passive"`` (b_min),
  ``"hard"`` (b_max), ``"cold"`` (the equilibrium held, b mid-range);
* two random schedules ``np.random.default_rng(s).uniform(b_min, b_max, (N, 1))``,
  s = 0, 1;
* ``damping_schedule(run, car, actuators)`` of an MPC run with road preview
  (``MPC(MPCSettings(preview=True))``, N = 20 samples = 40 ms, on the same road and dt).

Per start: the objective (the ride cost ``Σ ℓ·dt``), the cost of the optimal schedule
replayed through ``simulate`` (``ocp.replay``: a feasible trajectory, so an objective
bought with constraint violation shows), RMS body acceleration, IPOPT iterations and
status, the IPOPT solve time (``info["solve_seconds"]``) and the whole
call; per road the best and worst objective and the spread ``(max − min) / best``.

Hessian: the exact-Hessian solve from the LQR start on the first road is repeated
``--repeats`` times in all (median reported); the limited-memory BFGS solve of the same
problem runs ``--lbfgs-repeats`` times (default 1; 0 skips it: ~80 s each) from the
starts in ``--lbfgs-starts`` (default ``lqr``).

Then, on the first road, the best bound beside passive, clipped LQR and skyhook (gain
fraction of each).

Run: ``python benchmarks/bench_bound.py [--seeds 0 1 2] [--duration S] [--dt S]
[--repeats R] [--lbfgs-repeats M] [--lbfgs-starts lqr cold] [--json FILE]`` (defaults:
about 4–5 minutes on 2 shared cores, 1.5 of them L-BFGS). Writes nothing except the
optional ``--json`` file (compiled code goes to the normal semiactive cache).
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _common import log, machine_facts, table, write_json  # noqa: E402
from controllers import OutputLQR, Passive, Skyhook  # noqa: E402
from controllers.mpc import MPC, MPCSettings  # noqa: E402
from controllers.ride_cost import RideCost  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import (BoundError, clairvoyant_bound, damping_schedule, gain_fraction,  # noqa: E402
                 replay, ride_cost_of, simulate)

NAMED = ("lqr", "passive", "hard", "cold")
RANDOM_SEEDS = (0, 1)
LBFGS_MAX_ITER = 3000


def solve(road, car, args, start, hessian="exact"):
    """One bound; a row of numbers and the result (None if IPOPT failed)."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        b = clairvoyant_bound(road, car, duration=args.duration, dt=args.dt, start=start,
                              hessian=hessian,
                              max_iter=500 if hessian == "exact" else LBFGS_MAX_ITER)
    except BoundError as exc:
        return {"status": str(exc).split(": ")[-1], "total_s": time.perf_counter() - t0,
                "cpu_s": time.process_time() - c0}, None
    row = {"status": b.status, "iterations": b.info["iterations"],
           "solve_s": b.info["solve_seconds"], "total_s": time.perf_counter() - t0,
           "cpu_s": time.process_time() - c0, "objective": b.objective,
           "rms_body_acc": b.metrics["rms_body_acc"]}
    # the schedule run through simulate(): its cost is that of a feasible trajectory
    row["replayed"] = ride_cost_of(replay(b), b.cost, car)
    return row, b


def starts_for(road, car, args):
    """``{label: start}``: the named starts, the random schedules, the MPC-preview run's."""
    acts = car.default_actuators()
    n = int(round(args.duration / args.dt))
    out = {name: name for name in NAMED}
    for s in RANDOM_SEEDS:
        out[f"random (seed {s})"] = np.random.default_rng(s).uniform(
            acts[0].b_min, acts[0].b_max, (n, 1))
    run = simulate(road, car, MPC(MPCSettings(preview=True)), duration=args.duration,
                   dt=args.dt)
    out["MPC preview run"] = damping_schedule(run, car, acts)
    return out, run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--dt", type=float, default=2e-3)
    p.add_argument("--repeats", type=int, default=3,
                   help="exact-Hessian solves from the LQR start on the first road (median)")
    p.add_argument("--lbfgs-repeats", type=int, default=1)
    p.add_argument("--lbfgs-starts", nargs="+", default=["lqr"], choices=NAMED)
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args(argv)
    if args.repeats < 1 or args.lbfgs_repeats < 0:
        p.error("--repeats >= 1 and --lbfgs-repeats >= 0 required")
    wall = time.perf_counter()
    car, cost = QuarterCar(), RideCost()
    roads = [ISO8608Road("C", speed=20.0, seed=s) for s in args.seeds]
    log("warming the compiled-code cache")
    clairvoyant_bound(roads[0], car, duration=args.duration, dt=args.dt, max_iter=1000)

    multistart, best = {}, {}
    for road in roads:
        starts, mpc_run = starts_for(road, car, args)
        rows = {}
        for label, start in starts.items():
            log(f"{road.describe()}: start {label}")
            rows[label], b = solve(road, car, args, start)
            if b is not None and (road.seed not in best or b.objective < best[road.seed].objective):
                best[road.seed] = b
        rows["_mpc_run_cost"] = ride_cost_of(mpc_run, cost, car)
        multistart[road.seed] = rows

    first = roads[0]
    hess = {"exact": [multistart[first.seed]["lqr"]]}
    for i in range(1, args.repeats):
        log(f"exact Hessian, LQR start, repeat {i + 1}")
        hess["exact"].append(solve(first, car, args, "lqr")[0])
    for start in args.lbfgs_starts:
        for i in range(args.lbfgs_repeats):
            log(f"L-BFGS, {start} start, run {i + 1}")
            hess.setdefault(f"limited-memory/{start}", []).append(
                solve(first, car, args, start, "limited-memory")[0])

    # ----------------------------------------------------------------- report
    facts = machine_facts()
    n = int(round(args.duration / args.dt))
    print(f"\nClairvoyant bound from several starts: QuarterCar(), ISO 8608 C at 20 m/s, "
          f"{args.duration:g} s at dt = {args.dt:g} s ({n} samples, {5 * n} variables), "
          f"RideCost(), IPOPT exact Hessian, tol 1e-8")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    summary = {}
    for seed, rows in multistart.items():
        runs = {k: v for k, v in rows.items() if not k.startswith("_")}
        ok = {k: v for k, v in runs.items() if "objective" in v}
        print(f"\nroad seed {seed} (the MPC preview run itself costs {rows['_mpc_run_cost']:.4f})")
        j_best = min(v["objective"] for v in ok.values()) if ok else float("nan")
        table(("start", "objective", "vs best", "replayed cost", "RMS body acc [m/s²]",
               "iterations", "solve [s]", "call [s]", "status"),
              [(k, f"{v['objective']:.6f}", f"{v['objective'] / j_best - 1:+.1e}",
                f"{v['replayed']:.6f}", f"{v['rms_body_acc']:.5f}", v["iterations"],
                f"{v['solve_s']:.2f}", f"{v['total_s']:.2f}", v["status"])
               if "objective" in v else
               (k, "-", "-", "-", "-", "-", "-", f"{v['total_s']:.2f}", v["status"])
               for k, v in runs.items()])
        if ok:
            objs = {k: v["objective"] for k, v in ok.items()}
            lo, hi = min(objs, key=objs.get), max(objs, key=objs.get)
            spread = (objs[hi] - objs[lo]) / objs[lo]
            print(f"best {objs[lo]:.6f} ({lo}), worst {objs[hi]:.6f} ({hi}), spread "
                  f"(max − min)/best = {spread:.1e}; {len(ok)} of {len(runs)} starts solved")
            summary[seed] = {"best": objs[lo], "best_start": lo, "worst": objs[hi],
                             "worst_start": hi, "spread": spread, "solved": len(ok),
                             "starts": len(runs)}

    print(f"\nExact Hessian vs L-BFGS (road seed {first.seed}; medians)")
    rows = []
    for key, rs in hess.items():
        good = [r for r in rs if "objective" in r]
        med = (lambda k: statistics.median(r[k] for r in good)) if good else None
        label = key if "/" in key else "exact/lqr"
        if not good:
            rows.append((label, len(rs), rs[-1]["status"][:34], "-", "-", "-", "-", "-", "-"))
            continue
        j_ref = summary.get(first.seed, {}).get("best", float("nan"))
        rows.append((label, len(rs), rs[-1]["status"][:34], f"{med('iterations'):.0f}",
                     f"{med('solve_s'):.2f}", f"{med('cpu_s'):.2f}", f"{med('objective'):.6f}",
                     f"{med('objective') / j_ref - 1:+.1e}", f"{med('replayed'):.6f}"))
    table(("Hessian/start", "runs", "status", "iterations", "solve [s]", "CPU [s]",
           "objective", "vs best of all starts", "replayed cost"), rows)

    report = {"machine": facts, "args": vars(args), "multistart": multistart,
              "summary": summary, "hessian": hess}
    if first.seed in best:
        bound = best[first.seed]
        results = [simulate(first, car, c, duration=args.duration, dt=args.dt)
                   for c in (Passive(), OutputLQR(cost), Skyhook("continuous"), Skyhook("on-off"))]
        passive = results[0]
        j_p = ride_cost_of(passive, cost, car)
        print(f"\nThe best bound on road seed {first.seed} beside causal controllers "
              f"(ratio to passive in brackets; gain = (passive − controller)/(passive − bound))")
        rows, report["controllers"] = [], {}
        for r in results + [bound.result]:
            j = ride_cost_of(r, cost, car)
            g = gain_fraction(r, passive, bound, "cost")
            acc = r.metrics["rms_body_acc"]
            ratio = acc / passive.metrics["rms_body_acc"]
            rows.append((r.info["controller"], f"{acc:.4f} ({ratio:.3f})",
                         f"{j:.4g} ({j / j_p:.3f})", f"{g:.3f}"))
            report["controllers"][r.info["controller"]] = {"rms_body_acc": acc, "cost": j,
                                                           "gain_cost": g}
        table(("controller", "RMS body acc [m/s²]", "ride cost", "gain (cost)"), rows)
    total = time.perf_counter() - wall
    print(f"\ntotal wall time {total:.0f} s")
    if args.json:
        report["total_s"] = total
        write_json(args.json, report)
    return 0 if summary else 1


if __name__ == "__main__":
    sys.exit(main())
