"""The MPC's whole per-sample step as compiled C: OSQP's own code generation and our loop.

:class:`~controllers.mpc.osqp_step.OSQPStep` is the reference: numpy builds the QP's
vectors and OSQP's Python interface solves it. Here the same step is C:

* the solver is OSQP's generated code (``osqp.OSQP.codegen``, embedded mode 2: vectors
  and rho updated, the KKT factor kept, adaptive rho on a fixed iteration interval, so its
  iterations are those of the Python-driven OSQP with the same settings);
* the driver (:data:`_DRIVER`) does everything else in one call: the data vector
  ``d = [x; ω]``, ``q = G d`` and the free block velocities ``V_d d`` (one pass over the
  stacked matrix), the shifted previous plan and its velocities, the box bounds, OSQP's
  update, warm start and solve, the refinements, the clipped first force, the fallback
  LQR ``u = −K_f d``, and its own wall time (``clock_gettime``).

Everything is one translation unit (the OSQP sources, the generated workspace with the
problem's matrices, the driver), compiled into the cache by
:func:`~ocp.codegen.cache.compile_cached` and called through ctypes. Its key hashes the
problem's arrays, OSQP's settings and version and the driver, so an unchanged MPC loads
the library in milliseconds.

The generated workspace is static: one instance per library in a process. Two MPCs on the
same problem share it; :meth:`CompiledStep.reset` (called at every ``MPC.start``) makes
the caller its owner, and a step of a previous owner raises ``RuntimeError`` instead of
silently solving with another run's warm start.
"""
from __future__ import annotations

import _ctypes
import ctypes
import hashlib
import shutil
import warnings
from pathlib import Path

import numpy as np
import osqp
from scipy import sparse

from controllers.mpc.osqp_step import OSQPStep
from ocp.codegen.cache import BuildError, compile_cached

__all__ = ["CompiledStep", "compiled_step_factory", "build_step"]

_PREFIX = "sa_mpc_"
_OWNERS: dict = {}  # library path -> the CompiledStep that last reset it

