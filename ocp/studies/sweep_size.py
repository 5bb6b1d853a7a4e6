"""How much memory a sweep needs, refused before anything is allocated.

A sweep keeps its plan (every road of every task) and, as the tasks finish, one row of
the table per run; combining the tasks' frames into the table copies it. Both grow with
the number of runs, which grows as the product of the configurations, road classes,
speeds and seeds: ``--seeds 100000000000`` asks for terabytes, and is refused here in one
line (:func:`models._validation.check_memory`) rather than by a ``MemoryError``.
"""
from __future__ import annotations

from models._validation import check_memory
from ocp.sim.metrics import metric_accumulator

__all__ = ["sweep_memory", "check_sweep_size"]

#: bytes the plan keeps per road: its ``(class, speed, seed)`` tuple, its seed and its
#: place in the roads (a sweep of 10⁶ runs measured 53 B per run with 2 configurations)
_ROAD_BYTES = 100
#: bytes the plan keeps per run: its road's place in its task
_RUN_BYTES = 8
#: copies of the table alive at once: the tasks' frames, their concatenation, the typed
#: and sorted table (10⁶ quarter-car runs, 22 columns: 524 B per run, 3.0 × 8 B a cell)
_TABLE_COPIES = 3


def sweep_memory(runs: int, roads: int, columns: int) -> int:
    """Peak bytes [B] a sweep of ``runs`` runs over ``roads`` roads (of each
    configuration) with ``columns`` columns in its table allocates (an estimate)."""
    return roads * _ROAD_BYTES + runs * (_RUN_BYTES + _TABLE_COPIES * 8 * columns)


def check_sweep_size(sweep, seeds):
    """``seeds`` (a range or a sequence) if ``sweep`` with them fits in memory, else
    ``ValueError``; called before the seeds and the roads exist, once the sweep's grid is
    checked."""
    configurations = sweep.configurations()
    roads = len(sweep.road_classes) * len(sweep.speeds) * len(seeds)
    runs = len(configurations) * roads
    vehicle = sweep.build(configurations[0])[0]
    columns = (len(sweep.scenario_columns())
               + len(metric_accumulator(vehicle, sweep.dt).names) + 1)  # + the comfort column
    check_memory(f"a sweep of {runs:,} runs ({len(configurations):,} configuration(s) x "
                 f"{roads:,} roads)", sweep_memory(runs, roads, columns),
                 "use fewer seeds, speeds, road classes or grid values")
    return seeds
