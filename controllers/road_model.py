"""The ISO 8608 road as the output of its shaping filter: what a controller without
preview can know about the road ahead.

The class-``k`` displacement PSD ``G_d(n) = G_d(n_0)(n/n_0)^{−2}`` driven at speed ``V``
is (down to the cut-on ``n_00``) the output of the first-order shaping filter::

    ẇ = −a w + σ ξ,    a = 2π n_00 V,    σ = 2π n_0 √(G_d(n_0) V)

with ``ξ`` white noise of one-sided PSD 1 (the white-noise generator of
:class:`models.roads.ISO8608Road` samples this process exactly). Its best prediction from
the current height is the conditional mean ``E[w(t + τ) | w(t)] = e^{−aτ} w(t)``: the
road's velocity is white and cannot be predicted, only the slow return to the mean
height is. The MPC uses that mean over its horizon (:class:`controllers.mpc.MPC`) and the
H2 controller (:mod:`controllers.h2`) the filter itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models._validation import check_positive
from models.roads.iso8608 import ISO_GD0, N0, N00

__all__ = ["ISORoadModel"]


@dataclass(frozen=True)
class ISORoadModel:
    """The shaping filter of an ISO 8608 road.

    Attributes
    ----------
    speed : float
        Driving speed ``V`` [m/s] (default 20).
    road_class : str
        ISO 8608 class ``"A"`` … ``"H"`` (sets ``σ`` only: predictions and gains do not
        depend on it).
    n00 : float
        Cut-on spatial frequency [cycle/m] (default ISO's band start, 0.011).
    """

    speed: float = 20.0
    road_class: str = "C"
    n00: float = N00

    def __post_init__(self):
        object.__setattr__(self, "speed", check_positive("speed", self.speed))
        object.__setattr__(self, "n00", check_positive("n00", self.n00))
        road_class = str(self.road_class).upper()
        if road_class not in ISO_GD0:
            raise ValueError(f"road_class must be one of {', '.join(ISO_GD0)}, "
                             f"got {self.road_class!r}")
        object.__setattr__(self, "road_class", road_class)

    @property
    def pole(self) -> float:
        """``a = 2π n_00 V`` [1/s]."""
        return 2.0 * math.pi * self.n00 * self.speed

    @property
    def noise_gain(self) -> float:
        """``σ = 2π n_0 √(G_d(n_0) V)`` [m/√s]."""
        return 2.0 * math.pi * N0 * math.sqrt(ISO_GD0[self.road_class] * self.speed)

    def decay(self, dt: float) -> float:
        """``ρ = e^{−a·dt}``: the predicted height one sample on, per metre of height now."""
        return math.exp(-self.pole * check_positive("dt", dt))

    def mean_prediction(self, dt: float, n: int) -> np.ndarray:
        """``E[w_{k+j} | w_k] / w_k = ρ^j`` for ``j = 0 … n`` (shape ``(n + 1,)``)."""
        return self.decay(dt) ** np.arange(int(n) + 1)