_DRIVER = r"""
/* ---- the MPC step (semiactive, ocp.codegen.mpc) ---- */
#include <string.h>
#include <time.h>
#define NZ {nz}
#define NU {nu}
#define NXA {nxa}
#define NW {nw}
#define ND (NXA + NW)
#define REFINEMENTS {refinements}
#define TOL {tol!r}
#define RHO0 {rho!r}

/* matrices column by column: y = M x as axpys over the columns (vectorised, and each y_i
   summed in the order of a row-by-row dot product) */
static const double GV[2 * NZ * ND] = {{{gv}}};       /* [G; Vd] */
static const double VU[NZ * NZ] = {{{vu}}};
static const double SHIFT[NZ * NZ] = {{{shift}}};
static const double BMIN[NZ] = {{{bmin}}};
static const double BMAX[NZ] = {{{bmax}}};
static const double UNIT[NU] = {{{unit}}};
static const double KF[NU * ND] = {{{kf}}};
static double plan[NZ];
static long solves;

/* band: NULL (the actuators' ranges), or an MR damper's [first_lo (NU), first_hi (NU),
   b_lo (NZ), b_hi (NZ)] in QP units (MPCProblem.bounds) */
static void mpc_bounds(const double *v, const double *band, double *lo, double *hi) {{
  const double *bmin = band ? band + 2 * NU : BMIN, *bmax = band ? band + 2 * NU + NZ : BMAX;
  int j;
  for (j = 0; j < NZ; ++j) {{
    double a = -bmin[j] * v[j], b = -bmax[j] * v[j];
    lo[j] = a < b ? a : b;
    hi[j] = a < b ? b : a;
  }}
  if (band)
    for (j = 0; j < NU; ++j) {{ lo[j] = band[j]; hi[j] = band[NU + j]; }}
}}

static void mpc_matvec(const double *M, int rows, int cols, const double *x, double *y) {{
  int i, j;
  for (i = 0; i < rows; ++i) y[i] = 0.0;
  for (j = 0; j < cols; ++j) {{
    const double xj = x[j], *m = M + (long)j * rows;
    for (i = 0; i < rows; ++i) y[i] += m[i] * xj;
  }}
}}

static double mpc_clip(double x, double lo, double hi) {{
  return x < lo ? lo : (x > hi ? hi : x);
}}

SA_MPC_EXPORT int {prefix}reset(void) {{
  double zero[NZ], lo[NZ], hi[NZ];
  int j;
  for (j = 0; j < NZ; ++j) {{ plan[j] = 0.0; zero[j] = 0.0; lo[j] = -1.0; hi[j] = 1.0; }}
  solves = 0;
  /* the state of a fresh setup: the bounds it was set up with, the initial rho, x = y = 0 */
  if (osqp_update_data_vec(&{prefix}solver, zero, lo, hi)) return 1;
  if (osqp_update_rho(&{prefix}solver, RHO0)) return 1;
  return (int)osqp_warm_start(&{prefix}solver, zero, zero);
}}

SA_MPC_EXPORT long {prefix}solves(void) {{ return solves; }}

SA_MPC_EXPORT void {prefix}plan(double *out) {{ memcpy(out, plan, sizeof plan); }}

/* u [N] of this sample; returns 0 (QP solved), 1 (fallback), 2 (OSQP error);
   seconds: the wall time of this call */
SA_MPC_EXPORT int {prefix}step(const double *state, const double *road, const double *band,
                               double *u, double *seconds) {{
  struct timespec t0, t1;
  double d[ND], qv[2 * NZ], *q = qv, *vfree = qv + NZ, cur[NZ], v[NZ], lo[NZ], hi[NZ], ws[NZ];
  int i, j, status = 1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  memcpy(d, state, NXA * sizeof(double));
  memcpy(d + NXA, road, NW * sizeof(double));
  mpc_matvec(GV, 2 * NZ, ND, d, qv);                 /* q = G d, v_free = Vd d */
  mpc_matvec(SHIFT, NZ, NZ, plan, cur);              /* the plan moved one sample on */
  mpc_matvec(VU, NZ, NZ, cur, v);
  for (j = 0; j < NZ; ++j) v[j] += vfree[j];
  for (i = 0; i <= REFINEMENTS; ++i) {{
    mpc_bounds(v, band, lo, hi);
    if (osqp_update_data_vec(&{prefix}solver, i == 0 ? q : 0, lo, hi)) {{ status = 2; break; }}
    for (j = 0; j < NZ; ++j) ws[j] = mpc_clip(cur[j], lo[j], hi[j]);
    if (osqp_warm_start(&{prefix}solver, ws, 0)) {{ status = 2; break; }}
    osqp_solve(&{prefix}solver);
    ++solves;
    if ({prefix}solver.info->status_val != OSQP_SOLVED) {{ status = 1; break; }}
    status = 0;
    memcpy(cur, {prefix}solver.solution->x, sizeof cur);
    mpc_matvec(VU, NZ, NZ, cur, v);
    for (j = 0; j < NZ; ++j) v[j] += vfree[j];
    mpc_bounds(v, band, lo, hi);
    for (j = 0; j < NZ; ++j)
      if (cur[j] < lo[j] - TOL || cur[j] > hi[j] + TOL) break;
    if (j == NZ) break;                              /* a fixed point of the bounds */
  }}
  if (status == 0) {{
    memcpy(plan, cur, sizeof plan);
    for (j = 0; j < NU; ++j) u[j] = mpc_clip(cur[j], lo[j], hi[j]) * UNIT[j];
  }} else {{                                          /* the LQR of the same cost */
    for (j = 0; j < NZ; ++j) plan[j] = 0.0;
    mpc_matvec(KF, NU, ND, d, u);
    for (j = 0; j < NU; ++j) u[j] = -u[j];
  }}
  clock_gettime(CLOCK_MONOTONIC, &t1);
  *seconds = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  return status;
}}
"""

