"""MR-damper parameter identification from a measured record (CasADi + IPOPT).

One job per module: :mod:`.data` (records, CSV), :mod:`.transcription` (the Radau IIA
collocation), :mod:`.guess` (the model table, initial guesses), :mod:`.solve`
(:func:`identify`, IPOPT, the result).
"""
from ocp.optimize.identify.data import MIN_SAMPLES, load_csv
from ocp.optimize.identify.guess import DEFAULT_FIXED, MODELS
from ocp.optimize.identify.solve import (HESSIANS, IdentificationError, IdentificationResult,
                                         identify, identify_csv)

__all__ = ["MODELS", "DEFAULT_FIXED", "HESSIANS", "MIN_SAMPLES", "IdentificationError",
           "IdentificationResult", "identify", "identify_csv", "load_csv"]
