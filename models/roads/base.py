"""Abstract road profile, its sampling on a simulation grid, and the field checks of
the concrete roads.

A road is a frozen dataclass of SI parameters that maps sample times t [s] to the
road displacement x_r [m] under the tyre.
"""

from __future__ import annotations

import abc
from functools import lru_cache
from typing import ClassVar

import numpy as np

from models._validation import check_finite, check_nonnegative, check_positive


class Road(abc.ABC):
    """Road displacement x_r(t) [m] seen by a vehicle, as a function of time t [s].

    Subclasses are frozen dataclasses validated in ``__post_init__``; they set the class
    attribute `kind` and implement `_displacement`, `max_frequency` and `describe`.
    """

    kind: ClassVar[str]

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Road displacement at the given times.

        Parameters
        ----------
        t : array_like of float
            Sample times [s], finite. The white-noise ISO 8608 road also needs them 1-D,
            increasing and uniformly spaced.

        Returns
        -------
        numpy.ndarray
            Road displacement x_r [m], float, with the shape of `t`.
        """
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)):
            raise ValueError("Road sample times t must all be finite.")
        return self._displacement(t)

    def samples(self, dt: float, n: int) -> np.ndarray:
        """The road on a simulation grid: ``x_r(k·dt)`` for ``k = 0 … n`` [m], read-only.

        Every run samples its road here (the simulator, the bound, the tuning). A frozen
        (hashable) road's samples are cached, since comparing controllers samples the
        same road again and again.
        """
        try:
            hash(self)
        except TypeError:
            return _grid_samples(self, dt, n)
        return _grid_samples_cached(self, dt, n)

    def delayed_samples(self, dt: float, n: int, delay: float) -> np.ndarray:
        """The road reached ``delay`` [s] later, at ``t_k = k·dt``, ``k = 0 … n``:
        ``x_r(k·dt − delay)`` [m] (a rear wheel: delay = wheelbase / speed).

        The road is a function of time, so the delayed samples are exact (no rounding of
        the delay to whole samples); a road that exists only on its sample grid overrides
        this and interpolates.
        """
        if delay == 0.0:
            return self.samples(dt, n)
        t = np.arange(n + 1) * dt - delay
        w = np.asarray(self.sample(t), dtype=float)
        w.flags.writeable = False
        return w

    def right_track(self) -> "Road":
        """The road under the right wheels when this one is under the left: the same road
        (a step or a bump spans the lane); a random road gives its own second track."""
        return self

    @abc.abstractmethod
    def _displacement(self, t: np.ndarray) -> np.ndarray:
        """x_r [m] at the finite float times `t` [s], same shape."""

    @abc.abstractmethod
    def max_frequency(self) -> float | None:
        """Highest temporal frequency [Hz] in the road if band-limited, else None.

        A simulator rejects a step dt whose Nyquist frequency 1/(2 dt) is below it.
        """

    @abc.abstractmethod
    def describe(self) -> str:
        """One-line human description of the road with its numbers."""


def _grid_samples(road: Road, dt: float, n: int) -> np.ndarray:
    w = np.asarray(road.sample(np.arange(n + 1) * dt), dtype=float)
    if w.shape != (n + 1,):
        raise ValueError(f"road.sample returned shape {w.shape}, expected ({n + 1},)")
    w.flags.writeable = False
    return w


_grid_samples_cached = lru_cache(maxsize=64)(_grid_samples)


def check_road_fields(road: Road, *, finite=(), positive=(), nonnegative=()) -> None:
    """Raise ``ValueError`` unless the named fields of ``road`` are finite / > 0 / >= 0
    (the message names the road class and the field)."""
    for names, check in ((finite, check_finite), (positive, check_positive),
                         (nonnegative, check_nonnegative)):
        for name in names:
            check(f"{type(road).__name__}.{name}", getattr(road, name))
