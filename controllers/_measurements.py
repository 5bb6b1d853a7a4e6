"""Symbolic measurements shared by the reactive laws (private)."""
from __future__ import annotations

__all__ = ["damper_channels", "upper_acceleration"]


def damper_channels(vehicle, x):
    """Per damper: (absolute velocity above, absolute velocity below, relative velocity)."""
    return [(va, vb, va - vb) for _, va, _, vb in vehicle.damper_points(x)]


def upper_acceleration(vehicle, x, u, w):
    """Absolute acceleration [m/s²] of the attachment above each damper, with forces ``u``."""
    return vehicle.upper_acceleration(x, u, w)
