"""Two-degree-of-freedom quarter car (thesis §5.1, Table 5.1).

Sign-corrected equations of motion (displacements upward from static equilibrium,
``u`` acts upward on the sprung mass and downward on the unsprung mass)::

    ms ẍs = −ks (xs − xu) − bs (ẋs − ẋu) + u
    mu ẍu =  ks (xs − xu) + bs (ẋs − ẋu) − kt (xu − xr) − u

The thesis prints ``+kt (xu − xr)`` in eq. (5.2) and ``−ks/mu`` in A[3,0]; both are typos.

**Optional gas spring** (:class:`models.springs.GasSpring`, thesis §2.2): with
``QuarterCarParams(gas_spring=...)`` the linear spring force ``−ks (xs − xu)`` on the body
is replaced by ``+F(δ)``, ``δ = xu − xs`` the compression (a compressed spring pushes the
body up and the wheel down); ``F`` is the force beyond the static preload, which carries
``ms·g`` and cancels gravity as the linear spring's does. The car is then nonlinear
(:attr:`~models.vehicles.base.Vehicle.is_linear` is False, so ``simulate`` defaults to
RK4); ``ks`` no longer enters the dynamics. ``F(0) = 0`` on any road height, so the
static equilibrium ``xs = xu = xr`` used by ``simulate`` is exact, and with
``GasSpring.matching(ks, ms·g)`` (see :meth:`QuarterCarParams.with_gas_spring`) the
linearisation there is the linear car's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca

from models._validation import check_nonnegative, check_positive
from models.springs import GasSpring
from models.vehicles.base import GRAVITY, Vehicle

__all__ = ["QuarterCar", "QuarterCarParams", "check_mode_frequency"]


def check_mode_frequency(label: str, stiffness: float, mass: float, lo: float, hi: float) -> None:
    """Reject parameters whose natural frequency ``√(k/m)/2π`` cannot be a car's.

    Catches unit slips such as a stiffness in N/mm or a mass in tonnes.
    """
    f = math.sqrt(stiffness / mass) / (2.0 * math.pi)
    if not lo <= f <= hi:
        raise ValueError(f"{label} natural frequency {f:.3g} Hz is outside the plausible "
                         f"{lo:g}-{hi:g} Hz: check the units (masses in kg, stiffnesses in N/m)")


@dataclass(frozen=True)
class QuarterCarParams:
    """Quarter-car parameters (defaults: thesis Table 5.1).

    Attributes
    ----------
    ms : float
        Sprung mass [kg] (a quarter of the body).
    mu : float
        Unsprung mass [kg] (wheel, hub, brake).
    ks : float
        Suspension spring stiffness [N/m].
    kt : float
        Tyre vertical stiffness [N/m].
    bs : float
        Passive suspension damping [N·s/m], always present beside the controllable force.
    gas_spring : GasSpring or None
        Nonlinear gas spring replacing the linear ``ks`` (None: the thesis' linear spring).
        Its stiffness at equilibrium is used for the plausibility checks; ``ks`` is then
        unused by the dynamics. Not settable with ``--set`` (build it in Python).
    """

    ms: float = 400.0
    mu: float = 45.0
    ks: float = 26_500.0
    kt: float = 175_000.0
    bs: float = 1_000.0
    gas_spring: GasSpring | None = None

    def __post_init__(self):
        # check_fields would coerce every field to float, gas_spring included: check by hand
        for name in ("ms", "mu", "ks", "kt"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "bs", check_nonnegative("bs", self.bs))
        if self.gas_spring is not None and not isinstance(self.gas_spring, GasSpring):
            raise ValueError(f"gas_spring must be a models.springs.GasSpring or None, got "
                             f"{self.gas_spring!r} (it cannot be set from the command line)")
        k = self.spring_stiffness
        check_mode_frequency("body", k * self.kt / (k + self.kt), self.ms, 0.1, 10.0)
        check_mode_frequency("wheel-hop", k + self.kt, self.mu, 1.0, 100.0)

    @property
    def spring_stiffness(self) -> float:
        """Suspension stiffness at the static equilibrium [N/m] (``ks`` or the gas spring's)."""
        if self.gas_spring is None:
            return self.ks
        return self.gas_spring.stiffness_at_equilibrium

    def with_gas_spring(self, L0: float | None = None, **kwargs) -> QuarterCarParams:
        """A copy with the gas spring that carries ``ms·g`` and matches ``ks`` at equilibrium.

        ``L0`` and ``kwargs`` (``P0``, ``gamma``, ``p_atm``) go to
        :meth:`GasSpring.matching`.
        """
        return replace(self, gas_spring=GasSpring.matching(self.ks, self.ms * GRAVITY, L0,
                                                           **kwargs))


class QuarterCar(Vehicle):
    """Quarter car with one controllable damper force; state ``[xs, ẋs, xu, ẋu]``."""

    name = "quarter_car"
    state_names = ("xs [m]", "vs [m/s]", "xu [m]", "vu [m/s]")
    input_names = ("u [N]",)
    output_names = ("body_acc", "tire_deflection", "suspension_travel", "tire_load",
                    "damper_velocity")
    comfort_output = "body_acc"
    force_names = ("force",)
    damper_ends = (("vs", "vu"),)

    def __init__(self, params: QuarterCarParams | None = None):
        super().__init__(params or QuarterCarParams())

    @property
    def passive_damping(self) -> tuple:
        return (self.params.bs,)

    @property
    def static_tire_load(self) -> float:
        p = self.params
        return (p.ms + p.mu) * GRAVITY

    def forces(self, x, u, w):
        """Sprung- and unsprung-mass net forces [N] (the two equations of motion)."""
        p = self.params
        xs, vs, xu, vu = x[0], x[1], x[2], x[3]
        if p.gas_spring is None:
            f_spring = -p.ks * (xs - xu)
        else:  # compression δ = xu − xs > 0 pushes the body up
            f_spring = p.gas_spring.force(xu - xs)
        f_susp = f_spring - p.bs * (vs - vu) + u[0]  # force on body from suspension
        f_tire = -p.kt * (xu - w[0])  # tyre force on the wheel
        return f_susp, -f_susp + f_tire

    def dynamics(self, x, u, w):
        p = self.params
        f_s, f_u = self.forces(x, u, w)
        return ca.vertcat(x[1], f_s / p.ms, x[3], f_u / p.mu)

    def output_map(self, x, u, w):
        p = self.params
        f_s, _ = self.forces(x, u, w)
        return {
            "body_acc": f_s / p.ms,
            "tire_deflection": x[2] - w[0],
            "suspension_travel": x[0] - x[2],
            "tire_load": -p.kt * (x[2] - w[0]),
            "damper_velocity": x[1] - x[3],
        }

    def damper_velocity(self, x):
        return x[1] - x[3]
