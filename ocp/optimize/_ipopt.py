"""Running a CasADi IPOPT solver and reading its outcome (private)."""
from __future__ import annotations

import time

__all__ = ["ACCEPTED", "solve"]

#: IPOPT return statuses accepted as a solution
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def solve(solver, **arguments):
    """Call ``solver(**arguments)``; return ``(solution, status, iterations, seconds)``."""
    start = time.perf_counter()
    solution = solver(**arguments)
    seconds = time.perf_counter() - start
    stats = solver.stats()
    return (solution, str(stats.get("return_status", "unknown")),
            int(stats.get("iter_count", -1)), seconds)
