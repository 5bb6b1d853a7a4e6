"""The clairvoyant optimal bound: the best a semi-active damper could do on a known road.

With the whole road known in advance, the damping coefficients ``b_k ∈ [b_min, b_max]``
(one per controllable damper, from the actuators) at every sample are the decisions
of ONE nonlinear program, solved with IPOPT through CasADi (DESIGN.md §7)::

    min   Σ_k ℓ(z_k, u_k)·dt,     ℓ = zᵀWz + w_force·|u|²    (controllers.ride_cost)
    s.t.  x_{k+1} = Φ x_k + Bd u_k + L0 w_k + L1 w_{k+1}        (exact discretisation)
          u_k = −b_k ⊙ v_rel(x_k)                               (the dissipative domain)
          b_min ≤ b_k ≤ b_max,   x_0 = the static equilibrium on the road at t = 0

for ``k = 0 … N−1``, ``z_k = Cz x_k + Dz u_k + Ez w_k``. The transcription is direct
(multiple shooting on the exact sampled model: every ``x_1 … x_N`` is a variable and
the one-sample dynamics are equality constraints), written as whole-horizon sparse
matrix expressions in CasADi ``MX``: it builds in ~0.2 s for 5 000 samples, where an
``SX`` graph took ~5 s, and IPOPT's derivative evaluations cost a fifth of those of a
``Function.map`` of the one-sample step (measured while writing this). IPOPT gets the
exact Hessian of the Lagrangian: limited-memory BFGS needs ~10× the iterations
(``benchmarks/bench_bound.py``). Variables are scaled: states by their largest
magnitude on the passive run, ``b`` onto ``[0, 1]``, and the objective by the passive
run's cost.

The force is held over each sample and the road is a first-order hold, exactly as in
:func:`ocp.sim.simulate.simulate`, and ``x_0`` is the start ``simulate`` uses. Hence every
causal controller simulated with the same ``dt`` and actuators is a feasible point of
this program, and the program's *global* optimum is a lower bound on every such
controller's cost. The program is nonconvex (bilinear in ``b`` and ``x``), so IPOPT
returns a local optimum, warm-started from clipped LQR (:class:`OutputLQR`); the tests
check that it is below the causal controllers' costs.

If IPOPT does not report ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``,
:func:`clairvoyant_bound` raises :class:`BoundError` (a ``RuntimeError``) instead of
returning a trajectory.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from controllers.base import NumericController
from controllers.lqr import OutputLQR
from controllers.passive import Passive
from controllers.ride_cost import RideCost
from models.roads import ISO8608Road
from models.vehicles import QuarterCar
from ocp.integrators import get_integrator
from ocp.optimize._ipopt import ACCEPTED as _ACCEPTED
from ocp.optimize._ipopt import solve as solve_ipopt
from ocp.sim.metrics import compute_metrics
from ocp.sim.result import SimulationResult
from ocp.sim.simulate import simulate

__all__ = ["HESSIANS", "BoundError", "BoundResult", "ScheduledDamping", "clairvoyant_bound",
           "gain_fraction", "replay", "ride_cost_of"]

#: choices of ``hessian``: IPOPT's ``hessian_approximation``
HESSIANS = ("exact", "limited-memory")
#: relative velocity [m/s] below which the warm start's damping is set to b_min
_V_TINY = 1e-9


class BoundError(RuntimeError):
    """IPOPT did not solve the bound's program (its status is in the message)."""


