"""Cost of MR-damper identification (``ocp.optimize.identify``) per Hessian, MUMPS ordering
and Jacobian, on the records of ``tests/ocp/optimize/test_identify.py``.

Records (built by that test module's own helpers, so they are the tests' records):

* **Bouc-Wen**: three steady loops of ``BW_TRUTH`` (1, 2.5, 5 Hz; 3 000 samples), 1 %
  force noise (seed 7), the default guess (the thesis parameters);
* **Spencer**: 4 s at 1 kHz (4 000 samples) with the ``LEVELS`` voltage steps, 1 % force
  noise (seed 11), the seeded guess of the Spencer test; and the same run sampled at
  4 ms (1 000 samples, ``every=200``).

Variants: ``hessian`` gauss-newton (default) / exact / limited-memory; MUMPS ordering
QAMD (default, ``mumps_pivot_order`` 6) / METIS (5, IPOPT's default); the defects'
Jacobian from the per-interval blocks (default) / CasADi's own (``jac_g`` dropped).
Reported per variant: IPOPT status, iterations, ``solve_seconds`` (the IPOPT call),
``build_seconds`` (NLP and guess), the process CPU time of the whole call (less
sensitive to other jobs than wall time), relative RMS residual. Medians of ``--repeats`` runs
(default 3) for the fast variants, one run for exact and limited-memory.

Run: ``python benchmarks/bench_identify.py [--repeats R] [--skip-slow] [--json FILE]
[--tests PATH]``.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from models.dampers import SpencerParams  # noqa: E402
from ocp.optimize.identify import IdentificationError, identify  # noqa: E402

#: the test module whose record helpers build the benchmark's records
_TESTS = Path(__file__).resolve().parents[1] / "tests" / "ocp" / "optimize" / "test_identify.py"


def _test_module(path):
    spec = importlib.util.spec_from_file_location("_identify_records", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _records(ti):
    loops = ti.bw_loops.__wrapped__()
    rng = np.random.default_rng(7)
    bw = ([lp["t"] for lp in loops], [lp["x"] for lp in loops], [lp["v"] for lp in loops],
          [ti._noisy(lp["force"], rng) for lp in loops], None)
    truth = SpencerParams()
    factors = np.exp(np.random.default_rng(3).uniform(-0.3, 0.3, len(ti.SPENCER_RTOL)))
    guess = {name: getattr(truth, name) * f for name, f in zip(ti.SPENCER_RTOL, factors)}
    sp = {}
    for label, every in (("spencer 1 ms", 50), ("spencer 4 ms", 200)):
        t, x, v, force, volts = ti._spencer_record(truth, every=every)
        sp[label] = (t, x, v, ti._noisy(force, np.random.default_rng(11)), volts)
    return {"bouc-wen": ("bouc-wen", bw, None), **{k: ("spencer", r, guess) for k, r in sp.items()}}


class _CasadiJacobian:
    """While active, ``nlpsol`` ignores the given ``jac_g`` (CasADi colours its own)."""

    def __enter__(self):
        self._orig = ca.nlpsol

        def nlpsol(name, plugin, problem, opts):
            return self._orig(name, plugin, problem, {k: v for k, v in opts.items()
                                                      if k != "jac_g"})
        ca.nlpsol = nlpsol
        return self

    def __exit__(self, *exc):
        ca.nlpsol = self._orig
        return False


def _run(model, record, guess, **kw):
    start, cpu = time.perf_counter(), time.process_time()
    try:
        res = identify(model, *record[:4], record[4], initial=guess, **kw)
    except IdentificationError as exc:
        return {"status": str(exc).split(": ")[1].split(" after")[0],
                "iterations": int(str(exc).split(" after ")[1].split()[0]),
                "solve_seconds": None, "build_seconds": None, "relative_rms": None,
                "total_seconds": time.perf_counter() - start,
                "cpu_seconds": time.process_time() - cpu}
    return {"status": res.status, "iterations": res.iterations,
            "solve_seconds": res.solve_seconds, "build_seconds": res.build_seconds,
            "relative_rms": res.relative_rms, "total_seconds": time.perf_counter() - start,
                "cpu_seconds": time.process_time() - cpu}


def _median(runs):
    out = dict(runs[-1])
    for key in ("solve_seconds", "build_seconds", "total_seconds", "cpu_seconds"):
        if all(r[key] is not None for r in runs):
            out[key] = statistics.median(r[key] for r in runs)
    out["runs"] = len(runs)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-slow", action="store_true",
                    help="skip L-BFGS and the exact Hessian on the 1 ms Spencer record")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--tests", default=str(_TESTS), help="path of test_identify.py")
    args = ap.parse_args(argv)
    recs = _records(_test_module(args.tests))
    plan = [  # (record, variant, identify keywords, repeats, context)
        ("bouc-wen", "gauss-newton", {}, args.repeats, None),
        ("bouc-wen", "exact", {"hessian": "exact"}, 1, None),
        ("bouc-wen", "gauss-newton, METIS", {"ipopt_options": {"mumps_pivot_order": 5}}, args.repeats,
         None),
        ("bouc-wen", "gauss-newton, CasADi jac_g", {}, args.repeats, _CasadiJacobian),
        ("spencer 1 ms", "gauss-newton", {}, args.repeats, None),
        ("spencer 1 ms", "gauss-newton, METIS", {"ipopt_options": {"mumps_pivot_order": 5}},
         args.repeats, None),
        ("spencer 1 ms", "gauss-newton, CasADi jac_g", {}, args.repeats, _CasadiJacobian),
        ("spencer 4 ms", "gauss-newton", {}, args.repeats, None),
        ("spencer 4 ms", "exact", {"hessian": "exact"}, 1, None),
    ]
    if not args.skip_slow:
        plan += [("spencer 1 ms", "exact", {"hessian": "exact"}, 1, None),
                 ("bouc-wen", "limited-memory (max_iter 1000)",
                  {"hessian": "limited-memory", "max_iter": 1000}, 1, None),
                 ("spencer 1 ms", "limited-memory (max_iter 300)",
                  {"hessian": "limited-memory"}, 1, None)]
    rows = []
    for label, variant, kw, repeats, context in plan:
        model, record, guess = recs[label]
        runs = []
        for _ in range(repeats):
            if context is None:
                runs.append(_run(model, record, guess, **kw))
            else:
                with context():
                    runs.append(_run(model, record, guess, **kw))
        row = {"record": label, "variant": variant, **_median(runs)}
        rows.append(row)
        print(f"{label:13s} {variant:32s} {row['status']:28s} {row['iterations']:5d} it  "
              + (f"solve {row['solve_seconds']:6.2f} s  build {row['build_seconds']:5.2f} s  "
                 f"CPU {row['cpu_seconds']:6.2f} s  rel. RMS {row['relative_rms']:.5f}"
                 if row["solve_seconds"] is not None
                 else f"total {row['total_seconds']:6.2f} s  CPU {row['cpu_seconds']:6.2f} s"),
              flush=True)
    print(f"load average {os.getloadavg()}, casadi {ca.__version__}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
