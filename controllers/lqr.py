"""Clipped-optimal LQR from the Riccati solve (thesis §6.1).

The gain minimises ``J = ∫ (xᵀQx + 2xᵀNu + uᵀRu) dt`` for ``ẋ = Ax + Bu``:
``K = R⁻¹(BᵀP + Nᵀ)`` with ``P`` from the continuous algebraic Riccati equation
``AᵀP + PA − (PB + N)R⁻¹(BᵀP + Nᵀ) + Q = 0`` (``scipy.linalg.solve_continuous_are``;
equal to ``control.lqr``, tested). The law demands ``u* = −Kx``; the actuator clips it
into the dissipative domain (clipped-optimal control).

Two designs:

* :class:`LQR` — state weights; by default the thesis' ``Q = 1e6·diag(10, 5, 7, 3)``,
  ``R = 1`` (quarter car) or ``Q2 = 1e9·diag(10, 5, 1, 1, 7, 2)``, ``R2 = I`` (seat),
  fed back as the thesis writes it, ``u* = −Kx`` on the absolute state, or on the
  deviation from the static equilibrium on the road under the wheel,
  ``u* = −K(x − e·x_r)`` (``feedback="relative"``);
* :class:`OutputLQR` — the design an engineer would use: the ride cost of
  :class:`~controllers.ride_cost.RideCost` on the comfort acceleration (which depends
  on ``u``: ``a = C_a x + D_a u``, hence the cross term ``N = C_aᵀ w D_a``), tyre
  deflection, suspension travel and force; optionally on the
  ISO 2631-1 Wk-weighted acceleration, by augmenting the plant with the Wk filter,
  whose states the law then runs itself (in its state ``c``), driven by the
  acceleration it computes with the force the actuator will deliver.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import solve_continuous_are

from controllers.base import ControlLaw, Controller
from controllers.ride_cost import WEIGHTINGS, RideCost, wk_augmented
from models._validation import check_choice, check_nonnegative

__all__ = ["lqr_gain", "LQR", "OutputLQR", "THESIS_WEIGHTS", "FEEDBACKS"]

#: what :class:`LQR` feeds back: the absolute state, or its deviation from the static
#: equilibrium on the road's current height
FEEDBACKS = ("absolute", "relative")

#: thesis eqs. (6.7)–(6.8): state weights (diagonal) and force weights, by state count
THESIS_WEIGHTS = {
    4: (1e6 * np.array([10.0, 5.0, 7.0, 3.0]), np.array([1.0])),
    6: (1e9 * np.array([10.0, 5.0, 1.0, 1.0, 7.0, 2.0]), np.array([1.0, 1.0])),
}


def lqr_gain(A, B, Q, R, N=None):
    """LQR gain and Riccati solution of ``ẋ = Ax + Bu`` for ``∫ xᵀQx + 2xᵀNu + uᵀRu``.

    Returns
    -------
    K : ndarray, shape (nu, nx)
        Optimal feedback ``u = −Kx``.
    P : ndarray, shape (nx, nx)
        Stabilising solution of the Riccati equation.
    """
    A, B, Q, R = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, Q, R))
    N = np.zeros_like(B) if N is None else np.atleast_2d(np.asarray(N, dtype=float))
    P = solve_continuous_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R, B.T @ P + N.T)
    return K, P


def _relative(vehicle, x, w):
    """Deviation ``x − E·w`` from the static equilibrium on the road's current heights."""
    if vehicle.nw == 1:
        return x - ca.DM(vehicle.road_equilibrium) * w[0]
    return x - ca.mtimes(ca.DM(vehicle.road_equilibrium_matrix), w)


@dataclass(frozen=True)
class LQR(Controller):
    """State-weighted LQR, clipped by the actuator.

    Attributes
    ----------
    q : tuple of float, optional
        Diagonal of ``Q`` (one weight per state, SI); default the thesis' for the vehicle.
    r : tuple of float, optional
        Diagonal of ``R`` [1/N²]; default the thesis' (1 per force).
    feedback : {"absolute", "relative"}
        ``u* = −Kx`` (the thesis' eq. as printed) or ``u* = −K(x − e·x_r)`` with
        ``e = −A⁻¹L``: displacements measured from the equilibrium on the road under the
        wheel (the gain is the same; the absolute law adds the force ``K·e·x_r``).
    """

    q: tuple | None = None
    r: tuple | None = None
    feedback: str = "absolute"

    name = "lqr"

    def __post_init__(self):
        for name in ("q", "r"):
            value = getattr(self, name)
            if value is not None:
                value = tuple(check_nonnegative(f"{name}[{i}]", v) for i, v in enumerate(value))
                object.__setattr__(self, name, value)
        if self.r is not None and min(self.r) <= 0:
            raise ValueError("every entry of r must be positive (R must be invertible)")
        check_choice("feedback", self.feedback, FEEDBACKS)

    @property
    def label(self) -> str:
        parts = ["thesis weights"] if self.q is None and self.r is None else []
        parts += ["road-relative"] if self.feedback == "relative" else []
        return f"LQR ({', '.join(parts)})" if parts else "LQR"

    def refusal(self, vehicle) -> str | None:
        try:
            self.weights(vehicle)
        except ValueError as error:
            return str(error)
        return None

    def weights(self, vehicle):
        """``(Q, R)`` for ``vehicle`` as matrices."""
        if (self.q is None or self.r is None) and vehicle.nx not in THESIS_WEIGHTS:
            raise ValueError(f"no thesis LQR weights for {vehicle.name}: give q and r")
        q_default, r_default = THESIS_WEIGHTS.get(vehicle.nx, (None, None))
        q = np.asarray(self.q if self.q is not None else q_default, dtype=float)
        r = np.asarray(self.r if self.r is not None else r_default, dtype=float)
        if q.shape != (vehicle.nx,) or r.shape != (vehicle.nu,):
            raise ValueError(f"{vehicle.name} needs {vehicle.nx} state weights q and "
                             f"{vehicle.nu} force weights r, got {q.size} and {r.size}")
        return np.diag(q), np.diag(r)

    def gain(self, vehicle) -> np.ndarray:
        """The feedback gain ``K`` [N per state unit] for ``vehicle``."""
        lin = vehicle.linear
        return lqr_gain(lin.A, lin.B, *self.weights(vehicle))[0]

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        K = ca.DM(self.gain(vehicle))
        if self.feedback == "absolute":  # the thesis' law
            return ControlLaw.stateless("lqr_law", vehicle, lambda x, w: -ca.mtimes(K, x))
        return ControlLaw.stateless("lqr_relative_law", vehicle,
                                    lambda x, w: -ca.mtimes(K, _relative(vehicle, x, w)))


