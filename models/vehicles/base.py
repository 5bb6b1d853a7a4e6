"""The plant interface: symbolic equations of motion with named CasADi functions.

A vehicle is a frozen dataclass of parameters (SI units) plus the pure functions
``dynamics`` and ``outputs`` that return CasADi expressions. Everything that leaves
this module is a named :class:`casadi.Function` with named inputs
``x`` (state), ``u`` (controllable damper forces, N) and ``w`` (road displacement, m),
or numpy matrices of its linearisation.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, fields, replace
from functools import cached_property

import casadi as ca
import control
import numpy as np
from scipy.linalg import expm

from models.actuators.ideal import SemiActiveActuator

__all__ = ["Vehicle", "LinearModel", "GRAVITY"]

GRAVITY = 9.80665  # m/s², standard gravity


@dataclass(frozen=True)
class LinearModel:
    """Continuous-time linear model ``ẋ = A x + B u + L w``, ``y = C x + D u + E w``.

    Attributes
    ----------
    A, B, L : ndarray
        State, force-input and road-input matrices (``nx×nx``, ``nx×nu``, ``nx×1``).
    C, D, E : ndarray
        Output matrices for the vehicle's named outputs (``ny×nx``, ``ny×nu``, ``ny×1``).
    state_names, input_names, output_names : tuple of str
        Labels with units.
    """

    A: np.ndarray
    B: np.ndarray
    L: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    state_names: tuple
    input_names: tuple
    output_names: tuple

    def statespace(self) -> control.StateSpace:
        """The model as a python-control ``StateSpace`` with inputs ``[u..., w]``."""
        return control.ss(
            self.A,
            np.hstack([self.B, self.L]),
            self.C,
            np.hstack([self.D, self.E]),
            states=list(self.state_names),
            inputs=list(self.input_names) + ["xr [m]"],
            outputs=list(self.output_names),
        )

    def discretize(self, dt: float):
        """Exact discretisation with ``u`` held and the road ``w`` linear over the sample.

        With ``Γ0 = ∫₀^dt e^{Aτ} dτ`` and ``Γ1 = ∫₀^dt e^{A(dt−τ)} τ dτ`` (both read off
        one matrix exponential of ``[[A, I, 0], [0, 0, I], [0, 0, 0]]·dt``)::

            x_{k+1} = Φ x_k + Γ0 B u_k + (Γ0 − Γ1/dt) L w_k + (Γ1/dt) L w_{k+1}

        Returns
        -------
        Phi, Bd, L0, L1 : ndarray
        """
        A, n = self.A, self.A.shape[0]
        M = np.zeros((3 * n, 3 * n))
        M[:n, :n] = A
        M[:n, n:2 * n] = np.eye(n)
        M[n:2 * n, 2 * n:] = np.eye(n)
        E = expm(M * dt)
        phi, g0, g1 = E[:n, :n], E[:n, n:2 * n], E[:n, 2 * n:]
        return phi, g0 @ self.B, (g0 - g1 / dt) @ self.L, (g1 / dt) @ self.L

    def frequency_response(self, f: np.ndarray) -> np.ndarray:
        """Complex response of every output to the road input, ``C(jωI − A)⁻¹L + E``.

        Parameters
        ----------
        f : array_like
            Frequencies [Hz].

        Returns
        -------
        ndarray, shape (len(f), ny)
            Output per metre of road displacement amplitude (e.g. (m/s²)/m).
        """
        f = np.atleast_1d(np.asarray(f, dtype=float))
        n = self.A.shape[0]
        out = np.empty((f.size, self.C.shape[0]), dtype=complex)
        for i, fi in enumerate(f):
            xw = np.linalg.solve(2j * np.pi * fi * np.eye(n) - self.A, self.L[:, 0])
            out[i] = self.C @ xw + self.E[:, 0]
        return out


class Vehicle(ABC):
    """A vehicle plant stated symbolically in CasADi.

    Subclasses set the class attributes and implement :meth:`dynamics`,
    :meth:`output_map` and :meth:`damper_velocity`. Outputs are evaluated with the
    *applied* forces ``u``, so accelerations include the controllable force.
    """

    name: str
    state_names: tuple
    input_names: tuple
    output_names: tuple
    comfort_output: str = "body_acc"
    #: metric names of the controllable forces, one per input
    force_names: tuple = ("force",)
    #: per controllable damper, the velocity states of the mass above and below it
    #: (the damper force acts upward on the upper mass, downward on the lower one)
    damper_ends: tuple = (("vs", "vu"),)

    def __init__(self, params):
        self.params = params

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.input_names)

    def state_index(self, symbol: str) -> int:
        """Index of the state named ``symbol`` (``"xs"``, ``"vs"``, ``"xu"``, ``"vp"``, …)."""
        for i, name in enumerate(self.state_names):
            if name.split(" ")[0] == symbol:
                return i
        raise ValueError(f"{self.name} has no state {symbol!r}; states: "
                         f"{', '.join(n.split(' ')[0] for n in self.state_names)}")

    @property
    @abstractmethod
    def static_tire_load(self) -> float:
        """Static tyre load [N] (weight carried by the tyre)."""

    @property
    @abstractmethod
    def passive_damping(self) -> tuple:
        """Passive damping [N·s/m] in parallel with each controllable force."""

    @abstractmethod
    def dynamics(self, x, u, w):
        """State derivative ``ẋ = f(x, u, w)`` as a CasADi expression."""

    @abstractmethod
    def output_map(self, x, u, w) -> dict:
        """Named outputs as CasADi expressions, keyed as :attr:`output_names`."""

    @abstractmethod
    def damper_velocity(self, x):
        """Relative velocity across each controllable damper [m/s], one per input."""

    def damper_stroke(self, x):
        """Relative displacement across each controllable damper [m] (extension
        positive), zero at the static equilibrium on any road height: the position states
        of :attr:`damper_ends` (``vs → xs``)."""
        pos = {v: self.state_index("x" + v[1:]) for pair in self.damper_ends for v in pair}
        return ca.vertcat(*[x[pos[upper]] - x[pos[lower]] for upper, lower in self.damper_ends])

    def default_actuators(self) -> tuple:
        """One semi-active actuator per controllable force (thesis defaults)."""
        return tuple(SemiActiveActuator() for _ in range(self.nu))

    def _symbols(self):
        return (ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("w", 1))

    @cached_property
    def ode(self) -> ca.Function:
        """``ode(x, u, w) -> xdot``."""
        x, u, w = self._symbols()
        f = ca.Function(f"{self.name}_ode", [x, u, w], [self.dynamics(x, u, w)],
                        ["x", "u", "w"], ["xdot"])
        assert not f.has_free()
        return f

    @cached_property
    def outputs(self) -> ca.Function:
        """``outputs(x, u, w) -> y`` with ``y`` ordered as :attr:`output_names`."""
        x, u, w = self._symbols()
        y = self.output_map(x, u, w)
        f = ca.Function(f"{self.name}_outputs", [x, u, w],
                        [ca.vertcat(*[y[k] for k in self.output_names])],
                        ["x", "u", "w"], ["y"])
        assert not f.has_free()
        return f

    @cached_property
    def velocity(self) -> ca.Function:
        """``velocity(x) -> v_rel``: relative velocity across each damper [m/s]."""
        x, _, _ = self._symbols()
        return ca.Function(f"{self.name}_damper_velocity", [x],
                           [self.damper_velocity(x)], ["x"], ["v_rel"])

    def damper_velocity_matrix(self) -> np.ndarray:
        """``Cv`` with ``v_rel = Cv x`` (the damper velocities are linear in the state)."""
        x = ca.SX.sym("x", self.nx)
        jac = ca.Function("damper_velocity_jacobian", [x],
                          [ca.jacobian(self.damper_velocity(x), x)])
        return np.array(jac(np.zeros(self.nx)), dtype=float).reshape(self.nu, self.nx)

    @cached_property
    def is_linear(self) -> bool:
        """True when ``ẋ`` and ``y`` are linear in ``(x, u, w)`` (exact ZOH applies)."""
        x, u, w = self._symbols()
        z = ca.vertcat(x, u, w)
        exprs = ca.vertcat(self.dynamics(x, u, w), self.outputs(x, u, w))
        return bool(ca.is_linear(exprs, z))

    @cached_property
    def linear(self) -> LinearModel:
        """Jacobian linearisation at the static equilibrium (exact for linear plants)."""
        x, u, w = self._symbols()
        xdot = self.dynamics(x, u, w)
        y = self.outputs(x, u, w)
        jac = ca.Function("linearisation", [x, u, w], [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                                             ca.jacobian(xdot, w), ca.jacobian(y, x),
                                             ca.jacobian(y, u), ca.jacobian(y, w)])
        mats = [np.array(m, dtype=float) for m in jac(np.zeros(self.nx), np.zeros(self.nu), 0.0)]
        return LinearModel(*mats, state_names=self.state_names, input_names=self.input_names,
                           output_names=tuple(self.output_labels))

    @cached_property
    def road_equilibrium(self) -> np.ndarray:
        """``e = −A⁻¹L``: the state at rest on a road raised by 1 m, so that the static
        equilibrium on a road at height ``w`` is ``x = e·w`` (of the linearisation)."""
        lin = self.linear
        e = np.linalg.solve(lin.A, -lin.L[:, 0])
        e.flags.writeable = False
        return e

    def equilibrium(self, w: float) -> np.ndarray:
        """Static equilibrium [SI state] on a road at height ``w`` [m]: ``A x + L w = 0``
        (``= e·w``, solved for this ``w``)."""
        lin = self.linear
        return np.linalg.solve(lin.A, -lin.L[:, 0] * float(w))

    @property
    def output_labels(self) -> list:
        """Output names with units, e.g. ``'body_acc [m/s^2]'``."""
        return [f"{n} [{OUTPUT_UNITS[n]}]" for n in self.output_names]

    def with_params(self, **changes) -> "Vehicle":
        """A copy with some parameters replaced (validated), e.g. ``with_params(bs=1500)``."""
        valid = {f.name for f in fields(self.params)}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ValueError(f"unknown {self.name} parameter(s) {', '.join(unknown)}; "
                             f"valid: {', '.join(sorted(valid))}")
        return type(self)(replace(self.params, **changes))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    def __eq__(self, other) -> bool:
        """Vehicles are values: the same model with equal parameters is the same vehicle."""
        return type(other) is type(self) and other.params == self.params

    def __hash__(self) -> int:
        return hash((type(self).__qualname__, self.params))


OUTPUT_UNITS = {
    "body_acc": "m/s^2",
    "seat_acc": "m/s^2",
    "tire_deflection": "m",
    "suspension_travel": "m",
    "seat_travel": "m",
    "tire_load": "N",
    "damper_velocity": "m/s",
    "seat_velocity": "m/s",
}