#: the OSQP sources of the translation unit, in this order
_SOURCES = ("algebra_libs", "auxil", "csc_math", "csc_utils", "error", "kkt", "matrix",
            "osqp_api", "qdldl", "qdldl_interface", "scaling", "util", "vector")


def _numbers(a: np.ndarray) -> str:
    return ",".join(repr(float(v)) for v in np.asarray(a, dtype=float).ravel())


def _osqp_solver(problem, settings: dict) -> osqp.OSQP:
    """OSQP set up exactly as :class:`~controllers.mpc.osqp_step.OSQPStep` sets it up."""
    nz = problem.nz
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(np.triu(problem.H)), np.zeros(nz),
                 sparse.identity(nz, format="csc"), -np.ones(nz), np.ones(nz), **settings)
    return solver


def _driver(problem, settings: dict, refinements: int) -> str:
    p = problem
    nxa = p.nd - p.nw
    return _DRIVER.format(
        prefix=_PREFIX, nz=p.nz, nu=p.nu, nxa=nxa, nw=p.nw, refinements=int(refinements),
        tol=10.0 * settings["eps_abs"], rho=float(_osqp_solver(p, settings).settings.rho),
        gv=_numbers(np.vstack([p.G, p.Vd]).T), vu=_numbers(p.Vu.T), shift=_numbers(p.shift.T),
        bmin=_numbers(p.b_min), bmax=_numbers(p.b_max), unit=_numbers(p.unit[:p.nu]),
        kf=_numbers(p.fallback.T))


def _key(problem, settings: dict, refinements: int) -> bytes:
    p = problem
    h = hashlib.sha256()
    for a in (p.H, p.G, p.Vd, p.Vu, p.shift, p.b_min, p.b_max, p.unit, p.fallback):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(repr((sorted(settings.items()), int(refinements), p.nu, p.nw,
                   osqp.__version__)).encode())
    h.update(_DRIVER.encode())
    return h.digest()


def _write_source(problem, settings: dict, refinements: int, directory: Path) -> Path:
    """OSQP's generated code flattened into ``directory`` beside one unity file."""
    generated = directory / "osqp"
    _osqp_solver(problem, settings).codegen(str(generated), parameters="matrices",
                                            prefix=_PREFIX, force_rewrite=True)
    for pattern in ("src/*.c", "inc/public/*.h", "inc/private/*.h", "*.h", f"{_PREFIX}*.c"):
        for path in generated.glob(pattern):
            shutil.copy(path, directory / path.name)
    unity = directory / "sa_mpc_step.c"
    includes = "".join(f'#include "{name}.c"\n' for name in (*_SOURCES, f"{_PREFIX}workspace"))
    unity.write_text(includes + '#include "osqp.h"\n'
                     f'#include "{_PREFIX}workspace.h"\n'
                     '#define SA_MPC_EXPORT __attribute__((visibility("default")))\n'
                     + _driver(problem, settings, refinements))
    return unity


_P = ctypes.c_void_p