@dataclass(frozen=True)
class BoundResult:
    """The clairvoyant optimum and how it was computed.

    Attributes
    ----------
    result : SimulationResult
        The optimal trajectory as a simulation result: states ``x_0 … x_{N−1}``, the
        vehicle's outputs evaluated on it (``vehicle.outputs``), forces, metrics
        (:func:`ocp.sim.metrics.compute_metrics`) and ``info`` (``controller`` =
        ``"clairvoyant bound"``, ``solver_status``, ``iterations``, ``solve_seconds``,
        ``objective`` …).
    b : ndarray, shape (N, nu)
        Optimal damping coefficient per sample and damper [N·s/m].
    x_final : ndarray, shape (nx,)
        State ``x_N`` at the end of the last sample.
    status : str
        IPOPT's return status.
    objective : float
        ``Σ_k ℓ_k·dt`` of the optimum (unscaled; equals :func:`ride_cost_of` on
        ``result``).
    road, vehicle, actuators, cost
        The problem that was solved (for :func:`replay` and :func:`gain_fraction`).
    """

    result: SimulationResult
    b: np.ndarray
    x_final: np.ndarray
    status: str
    objective: float
    road: object
    vehicle: object
    actuators: tuple
    cost: RideCost

    @property
    def metrics(self) -> dict:
        return self.result.metrics

    @property
    def info(self) -> dict:
        return self.result.info


@dataclass(eq=False)
class ScheduledDamping(NumericController):
    """Replays a damping schedule: ``u*_k = −b_k ⊙ v_rel(x_k)`` (stepping mode).

    Attributes
    ----------
    b : array_like, shape (N, nu)
        Damping coefficient per sample and damper [N·s/m], e.g. ``BoundResult.b``.
    """

    b: np.ndarray

    name = "scheduled-damping"

    def __post_init__(self):
        b = np.asarray(self.b, dtype=float)
        b = b.reshape(-1, 1) if b.ndim == 1 else b
        if b.ndim != 2 or b.shape[0] == 0 or not np.all(np.isfinite(b)) or np.any(b < 0):
            raise ValueError("b must be a non-empty (N, nu) array of finite, non-negative "
                             "damping coefficients")
        self.b = b
        self._velocity = None

    @property
    def label(self) -> str:
        return "scheduled damping"

    def start(self, vehicle, dt: float, actuators: tuple, road_samples: np.ndarray) -> None:
        n = road_samples.size - 1
        if self.b.shape != (n, vehicle.nu):
            raise ValueError(f"the schedule has shape {self.b.shape}, the run needs "
                             f"({n}, {vehicle.nu})")
        self._velocity = vehicle.velocity

    def step(self, k: int, x: np.ndarray, w: float) -> np.ndarray:
        v = np.asarray(self._velocity(x), dtype=float).reshape(-1)
        return -self.b[k] * v


def ride_cost_of(result: SimulationResult, cost: RideCost | None, vehicle) -> float:
    """``Σ_k ℓ(z_k, u_k)·dt`` of any run: the bound's objective, for comparison.

    ``ℓ = w_acc·a² + w_tire·(x_u − x_r)² + w_travel·(x_s − x_u)² + w_force·|u|²`` with
    ``a`` the vehicle's comfort acceleration, from the run's outputs and applied forces.
    """
    cost = cost if cost is not None else RideCost()
    if not isinstance(cost, RideCost):
        raise ValueError(f"cost must be a RideCost, got {cost!r}")
    name = result.info.get("vehicle")
    if (name is not None and name != vehicle.name) or result.u.shape[1] != vehicle.nu:
        raise ValueError(f"the result is of {name or 'another vehicle'}, not {vehicle.name}")
    o = result.outputs
    stage = (cost.w_acc * o[vehicle.comfort_output] ** 2
             + cost.w_tire * o["tire_deflection"] ** 2
             + cost.w_travel * o["suspension_travel"] ** 2
             + cost.w_force * np.sum(result.u ** 2, axis=1))
    return float(np.sum(stage) * result.info["dt"])


def _value(result, key: str, bound: BoundResult | None) -> float:
    res = result.result if isinstance(result, BoundResult) else result
    if key == "cost":
        if bound is None:
            raise ValueError("key 'cost' needs the bound as a BoundResult (it holds the cost)")
        return ride_cost_of(res, bound.cost, bound.vehicle)
    if key == "rms_comfort_acc":
        return res.metrics.get("rms_seat_acc", res.metrics["rms_body_acc"])
    try:
        return res.metrics[key]
    except KeyError:
        raise ValueError(f"unknown metric {key!r}; choose 'cost', 'rms_comfort_acc' or one "
                         f"of {', '.join(res.metrics)}") from None


