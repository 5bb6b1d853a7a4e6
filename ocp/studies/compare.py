"""Run several controllers on one road and tabulate them against the passive car."""
from __future__ import annotations

from tqdm import tqdm

from ocp.optimize.bound import gain_fraction
from ocp.sim.simulate import simulate

__all__ = ["compare", "comparison_table", "metric_value", "TABLE_METRICS"]

#: (metric key, column title) shown in comparison tables
TABLE_METRICS = (
    ("rms_comfort_acc", "RMS acc [m/s²]"),
    ("rms_weighted_acc", "Wk RMS [m/s²]"),
    ("vdv", "VDV [m/s^1.75]"),
    ("rms_tire_deflection", "RMS tyre defl [m]"),
    ("rms_suspension_travel", "RMS travel [m]"),
    ("rms_dynamic_tire_load_ratio", "RMS DTL ratio"),
)


def compare(controllers, road, vehicle, *, actuators=None, progress: bool = True,
            **sim_options) -> list:
    """Simulate every controller on the same road and vehicle; returns the results."""
    bar = tqdm(controllers, desc="controllers", disable=None if progress else True, leave=False)
    return [simulate(road, vehicle, c, actuators=actuators, **sim_options) for c in bar]


def metric_value(result, key: str) -> float:
    """``result.metrics[key]``; ``rms_comfort_acc`` is the seat's RMS acceleration on a
    seat model, else the body's."""
    if key == "rms_comfort_acc":
        return result.metrics.get("rms_seat_acc", result.metrics["rms_body_acc"])
    return result.metrics[key]


def comparison_table(results: list, baseline: int = 0, bound=None) -> str:
    """A plain-text table: each metric and its ratio to ``results[baseline]``.

    With ``bound`` (an :class:`ocp.optimize.bound.BoundResult` on the same road) the bound is a
    row too, and two columns give each run's gain as a fraction of the bound's
    (:func:`ocp.optimize.bound.gain_fraction`): in ride cost and in RMS comfort acceleration.
    """
    base = results[baseline]
    runs = results + ([bound.result] if bound is not None else [])
    head = ["controller"] + [t for _, t in TABLE_METRICS]
    if bound is not None:
        head += ["gain/bound (cost)", "gain/bound (acc)"]
    rows = []
    for r in runs:
        cells = [r.info["controller"]]
        for key, _ in TABLE_METRICS:
            v, b = metric_value(r, key), metric_value(base, key)
            cells.append(f"{v:.4g} ({v / b:.3f})" if b else f"{v:.4g}")
        if bound is not None:
            cells += [f"{gain_fraction(r, base, bound, key):.3f}"
                      for key in ("cost", "rms_comfort_acc")]
        rows.append(cells)
    widths = [max(len(str(row[i])) for row in [head] + rows) for i in range(len(head))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in [head] + rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + f"\n(values, and ratio to {base.info['controller']} in brackets)"
