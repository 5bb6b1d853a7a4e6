"""Matplotlib figures of simulation results (backend-free ``Figure`` objects).

The functions draw into a given figure or a new :class:`matplotlib.figure.Figure`
(which needs no GUI backend), and save it when given a path.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.figure import Figure

from ocp.files import checked_output, replacing

from ocp.studies.compare import TABLE_METRICS, ratio
from ocp.studies.reproduce import CONTROLLERS
from ocp.studies.thesis import ROAD_TITLES, ROADS

__all__ = ["plot_result", "plot_comparison", "plot_ratios", "plot_hysteresis",
           "plot_reproduction", "save", "figure_format", "check_figure_path"]

_PANELS = (("comfort", "acceleration [m/s²]"), ("tire_deflection", "tyre deflection [m]"),
           ("suspension_travel", "suspension travel [m]"), ("force", "damper force [N]"))


def figure_format(path) -> str:
    """The format a figure at ``path`` is written in: its extension's (``png``, ``pdf``,
    ``svg``...).

    Raises
    ------
    ValueError
        No extension (the name would hide the format), or one Matplotlib cannot write.
    """
    kind = Path(path).suffix.lower().lstrip(".")
    supported = FigureCanvasBase.get_supported_filetypes()
    if not kind:
        raise ValueError(f"cannot write {path}: a figure's name needs an extension that "
                         f"names its format, e.g. {Path(path).name}.png")
    if kind not in supported:
        raise ValueError(f"cannot write {path}: unknown figure format {kind!r}; use a name "
                         f"ending in {', '.join('.' + k for k in sorted(supported))}")
    return kind


def check_figure_path(path) -> Path:
    """``path`` if a figure can be written there (:func:`ocp.files.checked_output`, then
    :func:`figure_format`), checked before the work that draws it."""
    checked = checked_output(path)
    figure_format(path)  # the name the user gave says the format, as in save()
    return checked


def save(fig: Figure, path) -> None:
    """Save ``fig`` to ``path`` whole or not at all (:func:`ocp.files.replacing`), in the
    format of its extension (:func:`figure_format`)."""
    kind = figure_format(path)
    with replacing(path) as tmp:
        fig.savefig(tmp, format=kind, dpi=120, bbox_inches="tight")


def _series(result, key: str) -> np.ndarray:
    """The panel's signal; on a vehicle with corners, the first corner's (front, front
    left) for a per-corner quantity."""
    if key == "comfort":
        return result.comfort_acc
    if key == "force":
        return result.u[:, 0]
    if key in result.outputs:
        return result.outputs[key]
    return next(v for k, v in result.outputs.items() if k.startswith(f"{key}_"))


def _colours(n: int):
    cmap = colormaps["tab20" if n > 10 else "tab10"]
    return [cmap(i % cmap.N) for i in range(n)]


def plot_ratios(results: list, ax, baseline: int = 0) -> None:
    """Bar chart of each run's metrics as a ratio to ``results[baseline]`` (1 = no change);
    an undefined ratio (:func:`~ocp.studies.compare.ratio`) is no bar but ``n/a``."""
    base = results[baseline]
    keys = [k for k, _ in TABLE_METRICS]
    width = 0.8 / len(results)
    for i, (r, colour) in enumerate(zip(results, _colours(len(results)))):
        ratios = [ratio(r.metric(k), base.metric(k)) for k in keys]
        rows = np.arange(len(keys)) + i * width
        ax.barh(rows, [np.nan if q is None else q for q in ratios], height=width,
                color=colour, label=r.info["controller"])
        for row, q in zip(rows, ratios):
            if q is None:
                ax.text(0.01, row, "n/a", va="center", fontsize=6, color=colour,
                        transform=ax.get_yaxis_transform())  # x in axes, y in data
    ax.axvline(1.0, color="0.3", lw=0.8)
    ax.set_ylim(-width / 2 - 0.1, len(keys) - width / 2 - 0.1)  # n/a rows hold no bar
    ax.set_yticks(np.arange(len(keys)) + 0.4 - width / 2, [t for _, t in TABLE_METRICS])
    ax.invert_yaxis()
    ax.set_xlabel(f"ratio to {base.info['controller']}")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)


def _shown(results: list, most: int) -> list:
    """The first run, the last (the bound, in a comparison) and the most comfortable."""
    if len(results) <= most:
        return results
    middle = sorted(results[1:-1], key=lambda r: r.metric("rms_comfort_acc"))
    return [results[0]] + middle[:most - 2] + [results[-1]]


def plot_comparison(results: list, path=None, fig: Figure | None = None,
                    most_series: int = 5) -> Figure:
    """Several runs on one road: time series per quantity (the first run, the last and
    the most comfortable, ``most_series`` in all), and (for two or more runs) every
    run's metrics as ratios to the first run."""
    fig = fig or Figure(figsize=(17, 9) if len(results) > 1 else (10, 9),
                        layout="constrained")
    if len(results) > 1:
        left, right = fig.subfigures(1, 2, width_ratios=[1.8, 1])
        plot_ratios(results, right.subplots())
    else:
        left = fig
    axes = left.subplots(len(_PANELS) + 1, 1, sharex=True)
    first = results[0]
    axes[0].plot(first.t, first.road * 1e3, color="0.3")
    axes[0].set_ylabel("road [mm]")
    axes[0].set_title(first.info["road"])
    colour = dict(zip((r.info["controller"] for r in results), _colours(len(results))))
    for ax, (key, label) in zip(axes[1:], _PANELS):
        for r in _shown(results, most_series):
            ax.plot(r.t, _series(r, key), lw=0.8, color=colour[r.info["controller"]],
                    label=r.info["controller"])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1].set_xlabel("time [s]")
    left.align_ylabels(axes)
    if path is not None:
        save(fig, path)
    return fig


