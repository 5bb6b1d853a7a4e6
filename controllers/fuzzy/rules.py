"""The fuzzy controller's rule base: thesis Table 6.1 (private to :mod:`controllers.fuzzy`).

Labels are stored as integers ``−3 … 3`` for ``NB NM NS ZE PS PM PB``; ``RULES[i][j]`` is
the force label for body position label ``i − 3`` and body velocity label ``j − 3``.
Sign convention: the force acts upward on the body, so a body that is low
and moving down (NB, NB) is pushed up (PB) and one that is high and moving up (PB, PB) is
pushed down (NB) — which is how Table 6.1 reads.
"""
from __future__ import annotations

import numpy as np

__all__ = ["LABELS", "TABLE_6_1_AS_PRINTED", "RULES", "CORRECTED_RULES", "rule_matrix"]

#: linguistic labels of the seven sets of every variable, most negative first
LABELS = ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")

_L = {name: k - 3 for k, name in enumerate(LABELS)}
NB, NM, NS, ZE, PS, PM, PB = (_L[n] for n in LABELS)

#: Table 6.1 of the thesis as printed (rows: position NB…PB, columns: velocity NB…PB).
#: Rule 25 (ZE, ZE) is missing from the print; it is ZE.
TABLE_6_1_AS_PRINTED = (
    (PB, PB, PB, PM, PM, PS, ZE),  # rules 1–7    position NB
    (PB, PB, PM, PM, PS, ZE, NS),  # rules 8–14   position NM
    (PB, PM, PM, PS, ZE, NS, NM),  # rules 15–21  position NS
    (PM, PM, PS, ZE, NS, NM, NM),  # rules 22–28  position ZE (rule 25 = ZE)
    (PS, PM, ZE, NS, NM, NM, NB),  # rules 29–35  position PS
    (PS, ZE, NS, NM, NM, NB, NB),  # rules 36–42  position PM
    (ZE, NS, NM, NM, NB, NB, NB),  # rules 43–49  position PB
)

#: (rule number, position, velocity) -> label we use instead of the print's.
#: As printed, rules 29 (PS, NB → PS) and 30 (PS, NM → PM) break both the table's
#: antisymmetry — rule(−a, −b) = −rule(a, b), against rules 21 (NS, PB → NM) and
#: 20 (NS, PM → NS) — and its monotonicity (the force falls as the velocity rises
#: along every other row). Swapping the two restores both; we take it for a
#: transposition in the print.
CORRECTED_RULES = {29: ("PS", "NB", "PM"), 30: ("PS", "NM", "PS")}


def _corrected():
    table = [list(row) for row in TABLE_6_1_AS_PRINTED]
    for number, (pos, vel, out) in CORRECTED_RULES.items():
        i, j = _L[pos] + 3, _L[vel] + 3
        assert 7 * i + j + 1 == number
        table[i][j] = _L[out]
    return tuple(tuple(row) for row in table)


#: The rule base the controller uses: Table 6.1 with rules 29 and 30 corrected.
RULES = _corrected()


def rule_matrix(output_centres) -> np.ndarray:
    """``C[i, j]`` = centre of the output set that rule (position i, velocity j) fires.

    ``C[i, j] = c[RULES[i][j] + 3]`` for the seven output centres ``c`` (NB … PB).
    """
    c = np.asarray(output_centres, dtype=float)
    return c[np.asarray(RULES) + 3]