def gain_fraction(controller_result, passive_result, bound_result, key: str = "cost") -> float:
    """How much of the attainable improvement a controller achieves:
    ``(passive − controller) / (passive − bound)``.

    1 means as good as the clairvoyant bound, 0 no better than passive, < 0 worse.
    ``key`` is ``"cost"`` (the ride cost, :func:`ride_cost_of`; needs ``bound_result``
    as a :class:`BoundResult`), ``"rms_comfort_acc"`` (seat acceleration on a seat
    model, else body) or any metric key (``"rms_body_acc"``, ``"rms_tire_deflection"``…).
    Results may be :class:`SimulationResult` or :class:`BoundResult`.

    Raises
    ------
    ValueError
        When the bound does not improve on passive for ``key`` (the fraction is undefined).
    """
    bound = bound_result if isinstance(bound_result, BoundResult) else None
    c, p, b = (_value(r, key, bound) for r in (controller_result, passive_result, bound_result))
    if not p - b > 0.0:
        raise ValueError(f"the bound does not improve on passive for {key} "
                         f"(passive {p:.6g}, bound {b:.6g}): the gain fraction is undefined")
    return float((p - c) / (p - b))


def _warm_start(road, vehicle, actuators, cost, duration, dt, cache_dir, b_min, b_max):
    """States and damping of clipped LQR: ``b_k = clip(−u_k/v_k, b_min, b_max)``."""
    r = simulate(road, vehicle, OutputLQR(cost), duration=duration, dt=dt,
                 actuators=actuators, cache_dir=cache_dir)
    v = np.asarray(vehicle.velocity.map(r.t.size)(r.x.T), dtype=float).T
    moving = np.abs(v) > _V_TINY
    b = np.where(moving, -r.u / np.where(moving, v, 1.0), b_min)
    return r, np.clip(b, b_min, b_max)


