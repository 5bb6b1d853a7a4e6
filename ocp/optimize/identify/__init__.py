"""MR-damper parameter identification from a measured record (CasADi + IPOPT)."""
from ocp.optimize.identify.solve import (DEFAULT_FIXED, HESSIANS, MIN_SAMPLES, MODELS,
                                         IdentificationError, IdentificationResult, identify,
                                         identify_csv, load_csv)

__all__ = ["MODELS", "DEFAULT_FIXED", "HESSIANS", "MIN_SAMPLES", "IdentificationError",
           "IdentificationResult", "identify", "identify_csv", "load_csv"]
