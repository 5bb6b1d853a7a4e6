"""Fuzzy logic controller (thesis §6.2): the rule base, the smooth surface compiled into
the loop, and the exact Mamdani reference."""
from controllers.fuzzy.rules import LABELS, RULES
from controllers.fuzzy.surface import (SCALING_MODES, FuzzyController, FuzzySettings, exact_mamdani,
                                       rule_matrix, smooth_surface, smooth_surface_numpy,
                                       surface_expression, surface_grid, to_skfuzzy)

__all__ = ["FuzzySettings", "FuzzyController", "exact_mamdani", "smooth_surface",
           "smooth_surface_numpy", "surface_grid", "to_skfuzzy", "surface_expression",
           "rule_matrix", "SCALING_MODES", "LABELS", "RULES"]
