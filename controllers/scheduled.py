"""A damping schedule given in advance, replayed sample by sample (e.g. the bound's)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import NumericController

__all__ = ["ScheduledDamping"]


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
