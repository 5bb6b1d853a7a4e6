"""Ride-comfort metrics: ISO 2631-1 frequency weightings, weighted RMS and VDV."""

from models.comfort.iso2631 import (WeightingFilter, rms, vdv, wd_filter, we_filter,
                                    weighted_rms, wk_filter)

__all__ = ["WeightingFilter", "wk_filter", "wd_filter", "we_filter", "weighted_rms", "vdv",
           "rms"]
