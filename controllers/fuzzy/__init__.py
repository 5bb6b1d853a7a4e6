"""Fuzzy logic controller (thesis §6.2), one job per module, imports pointing down:
``rules`` (Table 6.1) and ``settings`` ← ``mamdani`` (the exact reference) ← ``surface``
(the smooth surface compiled into the loop, the controller)."""
from controllers.fuzzy.mamdani import exact_mamdani, to_skfuzzy
from controllers.fuzzy.rules import LABELS, RULES, rule_matrix
from controllers.fuzzy.settings import SCALING_MODES, FuzzySettings
from controllers.fuzzy.surface import (FuzzyController, smooth_surface, smooth_surface_numpy,
                                       surface_expression, surface_grid)

__all__ = ["FuzzySettings", "FuzzyController", "exact_mamdani", "smooth_surface",
           "smooth_surface_numpy", "surface_grid", "to_skfuzzy", "surface_expression",
           "rule_matrix", "SCALING_MODES", "LABELS", "RULES"]
