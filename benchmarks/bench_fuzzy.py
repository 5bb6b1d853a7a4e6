"""Fuzzy controller evaluations per second: our exact Mamdani (numpy, batched) vs
scikit-fuzzy's array paths on the same grid of inputs — the like-for-like pair — beside
our smooth surface (compiled CasADi), which is a DIFFERENT function.

The controller is ``FuzzySettings()`` (7 Gaussian sets per input, 49 rules of thesis
Table 6.1, 7 output sets, 2001-point output universe). Inputs: the ``--grid`` × ``--grid``
grid of normalised pairs ``(xn, vn)`` on ``[−1, 1]²`` (default 31 × 31 = 961); every
method sees the same pairs.

What each method computes:

* **Mamdani** (min for AND, min implication, max aggregation, centroid):
  * ours ``exact_mamdani`` — numpy, all inputs at once;
  * scikit-fuzzy ``ControlSystemSimulation`` with array inputs — its array mode
    (fuzzification and rules vectorised; the centroid per input in Python, on the
    universe refined at each clipped set's cut, as ours);
  * scikit-fuzzy low-level API, vectorised by hand — ``interp_membership`` on the input
    arrays, ``np.fmin``/``np.fmax`` over all inputs at once, ``skfuzzy.defuzz(...,
    "centroid")`` per input (its centroid is 1-D) on the unrefined universe, so it
    differs from the two above by the refinement;
  * scikit-fuzzy ``compute()`` once per input — the way its documentation calls it
    (context; a fresh simulation per repeat so that no input is a cache hit).
* **Smooth surface** (product t-norm, weighted average of the output centres; what
  ``FuzzyController`` compiles into the loop; NOT the Mamdani function — it deviates
  from it by up to ~0.23): ``smooth_surface(s).map(N)`` compiled to C (one batched
  call), the compiled one-input function called from Python per input, the CasADi VM
  batched, and numpy. Its throughput is measured on the grid and on ``--n`` random
  inputs.

Timed with ``time.perf_counter``, median of ``--repeats`` (gc collected before each),
round robin. The ratios that compare like with like are Mamdani vs Mamdani; the smooth
surface's ratio to the Mamdani reference is printed as what the loop gains by not
running Mamdani, not as a speed-up of the same computation.

Run: ``python benchmarks/bench_fuzzy.py [--grid G] [--n N] [--repeats R] [--json FILE]``
(defaults G = 31, N = 20000, R = 3; about 1 minute). Needs scikit-fuzzy and networkx
(the ``test`` extra). Writes nothing except the optional ``--json`` file.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from _common import interleaved, log, machine_facts, table, write_json  # noqa: E402
from controllers.fuzzy import (RULES, FuzzySettings, exact_mamdani,  # noqa: E402
                               smooth_surface, smooth_surface_numpy, to_skfuzzy)
from ocp.codegen import build  # noqa: E402

MAMDANI_REF = "ours: exact Mamdani, numpy batch"


def skfuzzy_lowlevel(s: FuzzySettings):
    """scikit-fuzzy's low-level API (``interp_membership``, ``fmin``/``fmax``, ``defuzz``)
    vectorised over the inputs: ``f(xn, vn) -> y``."""
    import skfuzzy as fuzz

    u = np.linspace(-1.0, 1.0, s.universe_points)
    mf_in = [fuzz.gaussmf(u, c, s.input_sigma) for c in s.input_centres]
    mf_out = np.array([fuzz.gaussmf(u, c, s.output_sigma) for c in s.output_centres])

    def f(xn, vn):
        mx = [fuzz.interp_membership(u, m, xn) for m in mf_in]  # each (n,)
        mv = [fuzz.interp_membership(u, m, vn) for m in mf_in]
        cut = np.zeros((7, xn.size))
        for i in range(7):
            for j in range(7):
                k = RULES[i][j] + 3
                cut[k] = np.fmax(cut[k], np.fmin(mx[i], mv[j]))  # AND = min, OR = max
        agg = np.max(np.fmin(cut[:, :, None], mf_out[:, None, :]), axis=0)  # (n, M)
        return np.array([fuzz.defuzz(u, a, "centroid") for a in agg])

    return f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grid", type=int, default=31, help="grid points per input (default 31)")
    ap.add_argument("--n", type=int, default=20_000, help="random inputs of the smooth batch")
    ap.add_argument("--n-per-input", type=int, default=200,
                    help="inputs of the per-input loops (a subset of the grid)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", metavar="FILE", help="write the results to FILE as JSON")
    args = ap.parse_args(argv)
    if min(args.grid, args.n, args.n_per_input, args.repeats) < 1:
        ap.error("--grid, --n, --n-per-input and --repeats must be >= 1")
    warnings.filterwarnings("ignore", category=DeprecationWarning, module="skfuzzy")
    from skfuzzy.control import ControlSystemSimulation

    s = FuzzySettings()
    g = np.linspace(-1.0, 1.0, args.grid)
    X, V = np.meshgrid(g, g, indexing="ij")
    xg, vg = X.ravel(), V.ravel()
    ng = xg.size
    m = min(args.n_per_input, ng)
    pick = np.random.default_rng(0).choice(ng, m, replace=False)
    xs, vs = xg[pick], vg[pick]
    rng = np.random.default_rng(0)
    xr, vr = rng.uniform(-1.0, 1.0, args.n), rng.uniform(-1.0, 1.0, args.n)

    log("building the compiled surface …")
    surface = smooth_surface(s)
    grid_c = build(surface.map(ng), backend="c").function
    rand_c = build(surface.map(args.n), backend="c").function
    single_c = build(surface, backend="c").function
    grid_vm = surface.map(ng)
    system = to_skfuzzy(s)
    lowlevel = skfuzzy_lowlevel(s)

    def skf_array():
        sim = ControlSystemSimulation(system)
        sim.input["x"], sim.input["v"] = xg, vg
        sim.compute()
        return np.asarray(sim.output["f"], dtype=float)

    def skf_per_input():
        sim = ControlSystemSimulation(system)  # fresh: no cache hits across repeats
        out = np.empty(m)
        for i in range(m):
            sim.input["x"], sim.input["v"] = xs[i], vs[i]
            sim.compute()
            out[i] = sim.output["f"]
        return out

    # (name, inputs, function, what it computes)
    methods = [
        (MAMDANI_REF, ng, lambda: exact_mamdani(s, xg, vg), "Mamdani"),
        ("scikit-fuzzy: ControlSystemSimulation, array inputs", ng, skf_array, "Mamdani"),
        ("scikit-fuzzy: low-level API vectorised, defuzz per input", ng,
         lambda: lowlevel(xg, vg), "Mamdani (centroid on the unrefined universe)"),
        ("scikit-fuzzy: compute() per input (context)", m, skf_per_input, "Mamdani"),
        ("ours: smooth surface, compiled C, batch (grid)", ng,
         lambda: np.array(grid_c(xg[None], vg[None])).reshape(-1), "smooth surface"),
        (f"ours: smooth surface, compiled C, batch ({args.n} random)", args.n,
         lambda: np.array(rand_c(xr[None], vr[None])).reshape(-1), "smooth surface"),
        ("ours: smooth surface, compiled C, per call from Python", m,
         lambda: np.array([float(single_c(a, b)) for a, b in zip(xs, vs)]), "smooth surface"),
        ("ours: smooth surface, CasADi VM, batch (grid)", ng,
         lambda: np.array(grid_vm(xg[None], vg[None])).reshape(-1), "smooth surface"),
        ("ours: smooth surface, numpy, batch (grid)", ng,
         lambda: smooth_surface_numpy(s, xg, vg), "smooth surface"),
    ]
    log(f"timing {len(methods)} methods × {args.repeats} (round robin) …")
    res = interleaved({name: fn for name, _, fn, _ in methods}, args.repeats)
    rates = {name: count / res[name][0] for name, count, _, _ in methods}
    out = {name: np.asarray(res[name][2], dtype=float) for name, _, _, _ in methods}

    exact = out[MAMDANI_REF]
    agree = {
        "skfuzzy array mode vs ours exact (grid)": float(np.max(np.abs(
            out["scikit-fuzzy: ControlSystemSimulation, array inputs"] - exact))),
        "skfuzzy low-level vs ours exact (grid)": float(np.max(np.abs(
            out["scikit-fuzzy: low-level API vectorised, defuzz per input"] - exact))),
        "skfuzzy per input vs ours exact": float(np.max(np.abs(
            out["scikit-fuzzy: compute() per input (context)"] - exact[pick]))),
        "smooth compiled C vs smooth numpy (grid)": float(np.max(np.abs(
            out["ours: smooth surface, compiled C, batch (grid)"]
            - out["ours: smooth surface, numpy, batch (grid)"]))),
        "smooth surface vs Mamdani (grid): max": float(np.max(np.abs(
            out["ours: smooth surface, numpy, batch (grid)"] - exact))),
        "smooth surface vs Mamdani (grid): RMS": float(np.sqrt(np.mean(
            (out["ours: smooth surface, numpy, batch (grid)"] - exact) ** 2))),
    }
    sk = {k: v for k, v in rates.items() if k.startswith("scikit-fuzzy") and "context" not in k}
    best_sk = max(sk, key=sk.get)
    facts = machine_facts()

    print(f"\nFuzzy controller evaluations per second (FuzzySettings(): 49 rules, "
          f"{s.universe_points}-point universe; {args.grid}×{args.grid} grid = {ng} inputs; "
          f"medians of {args.repeats}, round robin)")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    rows = [(name, what, count, f"{res[name][0] * 1e3:.3f}", f"{rates[name]:.4g}",
             f"{rates[name] / rates[best_sk]:.3g}", f"{rates[name] / rates[MAMDANI_REF]:.3g}")
            for name, count, _, what in methods]
    table(("method", "computes", "inputs", "median [ms]", "evals/s",
           "/ best skfuzzy array", "/ ours exact"), rows)
    print("agreement (max |Δ| on the output in [−1, 1]): " + ", ".join(
        f"{k} {v:.2e}" for k, v in agree.items()))
    ratio = rates[MAMDANI_REF] / rates[best_sk]
    print(f"\nLike for like (Mamdani): ours exact_mamdani runs {ratio:.1f}× the evaluations/s "
          f"of scikit-fuzzy's fastest array path here ({best_sk}).")
    smooth = rates["ours: smooth surface, compiled C, batch (grid)"]
    per_call = rates["ours: smooth surface, compiled C, per call from Python"]
    print(f"The smooth surface (a different, differentiable function: max deviation "
          f"{agree['smooth surface vs Mamdani (grid): max']:.3f}) compiled to C evaluates "
          f"{smooth / rates[MAMDANI_REF]:.0f}× faster than our Mamdani reference; from Python "
          f"one call at a time it manages {per_call:.3g} evals/s — the per-call overhead, "
          f"not the surface, dominates there.")
    if args.json:
        write_json(args.json, {"machine": facts, "grid": args.grid,
                               "results": {name: {"inputs": c, "median_s": res[name][0],
                                                  "times_s": res[name][1],
                                                  "evals_per_s": rates[name], "computes": w}
                                           for name, c, _, w in methods},
                               "agreement": agree, "best_skfuzzy_array": best_sk})
    return 0


if __name__ == "__main__":
    sys.exit(main())