@dataclass(frozen=True)
class OutputLQR(Controller):
    """LQR on the ride cost of :class:`~controllers.ride_cost.RideCost`.

    ``J = ∫ w_acc·a² + w_tire·(x_u − x_r)² + w_travel·(x_s − x_u)² + w_force·|u|² dt``
    with ``a`` the comfort acceleration, Wk-weighted when ``weighting="Wk"``. The road
    is a disturbance in the design (``x_r = 0``); since every weighted output is
    relative, the law feeds back the deviation from the static equilibrium on the
    road's current height, ``u* = −K (x − e·x_r)`` with ``e = −A⁻¹L`` (feeding back the
    absolute state, as the thesis' LQR does, would bias the force by ``−K e x_r``).

    Attributes
    ----------
    cost : RideCost
        The weights.
    weighting : {"none", "Wk"}
        Weight the ISO 2631-1 Wk-filtered acceleration instead of the raw one.
    """

    cost: RideCost = field(default_factory=RideCost)
    weighting: str = "none"

    name = "lqr-output"

    def __post_init__(self):
        if not isinstance(self.cost, RideCost):
            raise ValueError(f"cost must be a RideCost, got {self.cost!r}")
        check_choice("weighting", self.weighting, WEIGHTINGS)

    @property
    def label(self) -> str:
        return "LQR (output weights, Wk)" if self.weighting == "Wk" else "LQR (output weights)"

    def design(self, vehicle):
        """Augmented model and gain: ``(A, B, K)``; ``A`` includes the Wk states if used."""
        lin = vehicle.linear
        Cz, Dz, Ez = self.cost.outputs(vehicle)
        A, B = lin.A, lin.B
        if self.weighting == "Wk":
            aug = wk_augmented(lin.A, lin.B, (lin.L,), Cz, Dz, Ez)
            A, B, Cz, Dz = aug.transition, aug.force_input, aug.Cz, aug.Dz
        W = self.cost.weights(vehicle)
        Q, N = Cz.T @ W @ Cz, Cz.T @ W @ Dz
        R = Dz.T @ W @ Dz + self.cost.R(vehicle.nu)
        return A, B, lqr_gain(A, B, Q, R, N)[0]

    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        _, _, K = self.design(vehicle)
        if self.weighting == "none":
            return ControlLaw.stateless(
                "lqr_output_law", vehicle,
                lambda x, w: -ca.mtimes(ca.DM(K), _relative(vehicle, x, w)))
        Cz, Dz, Ez = self.cost.outputs(vehicle)
        lin = vehicle.linear
        aug = wk_augmented(lin.A, lin.B, (lin.L,), Cz, Dz, Ez, dt)  # the sampled filter
        ad, bd = aug.filter_A, aug.filter_B
        nx, nf = vehicle.nx, ad.shape[0]
        x, w, c = ca.SX.sym("x", nx), ca.SX.sym("w", vehicle.nw), ca.SX.sym("c", nf)
        u = -ca.mtimes(ca.DM(K[:, :nx]), _relative(vehicle, x, w)) - ca.mtimes(ca.DM(K[:, nx:]), c)
        v = vehicle.damper_velocity(x)
        delivered = ca.vertcat(*[a.delivered_force(u[i], v[i]) for i, a in enumerate(actuators)])
        acc = ca.dot(ca.DM(Cz[0]), x) + ca.dot(ca.DM(Dz[0]), delivered)
        c_next = ca.mtimes(ca.DM(ad), c) + ca.DM(bd) * acc  # Wk filter, acceleration held
        f = ca.Function("lqr_wk_law", [x, w, c], [u, c_next], ["x", "w", "c"],
                        ["u_demand", "c_next"])
        return ControlLaw(f, np.zeros(nf))
