"""Deterministic test roads of the thesis (§4.1): smoothed step, sine and single bump."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from models.roads.base import Road, check_road_fields


@dataclass(frozen=True)
class StepRoad(Road):
    """Step of the road surface, smoothed by a first-order lag.

    .. math:: x_r(t) = h\\,(1 - e^{-(t - t_0)/\\tau}) \\text{ for } t \\ge t_0,
              \\quad x_r(t) = 0 \\text{ before.}

    The thesis (§4.1) filters its 0.07 m step with an unspecified filter; the first-order
    lag is our documented choice. It keeps x_r continuous (its rate jumps to h/τ at t0).
    """

    height: float = 0.07  # h [m]; negative is a step down
    start: float = 0.5  # t0 [s], >= 0
    time_constant: float = 0.01  # tau [s], > 0

    kind: ClassVar[str] = "step"

    def __post_init__(self) -> None:
        check_road_fields(self, finite=("height",), nonnegative=("start",),
                          positive=("time_constant",))

    def _displacement(self, t: np.ndarray) -> np.ndarray:
        elapsed = np.maximum(t - self.start, 0.0)  # 0 before the step gives x_r = 0
        return -self.height * np.expm1(-elapsed / self.time_constant)

    def max_frequency(self) -> None:
        """None: a step is not band-limited."""
        return None

    def describe(self) -> str:
        return (
            f"step {self.height:g} m at {self.start:g} s, "
            f"first-order lag tau = {self.time_constant:g} s"
        )


@dataclass(frozen=True)
class SineRoad(Road):
    """Sinusoidal road displacement starting at rest.

    .. math:: x_r(t) = a \\sin(2\\pi f (t - t_0)) \\text{ for } t \\ge t_0,
              \\quad x_r(t) = 0 \\text{ before.}
    """

    amplitude: float = 0.07  # a [m]
    frequency: float = 1.0  # f [Hz], > 0
    start: float = 0.0  # t0 [s], >= 0

    kind: ClassVar[str] = "sine"

    def __post_init__(self) -> None:
        # a negative amplitude only mirrors the road: refused as a sign slip
        check_road_fields(self, nonnegative=("amplitude", "start"), positive=("frequency",))

    def _displacement(self, t: np.ndarray) -> np.ndarray:
        elapsed = np.maximum(t - self.start, 0.0)  # sin(0) = 0 before the start
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * elapsed)

    def max_frequency(self) -> float:
        """The sine's frequency f [Hz]."""
        return self.frequency

    def describe(self) -> str:
        return f"sine {self.amplitude:g} m amplitude, {self.frequency:g} Hz from {self.start:g} s"


@dataclass(frozen=True)
class BumpRoad(Road):
    """Single 1 − cos bump of length ℓ driven over at constant speed V.

    .. math:: x_r(t) = \\frac{h}{2}\\left(1 - \\cos\\frac{2\\pi s}{\\ell}\\right),
              \\quad s = V (t - t_0) \\in [0, \\ell], \\quad x_r = 0 \\text{ elsewhere.}

    Thesis Fig. 4.4 shows a bump without numbers; this standard shape is our
    documented choice.
    """

    height: float = 0.05  # h [m]; negative is a pothole
    length: float = 5.0  # l [m], > 0
    speed: float = 20.0  # V [m/s], > 0
    start: float = 0.5  # t0 [s], time the tyre reaches the bump, >= 0

    kind: ClassVar[str] = "bump"

    def __post_init__(self) -> None:
        check_road_fields(self, finite=("height",), positive=("length", "speed"),
                          nonnegative=("start",))

    def _displacement(self, t: np.ndarray) -> np.ndarray:
        # Clipping s to [0, l] gives 1 - cos(0) = 1 - cos(2 pi) = 0 outside the bump.
        s = np.clip(self.speed * (t - self.start), 0.0, self.length)
        return 0.5 * self.height * (1.0 - np.cos(2.0 * np.pi * s / self.length))

    def max_frequency(self) -> None:
        """None: a bump of finite duration is not band-limited."""
        return None

    def describe(self) -> str:
        return (
            f"1-cos bump {self.height:g} m high, {self.length:g} m long, "
            f"at {self.speed:g} m/s from {self.start:g} s"
        )
