"""MPC: the same recorded QPs solved by OSQP's Python call, inside our MPC step, and by
DAQP; do-mpc (IPOPT) beside them as the NLP peer of a different problem.

**Scenario.** Thesis quarter car ``QuarterCar()`` with its default semi-active damper
(b = 0 … 4000 N·s/m), ISO 8608 class C at 20 m/s (seed 0), dt = 1 ms, 2 s (2 000 steps),
``MPC(MPCSettings(horizon=N))`` for N = 20 and 80 (road held over the horizon, one
refinement, OSQP eps 1e-4 in kN, warm-started).

**The recorded QPs.** One run per N with :class:`_qp.RecordingMPC` keeps every QP the
MPC solves (``min ½UᵀHU + qᵀU, l ≤ U ≤ u``, ``N`` forces, ``H`` fixed, 1–2 per step) with
its warm start. Then, on exactly those QPs:

* **OSQP, Python call** — a fresh ``osqp.OSQP`` set up as the MPC sets it up (same
  eps, max_iter, rho adaptation, no polishing), ``update(q, l, u)``, ``warm_start(x)``,
  ``solve()`` per QP, timed around those three calls; OSQP's own C ``solve_time`` too;
* **OSQP at matched accuracy** — the same with eps 1e-9 (max_iter 1e5), so that its
  solution is as exact as DAQP's; also the reference for the agreement figures;
* **DAQP** (``daqp.Model``: dense active set for small QPs, made for MPC) — set up once
  with ``H`` and the box, ``update(f, bupper, blower)`` + ``solve()`` per QP, the
  previous active set as its warm start. An active-set solution is exact up to
  round-off, so "same tolerance" is OSQP at eps 1e-9, not 1e-4;
* **OSQP inside our MPC step** — ``MPC.step`` as ``simulate`` calls it (its own
  ``solve_times``: linear term, bounds, 1–2 OSQP solves, velocity refinement), from
  separate uninstrumented runs of the same deterministic loop.

Per step, the QP solvers' times are summed over that step's QPs, so they compare with
the whole step. Agreement: ``max |ΔU|`` [kN] against OSQP eps 1e-9; the replayed OSQP
eps 1e-4 against what the MPC got in the run.

**do-mpc** (``benchmarks/_dompc.py``) solves a *different* problem: the dissipative
domain as two bilinear NLP constraints per stage, IPOPT/MUMPS. It runs ``--dompc-steps``
steps (default 200) or ``--dompc-budget`` seconds per N, whichever comes first, in
closed loop on our compiled plant. Its ratio to our step is time for time, not for the
same problem.

All figures are medians (and p99) of this run; ratios are between figures measured here.

Run: ``python benchmarks/bench_mpc.py [--repeats N] [--dompc-steps S] [--dompc-budget SEC]
[--soft] [--json FILE]`` (defaults 5, 200, 30; about 3 minutes on 2 cores). Needs do-mpc
and daqp (the ``benchmarks`` extra). Writes nothing except the optional ``--json`` file.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import gc  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import osqp  # noqa: E402

from _common import log, machine_facts, table, write_json  # noqa: E402
from _dompc import import_do_mpc, run_dompc  # noqa: E402
from _qp import RecordingMPC, objective, replay_daqp, replay_osqp  # noqa: E402
from controllers.mpc import MPC, MPCSettings  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import simulate  # noqa: E402
from ocp.codegen import build  # noqa: E402
from ocp.integrators import get_integrator  # noqa: E402
from ocp.sim.assembly import plant_function  # noqa: E402

HORIZONS = (20, 80)
DT, DURATION = 1e-3, 2.0
TIGHT = dict(eps_abs=1e-9, eps_rel=1e-9, max_iter=100_000)


def road():
    return ISO8608Road("C", speed=20.0, seed=0)


def stats(seconds) -> dict:
    t = np.asarray(seconds, dtype=float) * 1e6
    return {"n": int(t.size), "median_us": float(np.median(t)),
            "p99_us": float(np.percentile(t, 99)), "max_us": float(t.max())}


def per_step(qps, seconds) -> np.ndarray:
    """Sum of the QP times of each step."""
    steps = np.array([qp.step for qp in qps])
    return np.bincount(steps, weights=np.asarray(seconds, dtype=float))[np.unique(steps)]


def record(n: int) -> RecordingMPC:
    ctrl = RecordingMPC(MPCSettings(horizon=n))
    simulate(road(), QuarterCar(), ctrl, duration=DURATION, dt=DT)
    return ctrl


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="passes of every method per N")
    ap.add_argument("--dompc-steps", type=int, default=200,
                    help="closed-loop steps of do-mpc per N (default 200)")
    ap.add_argument("--dompc-budget", type=float, default=30.0,
                    help="stop a do-mpc run after this many seconds of solves (default 30)")
    ap.add_argument("--soft", action="store_true", help="soft dissipative constraints in do-mpc")
    ap.add_argument("--json", metavar="FILE", help="also write every number to FILE")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.dompc_steps < 2 or args.dompc_budget <= 0:
        ap.error("--repeats >= 1, --dompc-steps >= 2 and --dompc-budget > 0 required")
    wall0 = time.perf_counter()
    import daqp  # noqa: F401  (fail early if the benchmarks extra is missing)

    log("recording the QPs (one instrumented run per N) …")
    rec = {n: record(n) for n in HORIZONS}
    times = {n: {"step": [], "osqp": [], "osqp_c": [], "tight": [], "daqp": [], "daqp_c": []}
             for n in HORIZONS}
    last = {}
    for r in range(args.repeats):
        for n in HORIZONS:
            log(f"pass {r + 1}/{args.repeats}, N = {n}")
            c = rec[n]
            ctrl = MPC(MPCSettings(horizon=n))
            gc.collect()
            res = simulate(road(), QuarterCar(), ctrl, duration=DURATION, dt=DT)
            times[n]["step"].append(np.array(ctrl.solve_times))
            for key, fn in (("osqp", lambda: replay_osqp(c.H, c.qps, c.osqp_settings)),
                            ("daqp", lambda: replay_daqp(c.H, c.qps))):
                gc.collect()
                out = fn()
                times[n][key].append(out["wall"])
                times[n][key + "_c"].append(out["inner"])
                last[n, key] = out
            if r < min(args.repeats, 3):  # the slow, tight OSQP: at most 3 passes
                gc.collect()
                out = replay_osqp(c.H, c.qps, {**c.osqp_settings, **TIGHT})
                times[n]["tight"].append(out["wall"])
                last[n, "tight"] = out
            last[n, "result"] = res

    # do-mpc on our compiled plant, same road samples and initial state as simulate
    car = QuarterCar()
    n_full = int(round(DURATION / DT))
    w = np.array(road().samples(DT, n_full))
    x0 = car.equilibrium(w[0])
    plant = build(plant_function(car, car.default_actuators(), get_integrator("zoh"), DT)).function
    dompc = {}
    for n in HORIZONS:
        log(f"do-mpc: N = {n}, up to {args.dompc_steps} steps / {args.dompc_budget:g} s")
        try:
            dompc[n] = run_dompc(n, min(args.dompc_steps, n_full), args.dompc_budget, args.soft,
                                 plant, w, x0, DT)
        except Exception as exc:  # report, do not hide, a peer that fails to run
            dompc[n] = {"error": f"{type(exc).__name__}: {exc}"}

    # ----------------------------------------------------------------- report
    facts = {**machine_facts(), "osqp": getattr(osqp, "__version__", "?"),
             "daqp": _version("daqp"), "do_mpc": import_do_mpc().__version__}
    print("# MPC: the same recorded QPs, three ways, and do-mpc\n")
    print(f"QuarterCar(), {road().describe()}, dt = 1 ms, {n_full} steps, road held over the "
          f"horizon; {args.repeats} passes of every method (do-mpc: one run). Medians, p99.")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    report = {}
    for n in HORIZONS:
        c, t = rec[n], times[n]
        qps = c.qps
        ref = last[n, "tight"]["x"]
        dx = lambda xs: float(max(np.max(np.abs(a - b)) for a, b in zip(xs, ref)))  # noqa: E731
        gap = [(objective(c.H, q, a) - objective(c.H, q, b)) / max(abs(objective(c.H, q, b)),
                                                                     1e-12)
               for q, a, b in zip(qps, last[n, "osqp"]["x"], ref)]
        per_qp = {"OSQP Python call (eps 1e-4, as the MPC)": np.concatenate(t["osqp"]),
                  "  of which OSQP's C solve_time": np.concatenate(t["osqp_c"]),
                  "OSQP Python call (eps 1e-9, matched accuracy)": np.concatenate(t["tight"]),
                  "DAQP Model.update + solve": np.concatenate(t["daqp"]),
                  "  of which DAQP's solve_time": np.concatenate(t["daqp_c"])}
        steps = {"ours: MPC.step (OSQP inside, the whole step)": np.concatenate(t["step"]),
                 "OSQP Python call eps 1e-4, summed per step": np.concatenate(
                     [per_step(qps, s) for s in t["osqp"]]),
                 "OSQP Python call eps 1e-9, summed per step": np.concatenate(
                     [per_step(qps, s) for s in t["tight"]]),
                 "DAQP, summed per step": np.concatenate([per_step(qps, s) for s in t["daqp"]])}
        sq, ss = {k: stats(v) for k, v in per_qp.items()}, {k: stats(v) for k, v in steps.items()}
        daqp_med = sq["DAQP Model.update + solve"]["median_us"]
        daqp_step = ss["DAQP, summed per step"]["median_us"]
        agree = {
            "OSQP replay vs the run (kN)": float(max(np.max(np.abs(q.x - x)) for q, x in
                                                     zip(qps, last[n, "osqp"]["x"]))),
            "OSQP eps 1e-4 vs eps 1e-9 (kN)": dx(last[n, "osqp"]["x"]),
            "DAQP vs OSQP eps 1e-9 (kN)": dx(last[n, "daqp"]["x"]),
            "OSQP eps 1e-4 relative objective gap, median": float(np.median(gap)),
        }
        it = {k: float(np.median(last[n, k]["iterations"])) for k in ("osqp", "tight", "daqp")}
        bad = {k: int(sum(s != "solved" for s in last[n, k]["status"]))
               for k in ("osqp", "tight", "daqp")}
        res = last[n, "result"]
        print(f"\n## N = {n}: {len(qps)} QPs in {n_full} steps ({len(qps) / n_full:.2f} per "
              f"step), {n} variables; fallbacks {res.info['fallbacks']}; RMS body acc "
              f"{res.metrics['rms_body_acc']:.4f} m/s²\n")
        table(("per QP", "QPs timed", "median [µs]", "p99 [µs]", "/ DAQP (median)"),
              [(k, v["n"], f"{v['median_us']:.1f}", f"{v['p99_us']:.1f}",
                f"{v['median_us'] / daqp_med:.1f}") for k, v in sq.items()])
        print()
        rows = [(k, v["n"], f"{v['median_us']:.1f}", f"{v['p99_us']:.1f}",
                 f"{v['median_us'] / daqp_step:.1f}") for k, v in ss.items()]
        d = dompc[n]
        if "error" in d:
            rows.append(("do-mpc (IPOPT, different problem)", 0, "FAILED", d["error"][:60], ""))
        else:
            rows.append((f"do-mpc (IPOPT, different problem), {d['failures']} failed solves",
                         d["steps"], f"{d['median_us']:.0f}", f"{d['p99_us']:.0f}",
                         f"{d['median_us'] / daqp_step:.0f}"))
        table(("per step", "steps timed", "median [µs]", "p99 [µs]", "/ DAQP per step"), rows)
        print("\nmedian iterations per QP: " + ", ".join(f"{k} {v:g}" for k, v in it.items())
              + "; not solved: " + ", ".join(f"{k} {v}" for k, v in bad.items()))
        print("agreement: " + ", ".join(f"{k} {v:.1e}" for k, v in agree.items()))
        step = ss["ours: MPC.step (OSQP inside, the whole step)"]["median_us"]
        osqp_med = sq["OSQP Python call (eps 1e-4, as the MPC)"]["median_us"]
        rest = step - ss["OSQP Python call eps 1e-4, summed per step"]["median_us"]
        print(f"=> WHERE WE ARE SLOWER: DAQP solves these QPs {osqp_med / daqp_med:.1f}× faster "
              f"than OSQP at our eps 1e-4 (and exactly); our whole step takes "
              f"{step / daqp_step:.1f}× DAQP's solves per step. The rest of our step (step "
              f"minus its OSQP calls, medians) is ≈ {rest:.0f} µs of numpy work.")
        if "error" not in d:
            print(f"   do-mpc (NLP with bilinear constraints, a different problem): "
                  f"{d['median_us'] / step:.0f}× our step (median), setup {d['setup_s']:.1f} s, "
                  f"IPOPT iterations median {d['iters_median']:.0f} (max {d['iters_max']}), "
                  f"window RMS body acc {d['rms_body_acc']:.4f} vs ours "
                  f"{np.sqrt(np.mean(res.outputs['body_acc'][:d['steps']] ** 2)):.4f} m/s².")
        report[n] = {"per_qp": sq, "per_step": ss, "agreement": agree, "iterations": it,
                     "not_solved": bad, "qps": len(qps), "do_mpc": d}
    facts["wall_s"] = round(time.perf_counter() - wall0, 1)
    print(f"\ntotal wall time {facts['wall_s']:.0f} s")
    if args.json:
        write_json(args.json, {"machine": facts, "results": report, "soft": args.soft})
    return 0


def _version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(name)
    except PackageNotFoundError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