def plot_result(result, path=None, fig: Figure | None = None) -> Figure:
    """The time series of one run: road, comfort acceleration, tyre deflection, travel,
    the applied force with the demand (dashed), and each actuator's command (the
    damping coefficient of an ideal actuator, the voltage of an MR damper)."""
    fig = fig or Figure(figsize=(10, 11), layout="constrained")
    axes = fig.subplots(len(_PANELS) + 2, 1, sharex=True)
    axes[0].plot(result.t, result.road * 1e3, color="0.3")
    axes[0].set_ylabel("road [mm]")
    axes[0].set_title(f"{result.info['controller']} — {result.info['road']}")
    for ax, (key, label) in zip(axes[1:], _PANELS):
        ax.plot(result.t, _series(result, key), lw=0.8, color="C0")
        ax.set_ylabel(label)
    axes[4].plot(result.t, result.u_demand[:, 0], "--", lw=0.6, color="C3", label="demand")
    axes[4].legend(loc="upper right", fontsize=7)
    for i, name in enumerate(result.command_names):
        axes[-1].plot(result.t, result.commands[:, i], lw=0.8, color=f"C{i}",
                      label=result.force_names[i])
    axes[-1].set_ylabel(", ".join(sorted(set(result.command_names))))
    axes[-1].legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.align_ylabels(axes)
    if path is not None:
        save(fig, path)
    return fig


def plot_hysteresis(loops: list, path=None, fig: Figure | None = None) -> Figure:
    """Force–displacement and force–velocity loops, one curve per voltage."""
    fig = fig or Figure(figsize=(11, 4.5), layout="constrained")
    ax_x, ax_v = fig.subplots(1, 2, sharey=True)
    for lp in loops:
        ax_x.plot(lp.x * 1e3, lp.force, label=f"{lp.voltage:g} V")
        ax_v.plot(lp.v, lp.force, label=f"{lp.voltage:g} V")
    ax_x.set_xlabel("displacement [mm]")
    ax_v.set_xlabel("velocity [m/s]")
    ax_x.set_ylabel("force [N]")
    for ax in (ax_x, ax_v):
        ax.grid(alpha=0.3)
    ax_v.legend(fontsize=8)
    info = loops[0].info
    fig.suptitle(f"{info['damper']} damper, {info['frequency']:g} Hz, "
                 f"{info['amplitude'] * 1e3:g} mm stroke")
    if path is not None:
        save(fig, path)
    return fig


