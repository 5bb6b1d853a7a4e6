"""The one small interface every controller implements.

A controller is built from a settings dataclass validated at construction. The
simulator asks it for its control law against a given vehicle and sample time:

* a :class:`Controller` returns a :class:`ControlLaw` — a named CasADi function
  ``law(x, w, c) -> (u_demand, c_next)`` that is compiled into the closed loop;
* a :class:`NumericController` (e.g. an OSQP-based MPC) is instead stepped from
  Python by the simulator's stepping mode: ``start(...)`` once, ``step(k, x, w)`` per
  sample.

Both are told the vehicle, the sample time and the vehicle's actuators.

Either way the demanded force goes through the vehicle's semi-active actuators, so
the applied force is always dissipative whatever the law asks for.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["ControlLaw", "Controller", "NumericController"]


@dataclass(frozen=True)
class ControlLaw:
    """A symbolic control law with optional internal state.

    Attributes
    ----------
    function : casadi.Function
        ``law(x [nx], w [1], c [nc]) -> (u_demand [nu] N, c_next [nc])``: full state
        ``x`` and road displacement ``w`` [m] at the sample, controller state ``c``
        (filters, adaptive scales); ``nc`` may be 0.
    c0 : ndarray
        Initial controller state, shape ``(nc,)``.
    """

    function: ca.Function
    c0: np.ndarray

    def __post_init__(self):
        f = self.function
        if f.has_free():
            raise ValueError(f"control law {f.name()} has free symbols")
        if f.n_in() != 3 or f.n_out() != 2:
            raise ValueError(f"control law {f.name()} must map (x, w, c) -> (u_demand, c_next)")
        c0 = np.asarray(self.c0, dtype=float).reshape(-1)
        if c0.size != f.size1_in(2):
            raise ValueError(f"c0 has {c0.size} entries, the law's state has {f.size1_in(2)}")
        object.__setattr__(self, "c0", c0)

    @staticmethod
    def stateless(name: str, vehicle, expression) -> "ControlLaw":
        """A memoryless law from ``expression(x, w) -> u_demand`` (CasADi SX)."""
        x, w, c = ca.SX.sym("x", vehicle.nx), ca.SX.sym("w", vehicle.nw), ca.SX.sym("c", 0)
        u = ca.vertcat(expression(x, w))
        f = ca.Function(name, [x, w, c], [u, c], ["x", "w", "c"], ["u_demand", "c_next"])
        return ControlLaw(f, np.zeros(0))


class Controller(ABC):
    """A controller whose law is a CasADi expression compiled into the closed loop."""

    #: short name used by the CLI and in tables
    name: str = "controller"

    @property
    def label(self) -> str:
        """Name shown in tables and figure legends."""
        return self.name

    def refusal(self, vehicle) -> str | None:
        """Why this controller cannot run on ``vehicle``, or ``None`` when it can."""
        return None

    @abstractmethod
    def law(self, vehicle, dt: float, actuators: tuple) -> ControlLaw:
        """The control law for ``vehicle`` sampled every ``dt`` seconds.

        ``actuators`` are the vehicle's semi-active dampers (one per force), whose
        ``b_min``/``b_max`` on-off laws switch between.
        """


class NumericController(ABC):
    """A controller evaluated numerically at every sample (stepping mode only)."""

    name: str = "numeric-controller"

    @property
    def label(self) -> str:
        return self.name

    def refusal(self, vehicle) -> str | None:
        """Why this controller cannot run on ``vehicle``, or ``None`` when it can."""
        return None

    @abstractmethod
    def start(self, vehicle, dt: float, actuators: tuple, road_samples: np.ndarray) -> None:
        """Prepare a run: ``road_samples`` [m] are the road at every sample (for preview)."""

    @abstractmethod
    def step(self, k: int, x: np.ndarray, w: float) -> np.ndarray:
        """Demanded forces [N], shape ``(nu,)``, at sample ``k`` for state ``x``."""

    def fallback_count(self) -> int:
        """How many samples used a fallback law (0 unless the controller has one)."""
        return 0

    def run_info(self) -> dict:
        """Extra figures of the last run for the result's ``info`` (e.g. solve times)."""
        return {}
