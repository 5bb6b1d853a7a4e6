"""Fuzzy controller evaluations per second: ours (compiled smooth surface, exact Mamdani
in numpy) vs scikit-fuzzy's ``skfuzzy.control``.

The controller is ``FuzzySettings()`` (7 Gaussian sets per input, 49 rules of thesis
Table 6.1, 7 output sets, 2001-point output universe). Inputs are normalised pairs
``(xn, vn)`` drawn uniformly from ``[−1, 1]²`` (``numpy.random.default_rng(0)``); every
method sees the same pairs.

Timed (``time.perf_counter``, median of ``--repeats`` runs, gc collected before each, all
in this one process), reported as evaluations per second:

* **smooth, C, batch** — ``smooth_surface(s).map(N)`` compiled to C by
  ``ocp.codegen.build`` (content-hash cache), all N inputs in one call;
* **smooth, C, per call** — the compiled one-input ``fuzzy_surface`` called from Python
  once per input (what a Python-stepped loop pays);
* smooth, CasADi VM, batch — the same map in the virtual machine, for context;
* smooth, numpy, batch — ``smooth_surface_numpy`` vectorised, for context;
* **exact Mamdani, numpy, batch** — ``exact_mamdani`` vectorised (min/max inference,
  centroid on the refined 2001-point universe);
* **scikit-fuzzy, per input** — ``ControlSystemSimulation.compute()`` once per input,
  with its default result cache and a fresh simulation object per repeat so that no
  input is a cache hit (this is faster than ``cache=False``, which resets its state
  after every run: ~50 ms instead of ~30 ms per input here);
* **scikit-fuzzy, array mode** — one ``compute()`` with array inputs (its batch mode;
  it loops over the inputs in Python internally).

Ratios are evaluations per second over scikit-fuzzy's per-input rate. The run also checks
agreement: the exact Mamdani vs scikit-fuzzy on the inputs both computed (they differ
by scikit-fuzzy's linear interpolation of the input sets between universe points, ~1e-6;
on universe points they agree to round-off), and the compiled surface vs numpy.

Run: ``python benchmarks/bench_fuzzy.py [--n N] [--n-skfuzzy M] [--repeats R]
[--json FILE]`` (defaults N = 20000, M = 200, R = 5; about a minute). Needs
scikit-fuzzy and networkx (the ``test`` extra). Writes nothing except the optional
``--json`` file (compiled code goes to the normal semiactive cache).
"""
from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

from _common import log, machine_facts, timed, write_json
from controllers.fuzzy import (FuzzySettings, exact_mamdani, smooth_surface, to_skfuzzy,
                               smooth_surface_numpy)
from ocp.codegen import build


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20_000, help="inputs of the batch methods")
    ap.add_argument("--n-skfuzzy", type=int, default=200,
                    help="inputs of scikit-fuzzy and of the per-call loops")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", metavar="FILE", help="write the results to FILE as JSON")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=DeprecationWarning, module="skfuzzy")

    from skfuzzy.control import ControlSystemSimulation

    s = FuzzySettings()
    rng = np.random.default_rng(0)
    n, m = args.n, args.n_skfuzzy
    xn, vn = rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)
    xs, vs = xn[:m], vn[:m]  # the subset the slow methods see

    log("building the compiled surface …")
    surface = smooth_surface(s)
    batch_c = build(surface.map(n), backend="c").function
    single_c = build(surface, backend="c").function
    batch_vm = surface.map(n)
    system = to_skfuzzy(s)

    def per_call_c():
        return [float(single_c(a, b)) for a, b in zip(xs, vs)]

    def skf_per_input():
        sim = ControlSystemSimulation(system)  # fresh: no cache hits across repeats
        out = np.empty(m)
        for i in range(m):
            sim.input["x"], sim.input["v"] = xs[i], vs[i]
            sim.compute()
            out[i] = sim.output["f"]
        return out

    def skf_array():
        sim = ControlSystemSimulation(system)
        sim.input["x"], sim.input["v"] = xs, vs
        sim.compute()
        return np.asarray(sim.output["f"], dtype=float)

    tasks = [
        ("smooth, C, batch", n, lambda: np.array(batch_c(xn[None], vn[None])).reshape(-1)),
        ("smooth, C, per call", m, per_call_c),
        ("smooth, CasADi VM, batch", n, lambda: np.array(batch_vm(xn[None], vn[None])).reshape(-1)),
        ("smooth, numpy, batch", n, lambda: smooth_surface_numpy(s, xn, vn)),
        ("exact Mamdani, numpy, batch", n, lambda: exact_mamdani(s, xn, vn)),
        ("scikit-fuzzy, per input", m, skf_per_input),
        ("scikit-fuzzy, array mode", m, skf_array),
    ]
    results, outputs = {}, {}
    for name, count, fn in tasks:
        log(f"timing {name} ({count} inputs × {args.repeats}) …")
        seconds, _, out = timed(fn, args.repeats)
        results[name] = {"inputs": count, "median_s": seconds, "evals_per_s": count / seconds}
        outputs[name] = np.asarray(out, dtype=float)

    base = results["scikit-fuzzy, per input"]["evals_per_s"]
    exact = results["exact Mamdani, numpy, batch"]["evals_per_s"]
    agreement = {
        "exact_vs_skfuzzy_per_input": float(np.max(np.abs(
            outputs["exact Mamdani, numpy, batch"][:m] - outputs["scikit-fuzzy, per input"]))),
        "exact_vs_skfuzzy_array": float(np.max(np.abs(
            outputs["exact Mamdani, numpy, batch"][:m] - outputs["scikit-fuzzy, array mode"]))),
        "compiled_vs_numpy_smooth": float(np.max(np.abs(
            outputs["smooth, C, batch"] - outputs["smooth, numpy, batch"]))),
        "smooth_vs_exact_max": float(np.max(np.abs(
            outputs["smooth, numpy, batch"] - outputs["exact Mamdani, numpy, batch"]))),
    }
    facts = machine_facts()

    print("\nFuzzy controller evaluations per second (median of "
          f"{args.repeats}; FuzzySettings(), 49 rules, 2001-point universe)")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    print(f"{'method':30s} {'inputs':>7s} {'median':>11s} {'evals/s':>12s} "
          f"{'× skfuzzy':>11s} {'× exact':>9s}")
    for name, r in results.items():
        print(f"{name:30s} {r['inputs']:7d} {r['median_s'] * 1e3:9.3f} ms "
              f"{r['evals_per_s']:12.4g} {r['evals_per_s'] / base:11.4g} "
              f"{r['evals_per_s'] / exact:9.3g}")
    print("agreement (max |Δ|): " + ", ".join(f"{k} {v:.2e}" for k, v in agreement.items()))
    if args.json:
        write_json(args.json, {"machine": facts, "results": results, "agreement": agreement})
    return 0


if __name__ == "__main__":
    sys.exit(main())