def plot_reproduction(rep, path=None, fig: Figure | None = None) -> Figure:
    """The thesis reproduction (:class:`ocp.studies.reproduce.Reproduction`): body (quarter
    car) and seat (seat model) displacement on the four roads, as thesis Figs. 6.16–6.23."""
    fig = fig or Figure(figsize=(16, 7), layout="constrained")
    axes = fig.subplots(2, len(ROADS), sharex="col")
    for row, (vehicle, state, title) in enumerate((
            ("quarter_car", 0, "body displacement x_s [m]"),
            ("quarter_car_seat", 0, "seat displacement x_p [m]"))):
        for col, road in enumerate(ROADS):
            ax = axes[row, col]
            for ctrl in CONTROLLERS:
                r = rep.results[(vehicle, road, ctrl)]
                ax.plot(r.t, r.x[:, state], lw=0.9, label=r.info["controller"])
            ax.plot(r.t, r.road, color="0.6", lw=0.7, ls="--", label="road")
            ax.set_title(f"{ROAD_TITLES[road]} — {vehicle.replace('_', ' ')}", fontsize=9)
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel(title)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    if path is not None:
        save(fig, path)
    return fig


def plot_pareto(points, path=None, fig: Figure | None = None, bound=None) -> Figure:
    """The comfort / road-holding trade-off of a sweep, one panel per road condition.

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`ocp.studies.pareto.pareto_points`: one point per configuration (seed
        means), ``pareto`` marking the non-dominated ones.
    path : path, optional
        Where to save the figure.
    fig : Figure, optional
    bound : pandas.DataFrame, optional
        :func:`ocp.studies.pareto.bound_points`, drawn as black stars.

    Each controller has a colour; the front of each panel is the black line through its
    non-dominated points (RMS tyre deflection [mm] across, RMS comfort acceleration
    [m/s²] up; both better towards the origin).
    """
    from ocp.studies.pareto import COMFORT, CONDITION, ROAD_HOLDING

    conditions = list(points.groupby(list(CONDITION), sort=True).groups)
    speeds = sorted({v for _, v in conditions})
    classes = sorted({c for c, _ in conditions})
    fig = fig or Figure(figsize=(3.6 * len(classes) + 1.5, 3.2 * len(speeds)),
                        layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(speeds), len(classes), squeeze=False))
    names = list(dict.fromkeys(points["controller"]))
    colour = dict(zip(names, _colours(len(names))))
    for (road_class, speed) in conditions:
        ax = axes[speeds.index(speed), classes.index(road_class)]
        here = points[(points["road_class"] == road_class) & (points["speed"] == speed)]
        for name in names:
            rows = here[here["controller"] == name]
            ax.scatter(rows[ROAD_HOLDING] * 1e3, rows[COMFORT], s=18, color=colour[name],
                       label=name, zorder=2)
        front = here[here["pareto"]].sort_values(ROAD_HOLDING)
        ax.plot(front[ROAD_HOLDING] * 1e3, front[COMFORT], color="k", lw=1.0, zorder=1,
                label="front")
        ax.scatter(front[ROAD_HOLDING] * 1e3, front[COMFORT], s=60, facecolors="none",
                   edgecolors="k", lw=0.8, zorder=3)
        if bound is not None:
            b = bound[(bound["road_class"] == road_class) & (bound["speed"] == speed)]
            if len(b):
                seeds = int(b["seeds"].iloc[0])
                ax.scatter(b[ROAD_HOLDING] * 1e3, b[COMFORT], marker="*", s=120, color="k",
                           zorder=4, label=f"bound ({seeds} seed{'s' if seeds > 1 else ''})")
                named = [c for c in b.columns
                         if c not in (*CONDITION, COMFORT, ROAD_HOLDING, "seeds")]
                for _, row in b.iterrows() if named else ():
                    ax.annotate(", ".join(f"{c} = {row[c]:g}" for c in named),
                                (row[ROAD_HOLDING] * 1e3, row[COMFORT]), fontsize=6,
                                xytext=(4, -8), textcoords="offset points")
        ax.set_title(f"ISO 8608 class {road_class}, {speed:g} m/s", fontsize=9)
        ax.set_xlabel("RMS tyre deflection [mm]")
        ax.set_ylabel("RMS comfort acceleration [m/s²]")
        ax.grid(alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", fontsize=8, frameon=False)
    if path is not None:
        save(fig, path)
    return fig


__all__ += ["plot_pareto"]
