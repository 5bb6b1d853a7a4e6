"""The preview MPC against the bound as the horizon and the blocks change, and four ways
of making the dissipative domain convex along a long horizon.

**Scenario.** Thesis quarter car, ISO 8608 class C at 20 m/s, seeds ``--seeds`` (default
0–2), ``--duration`` s (default 10) at dt = 1 ms; the bound ``clairvoyant_bound`` (LQR
start) at the same dt. Every MPC previews the road. Per configuration: the gain fractions
``(passive − MPC)/(passive − bound)`` in ride cost and RMS body acceleration (mean and
worst over the seeds), QP solves per step, fallbacks.

1. **horizon** N = 20 (unblocked, the previous default) … 2000 samples, 25–40 blocks;
2. **blocks** at N = 500: 5 … 60 decision variables;
3. **convexification** at N = 100, 300, 1000 (the backends of ``benchmarks/_convexify.py``
   beside ours):

   * *block mean* (ours, the default): each block's held force in the dissipative
     interval at its mean predicted velocity, the bounds from the previous plan;
   * *block mean, fixed point*: the same with up to 5 refinements (the bounds re-predicted
     from the new plan until it meets them);
   * *per-sample intersection*: the force in the interval at every predicted sample of
     its block;
   * *damping RTI*: the block's damping coefficient as the decision of the bilinear model
     linearised about the previous plan (one Gauss–Newton step per sample, a new QP
     Hessian every sample, DAQP).

Run: ``python benchmarks/bench_mpc_horizon.py [--seeds 0 1 2] [--duration S] [--json FILE]``
(about 15 minutes on 2 cores; needs numba and daqp). Writes nothing except the optional
``--json`` file.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _common import log, machine_facts, table, write_json  # noqa: E402
from _convexify import intersect_factory, rti_factory  # noqa: E402
from controllers import Passive  # noqa: E402
from controllers.mpc import MPC, MPCSettings  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import clairvoyant_bound, gain_fraction, simulate  # noqa: E402
from ocp.codegen.mpc import compiled_step_factory  # noqa: E402

DT = 1e-3
HORIZONS = ((20, 20), (50, 25), (100, 25), (200, 25), (300, 25), (500, 25), (1000, 30),
            (2000, 40))
BLOCKS = (5, 10, 15, 25, 40, 60)
CONVEX_HORIZONS = ((100, 25), (300, 25), (1000, 30))
METHODS = ("block mean (ours)", "block mean, fixed point", "per-sample intersection",
           "damping RTI")


def configurations():
    """``(section, label, settings, backend name)``."""
    out = [("horizon", f"N = {n}, {b} blocks", MPCSettings(horizon=n, blocks=b, preview=True),
            "compiled") for n, b in HORIZONS]
    out += [("blocks", f"N = 500, {b} blocks", MPCSettings(blocks=b, preview=True), "compiled")
            for b in BLOCKS]
    for n, b in CONVEX_HORIZONS:
        base = MPCSettings(horizon=n, blocks=b, preview=True)
        out += [("convexification", f"N = {n}: {m}",
                 MPCSettings(horizon=n, blocks=b, preview=True, refinements=5)
                 if m == METHODS[1] else base, m) for m in METHODS]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args(argv)
    wall = time.perf_counter()
    car, sim = QuarterCar(), dict(duration=args.duration, dt=DT)
    compiled = compiled_step_factory()
    roads = {s: ISO8608Road("C", speed=20.0, seed=s) for s in args.seeds}
    log("passive runs and bounds")
    passive = {s: simulate(r, car, Passive(), **sim) for s, r in roads.items()}
    bounds = {s: clairvoyant_bound(r, car, **sim) for s, r in roads.items()}
    results = {}
    for section, label, settings, backend in configurations():
        log(f"{section}: {label}")
        fc, fa, solves, fallbacks, step = [], [], [], 0, []
        for s, road in roads.items():
            mpc = MPC(settings)
            mpc.step_factory = {"per-sample intersection": intersect_factory(mpc, car, DT),
                                "damping RTI": rti_factory(mpc, car, DT)}.get(
                backend, compiled)
            r = simulate(road, car, mpc, **sim)
            fc.append(gain_fraction(r, passive[s], bounds[s], "cost"))
            fa.append(gain_fraction(r, passive[s], bounds[s], "rms_body_acc"))
            solves.append(r.info["qp_solves"] / r.t.size)
            fallbacks += r.info["fallbacks"]
            step.append(r.info["solve_time_median"])
        results[f"{section}: {label}"] = {"label": label, "section": section, "frac_cost": fc, "frac_acc": fa,
                          "solves_per_step": float(np.mean(solves)), "fallbacks": fallbacks,
                          "step_median_us": 1e6 * float(np.median(step)),
                          "variables": MPC(settings).settings.blocks, "backend": backend}
    facts = machine_facts()
    print("# The preview MPC: horizon, blocks, convexification\n")
    print(f"QuarterCar(), ISO C 20 m/s, seeds {args.seeds}, {args.duration:g} s at dt = 1 ms; "
          "gain fraction of the bound's (LQR start), mean (worst) over the seeds.")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    for section in ("horizon", "blocks", "convexification"):
        print(f"\n## {section}\n")
        table(("configuration", "variables", "cost fraction", "acc fraction", "QPs / step",
               "fallbacks", "step median [µs]"),
              [(r["label"], r["variables"], f"{np.mean(r['frac_cost']):.3f} ({min(r['frac_cost']):.3f})",
                f"{np.mean(r['frac_acc']):.3f} ({min(r['frac_acc']):.3f})",
                f"{r['solves_per_step']:.2f}", r["fallbacks"], f"{r['step_median_us']:.0f}")
               for r in results.values() if r["section"] == section])
    facts["wall_s"] = round(time.perf_counter() - wall, 1)
    print(f"\ntotal wall time {facts['wall_s']:.0f} s (step times: compiled step, except the "
          "two alternatives, which run in Python)")
    if args.json:
        write_json(args.json, {"machine": facts, "results": results,
                               "bounds": {s: b.objective for s, b in bounds.items()}})
    return 0


if __name__ == "__main__":
    sys.exit(main())
