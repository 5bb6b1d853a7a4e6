"""The C99 export (``ocp.export.export_c``) on the target: time per controller step and
per plant step of the generated C, and what it costs to generate and compile — beside our
in-process loop and a hand-written numba loop running the same closed loop.

Scenario: the thesis quarter car with its default actuator, every compiled law of
``ocp.factory.CONTROLLERS`` (the MPCs have no C export), and the Spencer MR car with the
fuzzy and the clipped-LQR laws; 10 s of ISO 8608 class C at 20 m/s (seed 0), dt = 1 ms.

* **export, C harness**: ``export_c`` into a temporary folder, built as its Makefile builds
  it (``cc -std=c99 -O2``) with a timing harness (``clock_gettime``) that reads the road
  and the first state and runs (i) the loop — ``sa_controller_step``, the command held,
  ``sa_plant_step``, states and commands stored — then, on the stored sequences, (ii) the
  controller steps alone and (iii) the plant steps alone, per sample [ns]: the harness
  runs 5 times, ``2 × --repeats`` passes over the 10 000 samples each; the median of its
  5 medians (a pass of the ideal car takes 0.2 ms: one burst of load on a shared machine
  spoils a whole invocation).
* **ours in process**: ``compiled_loop(metrics=False)`` + ``run_loop`` (what ``simulate``
  runs; the whole record written), per sample.
* **numba, written out**: ``benchmarks/_loops.numba_record``, the peer an engineer writes
  (continuous skyhook, clipped LQR, fuzzy surface on the ideal car; it has no MR damper).
* **generate / compile**: medians of ``export_c`` into a fresh folder, and of compiling
  ``sa.c`` + ``sa_model.c`` to objects with ``-std=c99 -O2``.

Agreement: the harness's car states against ours, ``max|a − b| / max|b|`` per column,
the worst (0 where the command path is the simulator's own, a rounding where the exported
ideal actuator applies ``−b*·v``: ``tests/ocp/test_export.py``).

Run from the repo root: ``PYTHONPATH=. python benchmarks/bench_export.py [--repeats N]
[--json FILE]`` (about 1 minute). Writes only into temporary folders (and the optional
``--json`` file).
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import (interleaved, log, machine_facts, record_gap, table,  # noqa: E402
                     write_json)
from _loops import FUZZY, LQR, SKYHOOK, LoopModel, law_params, numba_record  # noqa: E402
from controllers.base import Controller  # noqa: E402
from models.roads import ISO8608Road  # noqa: E402
from ocp.codegen import find_compiler  # noqa: E402
from ocp.export import export_c  # noqa: E402
from ocp.factory import CONTROLLERS, make_controller, make_vehicle  # noqa: E402
from ocp.sim.checks import choose_integration  # noqa: E402
from ocp.sim.engine import compiled_loop, run_loop  # noqa: E402

DURATION, DT = 10.0, 1e-3
BUILD = ["-std=c99", "-O2"]  # the export's Makefile (without its warnings)
#: the laws the numba peer writes out, by factory name
NUMBA_KINDS = {"skyhook-continuous": SKYHOOK, "lqr-output": LQR, "fuzzy": FUZZY}

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "sa.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *v, int n) {
  qsort(v, n, sizeof *v, cmp);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* harness ROAD N REPEATS OUT: ROAD holds (N+1) x SA_NW road heights then SA_NXP numbers of
   the first state; OUT gets the N x SA_NXP states of the loop; stdout the medians [ns]. */
int main(int argc, char **argv) {
  int n = atoi(argv[2]), reps = atoi(argv[3]), r, k, i;
  double *w = malloc(sizeof(double) * (n + 1) * SA_NW), X0[SA_NXP], X[SA_NXP];
  double *xs = malloc(sizeof(double) * n * SA_NXP), *cs = malloc(sizeof(double) * n * SA_NU);
  double *t_loop = malloc(sizeof(double) * reps), *t_ctrl = malloc(sizeof(double) * reps);
  double *t_plant = malloc(sizeof(double) * reps), ud[SA_NU], y[SA_NY], u[SA_NU], t0;
  sa_controller c;
  FILE *f = fopen(argv[1], "rb");
  if (!f || fread(w, sizeof(double), (n + 1) * SA_NW, f) != (size_t)((n + 1) * SA_NW)
      || fread(X0, sizeof(double), SA_NXP, f) != SA_NXP) return 2;
  fclose(f);
  for (r = 0; r < reps; ++r) {
    sa_controller_init(&c);
    for (i = 0; i < SA_NXP; ++i) X[i] = X0[i];
    t0 = now();
    for (k = 0; k < n; ++k) {
      for (i = 0; i < SA_NXP; ++i) xs[k * SA_NXP + i] = X[i];
      if (sa_controller_step(&c, X, X + SA_NX, w + k * SA_NW, ud, cs + k * SA_NU)) return 3;
      if (sa_plant_step(X, cs + k * SA_NU, w + k * SA_NW, w + (k + 1) * SA_NW, y, u)) return 4;
    }
    t_loop[r] = now() - t0;
    sa_controller_init(&c);
    t0 = now();
    for (k = 0; k < n; ++k)
      sa_controller_step(&c, xs + k * SA_NXP, xs + k * SA_NXP + SA_NX, w + k * SA_NW, ud, cs + k * SA_NU);
    t_ctrl[r] = now() - t0;
    for (i = 0; i < SA_NXP; ++i) X[i] = X0[i];
    t0 = now();
    for (k = 0; k < n; ++k)
      sa_plant_step(X, cs + k * SA_NU, w + k * SA_NW, w + (k + 1) * SA_NW, y, u);
    t_plant[r] = now() - t0;
  }
  f = fopen(argv[4], "wb");
  if (!f || fwrite(xs, sizeof(double), n * SA_NXP, f) != (size_t)(n * SA_NXP)) return 5;
  fclose(f);
  printf("%.6g %.6g %.6g\n", 1e9 * median(t_loop, reps) / n, 1e9 * median(t_ctrl, reps) / n,
         1e9 * median(t_plant, reps) / n);
  return 0;
}
"""


