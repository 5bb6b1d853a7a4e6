"""MPC: our compiled step beside the Python-driven OSQP step and DAQP on the same QPs;
do-mpc (IPOPT) beside them as the NLP peer of a different problem.

**Scenario.** Thesis quarter car ``QuarterCar()`` with its default semi-active damper
(b = 0 … 4000 N·s/m), ISO 8608 class C at 20 m/s (seed 0), dt = 1 ms, 2 s (2 000 steps),
three MPCs:

* ``preview`` — the default of ``mpc-preview``: ``MPCSettings(preview=True)``, N = 500
  samples in 25 blocks (25 variables), the road previewed;
* ``ISO road`` — the default of ``mpc``: ``MPCSettings(road_model=ISORoadModel())``, the
  road predicted by its shaping filter;
* ``N = 20`` — the MPC before blocking: ``MPCSettings(horizon=20, preview=True)``.

**Per step, in one run, interleaved repeats** (``--repeats``, default 7):

* **compiled step** — ``MPC.step`` with ``ocp.codegen.mpc.compiled_step_factory()`` (the
  whole step in C: OSQP's generated solver and our driver), as ``simulate`` calls it,
  timed around ``MPC.step``; and the C driver's own clock inside it;
* **Python-driven OSQP step** — ``MPC.step`` on the reference ``OSQPStep`` (numpy + OSQP's
  Python interface), the same QPs;
* **the recorded QPs replayed** (``benchmarks/_qp.py``): OSQP's Python call
  (``update`` + ``warm_start`` + ``solve``, as in the step, eps 1e-4), OSQP at eps 1e-9
  (matched accuracy: an active-set solution is exact), and **DAQP** (``daqp.Model``:
  dense active set, warm-started by its previous active set), each summed per step, with
  the solvers' own ``solve_time`` (their C time without the Python call).

Agreement: the compiled step's forces against the reference's on the same states
(``max |Δu|`` [N]); DAQP against OSQP at eps 1e-9 (``max |ΔU|``, QP units). do-mpc
(``benchmarks/_dompc.py``, the dissipative domain as two bilinear NLP constraints per stage,
IPOPT/MUMPS) runs ``--dompc-steps`` steps (default 200, 0 skips it) at N = 20 only.

All figures are medians (and p99) of this run; ratios are between figures measured here.

Run: ``python benchmarks/bench_mpc.py [--repeats N] [--dompc-steps S] [--dompc-budget SEC]
[--json FILE]`` (about 3 minutes on 2 cores). Needs daqp (and do-mpc unless
``--dompc-steps 0``: the ``benchmarks`` extra). Writes nothing except the optional
``--json`` file (the compiled step goes to the semiactive cache).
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
from _qp import RecordingMPC, replay_daqp, replay_osqp  # noqa: E402
from controllers.mpc import MPC, MPCSettings  # noqa: E402
from controllers.road_model import ISORoadModel  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import simulate  # noqa: E402
from ocp.codegen.mpc import compiled_step_factory  # noqa: E402

CONFIGS = {"preview": MPCSettings(preview=True),
           "ISO road": MPCSettings(road_model=ISORoadModel()),
           "N = 20": MPCSettings(horizon=20, preview=True)}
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


def drive(ctrl, car, states, w):
    """``ctrl`` started and stepped through the given states (the reference run's): its
    forces, the wall time of every ``MPC.step`` and, for the compiled step, its C clock."""
    ctrl.start(car, DT, car.default_actuators(), w)
    u, inner = np.empty((len(states), car.nu)), []
    c_clock = hasattr(ctrl.backend, "seconds")
    gc.collect()
    for k, x in enumerate(states):
        u[k] = ctrl.step(k, x, w[k])
        if c_clock:
            inner.append(ctrl.backend.seconds)
    return u, np.array(ctrl.solve_times), np.array(inner)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="passes of every method")
    ap.add_argument("--dompc-steps", type=int, default=200,
                    help="closed-loop steps of do-mpc at N = 20 (default 200; 0 skips it)")
    ap.add_argument("--dompc-budget", type=float, default=30.0,
                    help="stop a do-mpc run after this many seconds of solves (default 30)")
    ap.add_argument("--json", metavar="FILE", help="also write every number to FILE")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.dompc_steps < 0 or args.dompc_budget <= 0:
        ap.error("--repeats >= 1, --dompc-steps >= 0 and --dompc-budget > 0 required")
    wall0 = time.perf_counter()
    import daqp  # noqa: F401  (fail early if the benchmarks extra is missing)

    car, n_full = QuarterCar(), int(round(DURATION / DT))
    w = road().samples(DT, n_full)
    factory = compiled_step_factory()
    log("recording the QPs (one reference run per configuration) and compiling the steps …")
    rec, runs = {}, {}
    for name, s in CONFIGS.items():
        rec[name] = RecordingMPC(s)
        runs[name] = simulate(road(), car, rec[name], duration=DURATION, dt=DT)
        drive(MPC(s, factory), car, runs[name].x[:2], w)  # build (or load) the library
    keys = ("compiled", "compiled_c", "python", "osqp", "osqp_c", "tight", "daqp", "daqp_c")
    times = {n: {k: [] for k in keys} for n in CONFIGS}
    last = {}
    for r in range(args.repeats):
        for name, s in CONFIGS.items():
            log(f"pass {r + 1}/{args.repeats}: {name}")
            states, c = runs[name].x, rec[name]
            u_c, t_c, t_inner = drive(MPC(s, factory), car, states, w)
            u_p, t_p, _ = drive(MPC(s), car, states, w)
            times[name]["compiled"].append(t_c)
            times[name]["compiled_c"].append(t_inner)
            times[name]["python"].append(t_p)
            last[name, "du"] = float(np.max(np.abs(u_c - u_p)))
            for key, fn in (("osqp", lambda: replay_osqp(c.H, c.qps, c.osqp_settings)),
                            ("daqp", lambda: replay_daqp(c.H, c.qps))):
                gc.collect()
                out = fn()
                times[name][key].append(per_step(c.qps, out["wall"]))
                times[name][key + "_c"].append(per_step(c.qps, out["inner"]))
                last[name, key] = out
            if r < min(args.repeats, 3):  # the slow, tight OSQP: at most 3 passes
                gc.collect()
                out = replay_osqp(c.H, c.qps, {**c.osqp_settings, **TIGHT})
                times[name]["tight"].append(per_step(c.qps, out["wall"]))
                last[name, "tight"] = out

    dompc = None
    if args.dompc_steps:
        from _dompc import import_do_mpc, run_dompc
        from ocp.codegen import build
        from ocp.integrators import get_integrator
        from ocp.sim.assembly import plant_function
        plant = build(plant_function(car, car.default_actuators(), get_integrator("zoh"),
                                     DT)).function
        log(f"do-mpc: N = 20, up to {args.dompc_steps} steps / {args.dompc_budget:g} s")
        try:
            dompc = run_dompc(20, min(args.dompc_steps, n_full), args.dompc_budget, False,
                              plant, np.array(w), car.equilibrium(w[0]), DT)
            dompc["version"] = import_do_mpc().__version__
        except Exception as exc:  # report, do not hide, a peer that fails to run
            dompc = {"error": f"{type(exc).__name__}: {exc}"}

    # ----------------------------------------------------------------- report
    facts = {**machine_facts(), "osqp": getattr(osqp, "__version__", "?"),
             "daqp": _version("daqp")}
    print("# MPC: the compiled step, the Python-driven OSQP step and DAQP on the same QPs\n")
    print(f"QuarterCar(), {road().describe()}, dt = 1 ms, {n_full} steps; {args.repeats} "
          "interleaved passes of every method. Medians, p99 over all steps of all passes.")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    report = {}
    for name, s in CONFIGS.items():
        c, t = rec[name], times[name]
        res = runs[name]
        st = {k: stats(np.concatenate(v)) for k, v in t.items()}
        ref = last[name, "tight"]["x"]
        agree = {"compiled vs Python step, max |du| [N]": last[name, "du"],
                 "DAQP vs OSQP eps 1e-9, max |dU|": float(max(
                     np.max(np.abs(a - b)) for a, b in zip(last[name, "daqp"]["x"], ref))),
                 "OSQP eps 1e-4 vs eps 1e-9, max |dU|": float(max(
                     np.max(np.abs(a - b)) for a, b in zip(last[name, "osqp"]["x"], ref)))}
        it = {k: float(np.median(last[name, k]["iterations"])) for k in ("osqp", "tight", "daqp")}
        label = MPC(s).label
        print(f"\n## {name}: {label}, {c.problem.nz} variables, {len(c.qps)} QPs "
              f"({len(c.qps) / n_full:.2f} per step); fallbacks {res.info['fallbacks']}; "
              f"RMS body acc {res.metrics['rms_body_acc']:.4f} m/s²\n")
        daqp_med = st["daqp"]["median_us"]
        names = {"compiled": "compiled step: MPC.step (C driver + OSQP codegen, via ctypes)",
                 "compiled_c": "  of which the C call itself (its own clock)",
                 "python": "Python-driven OSQP step: MPC.step (numpy + OSQP Python)",
                 "osqp": "OSQP Python call eps 1e-4 on the recorded QPs, per step",
                 "osqp_c": "  of which OSQP's own solve_time",
                 "tight": "OSQP Python call eps 1e-9 (matched accuracy), per step",
                 "daqp": "DAQP Model.update + solve on the recorded QPs, per step",
                 "daqp_c": "  of which DAQP's own solve_time"}
        table(("per step", "steps timed", "median [µs]", "p99 [µs]", "/ DAQP (median)"),
              [(names[k], v["n"], f"{v['median_us']:.1f}", f"{v['p99_us']:.1f}",
                f"{v['median_us'] / daqp_med:.1f}") for k, v in st.items()])
        print("\nmedian iterations per QP: " + ", ".join(f"{k} {v:g}" for k, v in it.items()))
        print("agreement: " + ", ".join(f"{k} {v:.1e}" for k, v in agree.items()))
        report[name] = {"label": label, "per_step": st, "agreement": agree, "iterations": it,
                        "qps": len(c.qps), "variables": c.problem.nz}
    if dompc is not None:
        n20 = report["N = 20"]["per_step"]["compiled"]["median_us"]
        if "error" in dompc:
            print(f"\ndo-mpc (N = 20): FAILED {dompc['error'][:200]}")
        else:
            print(f"\ndo-mpc {dompc['version']} (N = 20, IPOPT, bilinear constraints: a "
                  f"different problem): {dompc['steps']} steps, median {dompc['median_us']:.0f} "
                  f"µs (p99 {dompc['p99_us']:.0f}), {dompc['median_us'] / n20:.0f}× our "
                  f"compiled step at N = 20; {dompc['failures']} failed solves, setup "
                  f"{dompc['setup_s']:.1f} s")
        report["do_mpc"] = dompc
    facts["wall_s"] = round(time.perf_counter() - wall0, 1)
    print(f"\ntotal wall time {facts['wall_s']:.0f} s")
    if args.json:
        write_json(args.json, {"machine": facts, "results": report})
    return 0


def _version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(name)
    except PackageNotFoundError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
