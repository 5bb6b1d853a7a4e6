"""Nonlinear gas (air) spring (thesis §2.2, eqs. 2.1–2.2).

A fixed mass of ideal gas in a column of constant effective area ``A`` is compressed
adiabatically, ``P V^γ = P0 V0^γ`` (thesis eq. 2.3) with ``V = A (L0 − δ)`` (eq. 2.5),
so with the compression ``δ`` [m] (positive when the suspension is compressed)::

    P(δ) = P0 (L0 / (L0 − δ))^γ

**Reference state.** ``P0`` (absolute) and ``L0`` are the pressure and gas-column length
*at the static equilibrium* (``δ = 0``), not — as in the thesis — at full extension. The
adiabatic law holds from any reference state, so this only renames the constants, and
it makes the equilibrium, where the plant is linearised, the natural origin.

**Force beyond the preload.** The thesis' eq. 2.1 gives the gas force on the piston as
``A (P − P_atm)``. At equilibrium that is the *preload* ``A (P0 − P_atm)``, which carries
the static load (the sprung weight ``ms·g``) and cancels gravity, exactly as the linear
``ks`` spring does in the thesis model whose displacements are measured from the static
equilibrium. What enters the equations of motion is therefore the force beyond the
preload::

    F(δ) = A (P(δ) − P0) = P0 A ((L0 / (L0 − δ))^γ − 1)          (F(0) = 0)

and its stiffness::

    k(δ) = dF/dδ = P0 γ A L0^γ / (L0 − δ)^(γ+1)                  (k(0) = P0 γ A / L0)

**Exponent convention (differs from the thesis).** The thesis' eq. 2.2
prints ``k = P0 γ A L0 / (L0 − x)^(γ+1)``: ``L0`` to the first power. That
is dimensionally inconsistent (it has units N/m^γ, not N/m) and does not follow from the
thesis' own derivation, whose eq. 2.8 ``k = P0 γ A² V0^γ / V^(γ+1)`` with ``V0 = A L0``,
``V = A (L0 − x)`` gives ``L0^γ`` in the numerator, as here. The two agree only when
``L0 = 1 m``. (The thesis also describes ``x`` as zero when fully compressed, which
contradicts its eq. 2.5 ``V = (L0 − x) A``; here, as in eq. 2.5, ``δ → L0`` is full
compression.)

**Hardening.** ``F`` grows faster than linearly in compression and saturates in extension
(``F → −P0 A`` as ``δ → −∞``: the column can at most lose its preload).

**Full compression.** The model is defined only for ``δ < L0``. Past it the CasADi
expression is not finite (``inf`` at ``δ = L0``, NaN beyond: a negative base to a
non-integer power), so :func:`ocp.sim.simulate.simulate` raises its ``SimulationError``
instead of returning a result; :meth:`GasSpring.check_compression` checks a computed
trajectory against a chosen margin. Physically the force diverges as ``δ → L0``, so a
well-resolved simulation cannot reach it; the guard catches under-resolved steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from models._validation import check_finite, check_nonnegative, check_positive

__all__ = ["GAMMA_AIR", "P_ATM", "GasSpring"]

P_ATM = 101_325.0  # Pa, standard atmosphere (the ambient pressure of eq. 2.1)
GAMMA_AIR = 1.4  # adiabatic exponent of air (thesis §2.2)
_DEFAULT_P0 = 6.0e5  # Pa absolute (≈ 5 bar gauge): a typical passenger-car air spring


@dataclass(frozen=True)
class GasSpring:
    """Adiabatic gas spring of constant effective area, referred to the static equilibrium.

    Attributes
    ----------
    P0 : float
        Absolute gas pressure at the static equilibrium [Pa], ``> p_atm``.
    A : float
        Effective (active) piston area [m²].
    L0 : float
        Gas-column length at the static equilibrium [m] (the compression ``δ`` must stay
        below it).
    gamma : float
        Polytropic exponent, ``> 1`` (1.4: adiabatic air; 1: isothermal, rejected).
    p_atm : float
        Ambient absolute pressure [Pa] (thesis eq. 2.1); it sets only the preload
        ``A (P0 − p_atm)``, not the force beyond it. ``0`` gives the simplified model in
        which ``P0·A`` itself is the preload.

    Use :meth:`force` / :meth:`stiffness` (CasADi expressions or numbers) and
    :meth:`matching` to build a spring equivalent to a linear ``ks`` at equilibrium.
    """

    P0: float
    A: float
    L0: float
    gamma: float = GAMMA_AIR
    p_atm: float = P_ATM

    def __post_init__(self):
        for name in ("P0", "A", "L0"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "gamma", check_finite("gamma", self.gamma))
        object.__setattr__(self, "p_atm", check_nonnegative("p_atm", self.p_atm))
        if self.gamma <= 1.0:
            raise ValueError(f"gamma must be > 1 (1.4 for adiabatic air), got {self.gamma}")
        if self.P0 <= self.p_atm:
            raise ValueError(f"P0 = {self.P0:g} Pa must exceed the ambient p_atm = "
                             f"{self.p_atm:g} Pa for the spring to carry a load "
                             f"(P0 is absolute)")

    # -- derived constants ---------------------------------------------------------
    @property
    def preload(self) -> float:
        """Static force carried at equilibrium, ``A (P0 − p_atm)`` [N] (eq. 2.1)."""
        return self.A * (self.P0 - self.p_atm)

    @property
    def stiffness_at_equilibrium(self) -> float:
        """``k(0) = P0 γ A / L0`` [N/m]: the stiffness of the linearised spring."""
        return self.P0 * self.gamma * self.A / self.L0

    # -- the characteristic ----------------------------------------------------------
    def force(self, delta):
        """Force beyond the preload [N], ``P0 A ((L0/(L0 − δ))^γ − 1)``, pushing the ends
        apart when positive (compression ``δ > 0``). ``delta`` may be a CasADi
        expression or a number / array (then a numpy value is returned)."""
        if isinstance(delta, (ca.SX, ca.MX, ca.DM)):
            return self.P0 * self.A * ((self.L0 / (self.L0 - delta)) ** self.gamma - 1.0)
        d = np.asarray(delta, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.P0 * self.A * (np.power(self.L0 / (self.L0 - d), self.gamma) - 1.0)

    def stiffness(self, delta):
        """``dF/dδ = P0 γ A L0^γ / (L0 − δ)^(γ+1)`` [N/m] (CasADi expression or numpy)."""
        num = self.P0 * self.gamma * self.A * self.L0 ** self.gamma
        if isinstance(delta, (ca.SX, ca.MX, ca.DM)):
            return num / (self.L0 - delta) ** (self.gamma + 1.0)
        d = np.asarray(delta, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            return num / np.power(self.L0 - d, self.gamma + 1.0)

    def check_compression(self, delta, margin: float = 0.0) -> float:
        """Raise ``ValueError`` unless every compression ``δ < (1 − margin)·L0``.

        Returns the largest compression as a fraction of ``L0`` (use it on a simulated
        suspension travel: ``δ = xu − xs = −suspension_travel``).
        """
        d = np.asarray(delta, dtype=float)
        if not np.all(np.isfinite(d)):
            raise ValueError("the compression contains non-finite values")
        worst = float(np.max(d)) / self.L0 if d.size else 0.0
        if worst >= 1.0 - margin:
            raise ValueError(f"the gas spring is compressed to {worst:.3g}·L0 (L0 = "
                             f"{self.L0:g} m): at or past full compression (margin {margin:g})")
        return worst

    # -- construction -----------------------------------------------------------------
    @classmethod
    def matching(cls, ks: float, static_load: float, L0: float | None = None, *,
                 P0: float | None = None, gamma: float = GAMMA_AIR,
                 p_atm: float = P_ATM) -> GasSpring:
        """The gas spring that carries ``static_load`` and has stiffness ``ks`` at equilibrium.

        Two conditions on the three unknowns ``P0, A, L0``::

            A (P0 − p_atm) = static_load        (the preload carries the weight, eq. 2.1)
            P0 γ A / L0    = ks                 (the linearisation is the linear spring)

        leave one free; give **either** ``L0`` (the nonlinearity scales with ``δ/L0``)
        **or** ``P0``. With neither, ``P0 = 6 bar`` absolute (≈ 5 bar gauge, a typical
        passenger-car air spring): for the thesis car (``ks`` = 26 500 N/m, ``ms·g`` =
        3 923 N) that is ``A`` ≈ 78.7 cm² (⌀ 10 cm) and ``L0`` ≈ 0.249 m.

        Given ``L0``, ``P0·A = ks L0 / γ`` and ``A = (P0·A − static_load) / p_atm``, so
        ``L0`` must exceed ``γ·static_load/ks``. With ``p_atm = 0`` (``P0·A`` is the
        preload) ``L0 = γ·static_load/ks`` is forced and only the split of ``P0·A``,
        which does not enter the dynamics, is free (``P0`` picks it).

        Parameters
        ----------
        ks : float
            Linear stiffness to match at equilibrium [N/m].
        static_load : float
            Static force the spring carries [N] (quarter car: ``ms·g``).
        """
        ks = check_positive("ks", ks)
        W = check_positive("static_load", static_load)
        gamma = check_finite("gamma", gamma)
        if gamma <= 1.0:
            raise ValueError(f"gamma must be > 1 (1.4 for adiabatic air), got {gamma}")
        p_atm = check_nonnegative("p_atm", p_atm)
        if L0 is not None and P0 is not None:
            raise ValueError("give L0 or P0, not both (the other follows from ks)")
        if L0 is None:
            P0 = _DEFAULT_P0 if P0 is None else check_positive("P0", P0)
            if P0 <= p_atm:
                raise ValueError(f"P0 = {P0:g} Pa must exceed p_atm = {p_atm:g} Pa (absolute)")
            A = W / (P0 - p_atm)
            return cls(P0=P0, A=A, L0=P0 * A * gamma / ks, gamma=gamma, p_atm=p_atm)
        L0 = check_positive("L0", L0)
        PA = ks * L0 / gamma  # P0·A
        L_min = gamma * W / ks
        if p_atm == 0.0:
            if not np.isclose(L0, L_min, rtol=1e-12, atol=0.0):
                raise ValueError(f"with p_atm = 0 the preload is P0·A, so L0 = γ·static_load/ks "
                                 f"= {L_min:.6g} m is forced; got L0 = {L0:g} m")
            return cls(P0=_DEFAULT_P0, A=W / _DEFAULT_P0, L0=L0, gamma=gamma, p_atm=0.0)
        if PA <= W:
            raise ValueError(f"L0 = {L0:g} m is too short: the spring would need P0·A = "
                             f"{PA:.4g} N > static_load = {W:.4g} N; use L0 > "
                             f"γ·static_load/ks = {L_min:.4g} m")
        A = (PA - W) / p_atm
        return cls(P0=PA / A, A=A, L0=L0, gamma=gamma, p_atm=p_atm)