def cases():
    """``(label, damper, factory name)``: every compiled law on the ideal car, two on the
    Spencer car."""
    _, acts = make_vehicle("quarter-car")
    ideal = [(name, "ideal", name) for name, make in CONTROLLERS.items()
             if isinstance(make(acts), Controller)]
    return ideal + [(f"{name}, Spencer MR", "spencer", name) for name in ("fuzzy", "lqr-output")]


def median_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_case(cc, scratch: Path, damper: str, name: str, repeats: int, w, seq) -> dict:
    car, acts = make_vehicle("quarter-car", damper=damper)
    ctrl = make_controller(name, car, acts)
    folder = scratch / f"c{next(seq)}"
    export_c(car, acts, ctrl, folder)
    gen_s = median_of(lambda: export_c(car, acts, ctrl, scratch / f"c{next(seq)}"), 5)
    compile_s = median_of(lambda: subprocess.run(
        [cc, *BUILD, "-c", "sa.c", "sa_model.c"], cwd=folder, check=True), 3)
    (folder / "harness.c").write_text(HARNESS)
    subprocess.run([cc, *BUILD, "-o", "harness", "harness.c", "sa.c", "sa_model.c", "-lm"],
                   cwd=folder, check=True)

    scheme, substeps = choose_integration(car, acts, None, None, DT)
    loop, _ = compiled_loop(car, acts, ctrl, scheme, DT, substeps, metrics=False)
    x0 = car.equilibrium(w[0])
    a0 = np.concatenate([np.asarray(a.initial_state(DT), dtype=float).ravel() for a in acts])
    n = w.shape[0] - 1
    np.concatenate([w.ravel(), x0, a0]).tofile(folder / "road.bin")

    def harness():
        out = subprocess.run([str(folder / "harness"), "road.bin", str(n), str(2 * repeats),
                              "x.bin"], cwd=folder, capture_output=True, text=True,
                             check=True).stdout
        return [float(v) for v in out.split()]

    tasks = {"ours": lambda: run_loop(loop, x0, w)}
    kind = NUMBA_KINDS.get(name) if damper == "ideal" else None
    if kind is not None:
        model, params = LoopModel(car, acts[0], DT), law_params(kind, ctrl, car)
        numba_record(model, kind, params, x0, w)  # JIT
        tasks["numba"] = lambda: numba_record(model, kind, params, x0, w)
    loop_ns, ctrl_ns, plant_ns = np.median([harness() for _ in range(5)], axis=0)
    res = interleaved(tasks, repeats, collect=False)
    xs = np.fromfile(folder / "x.bin").reshape(n, -1)[:, :car.nx]
    return {"export_loop_ns": loop_ns, "export_controller_ns": ctrl_ns,
            "export_plant_ns": plant_ns,
            "ours_ns": 1e9 * res["ours"][0] / n,
            "numba_ns": 1e9 * res["numba"][0] / n if "numba" in res else None,
            "generate_s": gen_s, "compile_s": compile_s,
            "states_gap": record_gap(xs, res["ours"][2].x)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=51,
                    help="timed passes per loop (default 51)")
    ap.add_argument("--json", metavar="FILE", help="write every number to FILE as JSON")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    cc = find_compiler()
    n = int(round(DURATION / DT))
    road = ISO8608Road("C", speed=20.0, seed=0)
    w = np.asarray(road.samples(DT, n + 1), dtype=float)
    report, rows, seq = {}, [], iter(range(10 ** 6))
    wall = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="semiactive-bench-export-") as tmp:
        for label, damper, name in cases():
            log(f"{label}: export, build, time …")
            r = report[label] = run_case(cc, Path(tmp), damper, name, args.repeats, w, seq)
            nb = r["numba_ns"]
            rows.append([label, f"{r['export_controller_ns']:.0f}", f"{r['export_plant_ns']:.0f}",
                         f"{r['export_loop_ns']:.0f}", f"{r['ours_ns']:.0f}",
                         "-" if nb is None else f"{nb:.0f}",
                         "-" if nb is None else f"{r['export_loop_ns'] / nb:.2f}",
                         f"{r['generate_s'] * 1e3:.0f}", f"{r['compile_s'] * 1e3:.0f}",
                         f"{r['states_gap']:.1e}"])
    facts = machine_facts()
    print(f"\nThe C99 export on the target: per sample [ns]; C: the median of 5 medians of "
          f"{2 * args.repeats} passes, Python: medians of {args.repeats}, over {n} samples "
          f"({road.describe()}, dt = {DT * 1e3:g} ms)")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    table(["controller", "export: controller step", "plant step", "loop", "ours in process",
           "numba written out", "export / numba", "generate [ms]", "compile [ms]",
           "states vs ours"], rows)
    print(f"\n(wall time {time.perf_counter() - wall:.0f} s)")
    if args.json:
        write_json(args.json, {"machine": facts, "repeats": args.repeats, "samples": n,
                               "cases": report})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
