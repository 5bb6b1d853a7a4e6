"""Many roads on one simulation grid at once (a batch of runs)."""
from __future__ import annotations

import numpy as np

from models.roads.iso8608 import ISO8608Road, harmonic_samples

__all__ = ["sample_roads"]


def sample_roads(roads, dt: float, n: int, workers: int = 1) -> np.ndarray:
    """``x_r(k·dt)``, ``k = 0 … n``, of every road: (B, n + 1) [m], row ``b`` equal to
    ``roads[b].samples(dt, n)``.

    Harmonic ISO 8608 roads that share a frequency grid (speed, band, harmonics) are
    transformed together (:func:`~models.roads.iso8608.harmonic_samples`, ``workers``
    threads); any other road is sampled on its own.
    """
    roads = list(roads)
    out = np.empty((len(roads), n + 1))
    groups: dict = {}
    for b, road in enumerate(roads):
        if isinstance(road, ISO8608Road) and road.generator == "harmonic":
            groups.setdefault(road.frequency_grid, []).append(b)
        else:
            out[b] = road.samples(dt, n)
    t = np.arange(n + 1) * dt
    for rows in groups.values():
        out[rows] = harmonic_samples([roads[b] for b in rows], t, workers)
    return out