def clairvoyant_bound(road=None, vehicle=None, *, cost: RideCost | None = None,
                      duration: float = 10.0, dt: float = 2e-3, actuators=None,
                      warm_start: bool = True, max_iter: int = 500, tol: float = 1e-8,
                      hessian: str = "exact", ipopt_options: dict | None = None,
                      cache_dir=None) -> BoundResult:
    """The clairvoyant optimal damping schedule on ``road``, by IPOPT.

    Parameters
    ----------
    road : models.roads.Road, optional
        Default: ISO 8608 class C at 20 m/s (harmonic, seed 0), as :func:`simulate`.
    vehicle : models.vehicles.Vehicle, optional
        A linear plant (exact discretisation); default the thesis quarter car.
    cost : RideCost, optional
        The weights; default ``RideCost()``.
    duration, dt : float
        Run length and sample time [s] (``round(duration / dt)`` samples), checked as
        :func:`simulate` checks them.
    actuators : tuple of SemiActiveActuator, optional
        Bounds ``[b_min, b_max]`` per damper; default ``vehicle.default_actuators()``.
    warm_start : bool
        Start from the clipped-LQR run (:class:`OutputLQR` with ``cost``); else from
        the equilibrium held still with every ``b`` mid-range (a cold start).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT's convergence tolerance (on the scaled problem).
    hessian : {"exact", "limited-memory"}
        Exact Hessian of the Lagrangian (default, much faster here) or L-BFGS.
    ipopt_options : dict, optional
        Further IPOPT options by name (e.g. ``{"mu_strategy": "adaptive"}``); they
        override the ones above.
    cache_dir
        Compiled-code cache for the passive and warm-start runs (:func:`simulate`).

    Raises
    ------
    ValueError
        Bad input (also everything :func:`simulate` rejects) or a nonlinear plant.
    BoundError
        IPOPT did not converge (status other than Solve_Succeeded /
        Solved_To_Acceptable_Level).
    """
    road = road if road is not None else ISO8608Road()
    vehicle = vehicle if vehicle is not None else QuarterCar()
    cost = cost if cost is not None else RideCost()
    if not isinstance(cost, RideCost):
        raise ValueError(f"cost must be a RideCost, got {cost!r}")
    if hessian not in HESSIANS:
        raise ValueError(f"hessian must be one of {', '.join(HESSIANS)}, got {hessian!r}")
    if not isinstance(warm_start, bool):
        raise ValueError(f"warm_start must be True or False, got {warm_start!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number, got {tol!r}")
    reason = get_integrator("zoh").supports(vehicle)
    if reason:
        raise ValueError(f"the bound needs the exact discretisation: {reason}")
    actuators = tuple(actuators) if actuators is not None else vehicle.default_actuators()
    if any(a.continuous for a in actuators):
        raise ValueError("the clairvoyant bound is posed for ideal semi-active actuators "
                         "(damping in [b_min, b_max]); an MR damper's states are not in it")

    # the passive run: validates the input as simulate does, and scales the problem
    start = time.perf_counter()
    passive = simulate(road, vehicle, Passive(), duration=duration, dt=dt,
                       actuators=actuators, cache_dir=cache_dir)
    n, nx, nu = passive.t.size, vehicle.nx, vehicle.nu
    w = np.asarray(road.sample(np.arange(n + 1) * dt), dtype=float)
    x0 = passive.x[0]
    b_min = np.array([a.b_min for a in actuators])
    b_max = np.array([a.b_max for a in actuators])
    b_span = np.where(b_max > b_min, b_max - b_min, 1.0)
    j_passive = ride_cost_of(passive, cost, vehicle)
    j_scale = j_passive if j_passive > 0.0 else 1.0
    xs = np.max(np.abs(passive.x), axis=0)
    xs = np.where(xs > 0.0, xs, 1.0)

    phi, bd, l0, l1 = vehicle.linear.discretize(dt)  # the simulator's zoh step
    cv = vehicle.damper_velocity_matrix()
    cz, dz, ez = cost.outputs(vehicle)

    if warm_start:
        lqr, b_guess = _warm_start(road, vehicle, actuators, cost, duration, dt, cache_dir,
                                   b_min, b_max)
        u_last = -b_guess[-1] * (cv @ lqr.x[-1])
        x_last = phi @ lqr.x[-1] + bd @ u_last + l0[:, 0] * w[-2] + l1[:, 0] * w[-1]
        x_guess = np.vstack([lqr.x[1:], x_last])
        j_guess = ride_cost_of(lqr, cost, vehicle)
    else:
        b_guess = np.tile(0.5 * (b_min + b_max), (n, 1))
        x_guess = np.tile(x0, (n, 1))
        j_guess = None
    warm_seconds = time.perf_counter() - start

    # ---- the NLP in scaled variables: x = S ξ, b = b_min + b_span·β, β ∈ [0, 1]
    start = time.perf_counter()
    S = ca.diag(ca.DM(xs))
    S_inv = ca.diag(ca.DM(1.0 / xs))
    xi = ca.MX.sym("xi", nx, n)          # ξ_1 … ξ_N
    beta = ca.MX.sym("beta", nu, n)      # β_0 … β_{N−1}
    x_prev = ca.mtimes(S, ca.horzcat(ca.DM(x0 / xs), xi[:, :-1]))   # x_0 … x_{N−1}
    v = ca.mtimes(ca.DM(cv), x_prev)                                 # v_rel,k
    b = ca.mtimes(ca.diag(ca.DM(b_span)), beta) + ca.repmat(ca.DM(b_min), 1, n)
    u = -b * v                                                       # u_k = −b_k v_rel,k
    road_terms = ca.DM(l0 @ w[None, :-1] + l1 @ w[None, 1:])         # L0 w_k + L1 w_{k+1}
    x_next = ca.mtimes(ca.DM(phi), x_prev) + ca.mtimes(ca.DM(bd), u) + road_terms
    defects = xi - ca.mtimes(S_inv, x_next)                          # scaled like ξ
    z = ca.mtimes(ca.DM(cz), x_prev) + ca.mtimes(ca.DM(dz), u) + ca.DM(ez @ w[None, :-1])
    stage = ca.sum1(z * ca.mtimes(ca.DM(cost.W), z)) + cost.w_force * ca.sum1(u * u)
    objective = ca.sum2(stage) * (dt / j_scale)
    nlp = {"x": ca.vertcat(ca.vec(xi), ca.vec(beta)), "f": objective, "g": ca.vec(defects)}
    opts = {"print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol),
                      "hessian_approximation": hessian, **dict(ipopt_options or {})}}
    solver = ca.nlpsol("clairvoyant_bound", "ipopt", nlp, opts)
    hi_beta = np.where(b_max > b_min, 1.0, 0.0)  # a fixed coefficient has β = 0
    lbx = np.concatenate([np.full(nx * n, -np.inf), np.zeros(nu * n)])
    ubx = np.concatenate([np.full(nx * n, np.inf), np.tile(hi_beta, n)])
    guess = np.concatenate([(x_guess / xs).ravel(), ((b_guess - b_min) / b_span).ravel()])
    build_seconds = time.perf_counter() - start

    sol, status, iterations, solve_seconds = solve_ipopt(solver, x0=guess, lbx=lbx, ubx=ubx,
                                                         lbg=0.0, ubg=0.0)
    if status not in _ACCEPTED:
        raise BoundError(f"IPOPT did not solve the clairvoyant bound ({road.describe()}, "
                         f"{vehicle.name}, dt = {dt:g} s): {status} after {iterations} "
                         f"iterations" + (" (raise max_iter)" if "Iterations" in status else ""))
    opt = np.array(sol["x"], dtype=float).reshape(-1)
    x_opt = opt[:nx * n].reshape(n, nx) * xs                         # x_1 … x_N
    b_opt = np.clip(b_min + b_span * opt[nx * n:].reshape(n, nu), b_min, b_max)
    x_all = np.vstack([x0[None, :], x_opt[:-1]])                     # x_0 … x_{N−1}
    u_opt = -b_opt * (x_all @ cv.T)
    y = np.array(vehicle.outputs.map(n)(x_all.T, u_opt.T, w[None, :-1]), dtype=float).T
    if not np.all(np.isfinite(np.column_stack([x_all, y, u_opt]))):
        raise BoundError(f"IPOPT reported {status} but the optimum is not finite")
    outputs = {name: y[:, i] for i, name in enumerate(vehicle.output_names)}
    value = float(sol["f"]) * j_scale
    info = {
        "vehicle": vehicle.name, "controller": "clairvoyant bound", "road": road.describe(),
        "duration": n * dt, "dt": dt, "integrator": "zoh", "mode": "nlp", "backend": "ipopt",
        "solver": "ipopt (mumps)", "hessian": hessian, "solver_status": status,
        "iterations": iterations, "solve_seconds": solve_seconds,
        "build_seconds": build_seconds, "warm_start_seconds": warm_seconds,
        "objective": value, "passive_objective": j_passive,
        "warm_start": "clipped LQR (output weights)" if warm_start else "cold",
        "warm_start_objective": j_guess,
    }
    result = SimulationResult(
        t=passive.t.copy(), x=x_all, road=w[:-1], outputs=outputs, u=u_opt,
        u_demand=u_opt.copy(), commands=b_opt.copy(),
        command_names=tuple(a.command_name for a in actuators), state_names=vehicle.state_names,
        force_names=vehicle.force_names, metrics=compute_metrics(vehicle, outputs, u_opt, dt),
        info=info)
    return BoundResult(result=result, b=b_opt, x_final=x_opt[-1], status=status,
                       objective=value, road=road, vehicle=vehicle, actuators=actuators,
                       cost=cost)


def replay(bound: BoundResult, *, cache_dir=None) -> SimulationResult:
    """The bound's damping schedule run through :func:`simulate` (stepping mode).

    Its states equal the NLP's to IPOPT's constraint tolerance: the check that the
    transcription is the simulator's model.
    """
    info = bound.result.info
    return simulate(bound.road, bound.vehicle, ScheduledDamping(bound.b),
                    duration=info["duration"], dt=info["dt"], actuators=bound.actuators,
                    mode="stepping", cache_dir=cache_dir)
