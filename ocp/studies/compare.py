"""Run several controllers on one road and tabulate them against the passive car and the
clairvoyant bound (the gain fraction)."""
from __future__ import annotations

from tqdm import tqdm

from ocp.optimize.bound import BoundResult
from ocp.sim.metrics import ride_cost_of
from ocp.sim.simulate import simulate

__all__ = ["compare", "comparison_table", "gain_fraction", "ratio", "TABLE_METRICS"]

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


def ratio(value: float, baseline: float) -> float | None:
    """``value / baseline``, or ``None`` (shown ``n/a``, JSON ``null``) for a baseline of
    0: a metric the baseline run never excited (a road that did nothing) has no ratio."""
    return float(value / baseline) if baseline else None


def _cell(number: float | None, spec: str) -> str:
    return "n/a" if number is None else format(number, spec)


def _value(result, key: str, bound: BoundResult | None) -> float:
    res = result.result if isinstance(result, BoundResult) else result
    if key == "cost":
        if bound is None:
            raise ValueError("key 'cost' needs the bound as a BoundResult (it holds the cost)")
        return ride_cost_of(res, bound.cost, bound.vehicle)
    return res.metric(key)


def gain_fraction(controller_result, passive_result, bound_result, key: str = "cost") -> float:
    """How much of the attainable improvement a controller achieves:
    ``(passive − controller) / (passive − bound)``.

    1 means as good as the clairvoyant bound, 0 no better than passive, < 0 worse.
    ``key`` is ``"cost"`` (the ride cost, :func:`ocp.sim.metrics.ride_cost_of`; needs
    ``bound_result`` as a :class:`~ocp.optimize.bound.BoundResult`), ``"rms_comfort_acc"``
    (seat acceleration on a seat model, else body) or any metric key
    (``"rms_body_acc"``, ``"rms_tire_deflection"``…). Results may be
    :class:`~ocp.sim.result.SimulationResult` or :class:`~ocp.optimize.bound.BoundResult`.

    Raises
    ------
    ValueError
        When the bound does not improve on passive for ``key`` (the fraction is undefined).
    """
    bound = bound_result if isinstance(bound_result, BoundResult) else None
    c, p, b = (_value(r, key, bound) for r in (controller_result, passive_result, bound_result))
    if not p - b > 0.0:
        raise ValueError(f"the bound does not improve on passive for {key} "
                         f"(passive {p:.6g}, bound {b:.6g}): the gain fraction is undefined")
    return float((p - c) / (p - b))


def _gain_or_none(result, passive, bound, key: str) -> float | None:
    """:func:`gain_fraction`, or ``None`` where it is undefined."""
    try:
        return gain_fraction(result, passive, bound, key)
    except ValueError:  # the bound does not improve on passive for key
        return None


def comparison_table(results: list, baseline: int = 0, bound=None) -> str:
    """A plain-text table: each metric and its ratio to ``results[baseline]``.

    With ``bound`` (a :class:`~ocp.optimize.bound.BoundResult` on the same road) the bound
    is a row too, and two columns give each run's gain as a fraction of the bound's
    (:func:`gain_fraction`): in ride cost and in RMS comfort acceleration. A ratio or a
    fraction that is undefined (:func:`ratio`; a bound no better than passive) is ``n/a``.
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
            v = r.metric(key)
            cells.append(f"{v:.4g} ({_cell(ratio(v, base.metric(key)), '.3f')})")
        if bound is not None:
            cells += [_cell(_gain_or_none(r, base, bound, key), ".3f")
                      for key in ("cost", "rms_comfort_acc")]
        rows.append(cells)
    widths = [max(len(str(row[i])) for row in [head] + rows) for i in range(len(head))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in [head] + rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + f"\n(values, and ratio to {base.info['controller']} in brackets)"
