"""The ``solve_ivp`` rtol sweep of ``bench_closed_loop_vs_scipy.py``: for each of our
integrators, the loosest rtol whose error is at most ours (or the most accurate run),
timed again; plus RK45 with its steps put on the sample grid by hand."""
from __future__ import annotations

import gc
import time

import numpy as np

from _common import interleaved, log

__all__ = ["RTOLS", "ATOL_FACTOR", "SCIPY_METHODS", "run_scipy"]

RTOLS = tuple(10.0 ** -k for k in range(3, 11))  # 1e-3 … 1e-10
ATOL_FACTOR = 1e-3  # atol = rtol · 1e-3 (states are ~1e-2 m, ~1e-1 m/s)
SCIPY_METHODS = ("LSODA", "RK45")


def run_scipy(prob, errors, targets: dict, scipy_repeats: int, dt: float):
    """Sweep rtol for LSODA/RK45 × (no max_step, max_step=dt); time the matched runs.

    ``prob`` has ``solve(**solve_ivp_kw)``, ``jac``, ``body_acc(x_cols)`` and ``t``;
    ``errors(xs, acc)`` gives the two errors; ``targets`` maps our integrator to its error.
    Returns the sweep (one run per rtol) and, per target, the run picked and timed."""
    sweep, matched = [], []
    for method in SCIPY_METHODS:
        for max_step in (np.inf, dt):
            ms_label = "max_step=dt" if max_step == dt else "no max_step"
            runs = []
            for rtol in RTOLS:
                kw = dict(method=method, rtol=rtol, atol=rtol * ATOL_FACTOR, max_step=max_step)
                if method == "LSODA":
                    kw["jac"] = prob.jac
                gc.collect()
                start = time.perf_counter()
                sol = prob.solve(**kw)
                elapsed = time.perf_counter() - start
                if sol.status == 0 and sol.y.shape[1] == prob.t.size:
                    e_xs, e_acc = errors(sol.y[0], prob.body_acc(sol.y))
                else:
                    e_xs = e_acc = float("nan")
                run = dict(method=method, max_step=ms_label, rtol=rtol, atol=kw["atol"],
                           err_xs=e_xs, err_acc=e_acc, time_s=elapsed, nfev=int(sol.nfev),
                           status=int(sol.status), kw=kw)
                runs.append(run)
                sweep.append(run)
                log(f"  {method:5s} {ms_label:11s} rtol={rtol:.0e}: err x_s {e_xs:.2e}, "
                    f"{elapsed * 1e3:8.1f} ms, nfev {sol.nfev}")
            for integ, target in targets.items():
                ok = [r for r in runs if r["err_xs"] <= target]  # runs are loose -> tight
                if ok:
                    pick, reached = ok[0], True
                else:
                    finite = [r for r in runs if np.isfinite(r["err_xs"])]
                    pick, reached = min(finite, key=lambda r: r["err_xs"]), False
                # the error is not monotone in rtol (see the README): say whether every
                # tighter tolerance of the sweep also meets the target
                i = runs.index(pick)
                robust = reached and all(r["err_xs"] <= target for r in runs[i:])
                matched.append(dict(integrator=integ, target=target, reached=reached,
                                    robust=robust, run=pick))
    # context: RK45 with its steps put on the road's sample grid by hand (first_step =
    # max_step = dt): a fixed-step Dormand-Prince 5(4) that never straddles a road kink
    kw = dict(method="RK45", rtol=1e-3, atol=1e-6, max_step=dt, first_step=dt)
    gc.collect()
    start = time.perf_counter()
    sol = prob.solve(**kw)
    elapsed = time.perf_counter() - start
    e_xs, e_acc = errors(sol.y[0], prob.body_acc(sol.y))
    aligned = dict(method="RK45", max_step="first_step=max_step=dt", rtol=kw["rtol"],
                   atol=kw["atol"], err_xs=e_xs, err_acc=e_acc, time_s=elapsed,
                   nfev=int(sol.nfev), status=int(sol.status), kw=kw)
    log(f"  RK45  aligned     rtol=1e-03: err x_s {e_xs:.2e}, {elapsed * 1e3:8.1f} ms, "
        f"nfev {sol.nfev}")
    for integ, target in targets.items():
        matched.append(dict(integrator=integ, target=target, reached=e_xs <= target,
                            robust=None, run=aligned, context=True))
    # time each picked configuration (round robin); the sweep run counts as the first repeat
    picked = {id(m["run"]): m["run"] for m in matched}
    for run in picked.values():
        log(f"  timing {run['method']} {run['max_step']} rtol={run['rtol']:.0e}")
    timing = interleaved({k: (lambda kw=run["kw"]: prob.solve(**kw)) for k, run in picked.items()},
                         scipy_repeats, done={k: [run["time_s"]] for k, run in picked.items()})
    for m in matched:
        m["median_s"], m["times_s"], _ = timing[id(m["run"])]
    return sweep, matched