class CompiledStep:
    """The compiled step, called like :class:`~controllers.mpc.osqp_step.OSQPStep`.

    Attributes
    ----------
    problem : MPCProblem
    library : Path
    cache_hit : bool
    seconds : float
        The C wall time of the last step [s] (the driver's own clock).
    """

    backend = "c"

    def __init__(self, lib: ctypes.CDLL, library: Path, problem):
        self._lib, self.library, self.problem, self.cache_hit = lib, library, problem, False
        self._key = str(library)
        self._step = getattr(lib, f"{_PREFIX}step")
        self._step.argtypes = [_P, _P, _P, _P, _P]
        self._step.restype = ctypes.c_int
        self._solves = getattr(lib, f"{_PREFIX}solves")
        self._solves.restype = ctypes.c_long
        self._plan = getattr(lib, f"{_PREFIX}plan")
        self._plan.argtypes = [_P]
        self._u, self._t = np.zeros(problem.nu), np.zeros(1)
        self._band = np.zeros(2 * (problem.nu + problem.nz))
        self._state, self._w = np.zeros(problem.nd - problem.nw), np.zeros(1)
        self._road = None
        self.road = None

    def reset(self, road: np.ndarray | None = None) -> None:
        """Zero the plan, put OSQP back to its state after setup and own the library;
        ``road`` as :class:`~controllers.mpc.osqp_step.OSQPStep`'s."""
        if getattr(self._lib, f"{_PREFIX}reset")():
            raise RuntimeError(f"OSQP could not be reset in {self.library.name}")
        _OWNERS[self._key] = self
        # the addresses are fixed for the run: reading them per call costs more than the QP
        self.road = None if road is None else np.ascontiguousarray(road, dtype=float)
        base = (self.road if self.road is not None else self._w).ctypes.data
        self._args = (self._state.ctypes.data, base, self._u.ctypes.data, self._t.ctypes.data)
        self._band_address = self._band.ctypes.data

    @property
    def solves(self) -> int:
        """QPs solved since the last :meth:`reset`."""
        return int(self._solves())

    @property
    def plan(self) -> np.ndarray:
        """The last plan (QP units), as :attr:`OSQPStep.plan`."""
        out = np.empty(self.problem.nz)
        self._plan(out.ctypes.data)
        return out

    @property
    def seconds(self) -> float:
        return float(self._t[0])

    def __call__(self, state: np.ndarray, k: int, w: float, band=None):
        """``(u [N] (nu,), solved)`` at sample ``k`` (as :class:`OSQPStep`)."""
        if _OWNERS.get(self._key) is not self:
            raise RuntimeError("another MPC has restarted this compiled step (one instance "
                               "per problem in a process); start this one again")
        self._state[:] = state
        xs, road, u, t = self._args
        if self.road is None:
            self._w[0] = w
        else:
            road += 8 * k
        if band is not None:
            self._band[:] = np.concatenate(band)
        status = self._step(xs, road, None if band is None else self._band_address, u, t)
        if status == 2:
            raise RuntimeError(f"OSQP reported an error in {self.library.name}")
        return self._u.copy(), status == 0


def _load(library: Path, problem):
    try:
        lib = ctypes.CDLL(str(library))
    except OSError as exc:
        return None, str(exc).splitlines()[0]
    try:
        step = CompiledStep(lib, library, problem)
        step.reset()  # OSQP's generated workspace answers
        return step, None
    except (AttributeError, RuntimeError) as exc:
        _ctypes.dlclose(lib._handle)
        return None, str(exc).splitlines()[0]


def build_step(problem, settings: dict, refinements: int, road=None, *, backend: str = "auto",
               cache_dir=None, compiler=None, progress: bool = False):
    """The compiled step of ``problem`` (from the cache when nothing changed).

    ``backend``: ``"auto"`` falls back to the Python-driven
    :class:`~controllers.mpc.osqp_step.OSQPStep` (the same results to the QP's tolerance,
    slower) with a ``RuntimeWarning`` when there is no C compiler or the compilation
    fails; ``"c"`` raises :class:`~ocp.codegen.cache.BuildError` instead.
    """
    if backend not in ("auto", "c"):
        raise ValueError(f"backend must be 'auto' or 'c', got {backend!r}")
    step, library, hit, note = compile_cached(
        "mpc_step", _key(problem, settings, refinements),
        lambda directory: _write_source(problem, settings, refinements, directory),
        lambda lib: _load(lib, problem), cache_dir=cache_dir, compiler=compiler,
        progress=progress)
    if step is None:
        if backend == "c":
            raise BuildError(note)
        warnings.warn(f"{note}; the MPC step runs on OSQP's Python interface (same results, "
                      "slower)", RuntimeWarning, stacklevel=2)
        return OSQPStep(problem, settings, refinements, road)
    step.cache_hit = hit
    step.reset(road)
    return step


def compiled_step_factory(**options):
    """A ``step_factory`` for :class:`~controllers.mpc.MPC`: :func:`build_step` with
    ``options`` (``backend``, ``cache_dir``, ``compiler``, ``progress``)."""
    def factory(problem, settings, refinements, road):
        return build_step(problem, settings, refinements, road, **options)
    return factory
