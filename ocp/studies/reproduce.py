"""Reproduction of the thesis' Tables 7.1–7.10: passive, LQR and FLC on four roads.

Every run is ours (``simulate``); the thesis' printed values sit beside them. Where
the thesis is underspecified we chose — never tuned to its numbers — and
:data:`CHOICES` lists each choice; the output prints it with the tables.
"""
from __future__ import annotations

from dataclasses import dataclass

from matplotlib.figure import Figure
from tqdm import tqdm

from controllers.fuzzy import FuzzyController, FuzzySettings
from controllers.lqr import LQR
from controllers.passive import Passive
from models.roads import BumpRoad, ISO8608Road, SineRoad, StepRoad
from models.vehicles import QuarterCar, QuarterCarSeat
from ocp.plots import save
from ocp.sim.simulate import simulate

__all__ = ["THESIS", "CHOICES", "ROADS", "Reproduction", "reproduce"]

ROADS = {"step": StepRoad(), "bump": BumpRoad(), "sine": SineRoad(),
         "iso_c": ISO8608Road("C", speed=20.0, seed=0)}
ROAD_TITLES = {"step": "Step", "bump": "Bump", "sine": "Sine wave", "iso_c": "Road type C"}

#: thesis Tables 7.1–7.4 (quarter car) and 7.6–7.9 (seat): RMS acceleration [m/s²]
#: (body; seat for the seat model) and RMS tyre deflection [m]; the seat tables'
#: passive column is the quarter car's (DESIGN.md §3)
THESIS = {
    "quarter_car": {
        "step": {"passive": (0.8295, 3.359e-3), "lqr": (0.6655, 3.170e-3), "fuzzy": (0.6851, 2.866e-3)},
        "bump": {"passive": (0.6271, 1.565e-3), "lqr": (0.4492, 1.170e-3), "fuzzy": (0.3631, 9.907e-4)},
        "sine": {"passive": (5.319, 1.274e-2), "lqr": (3.281, 8.064e-3), "fuzzy": (2.687, 6.672e-3)},
        "iso_c": {"passive": (2.068, 4.949e-3), "lqr": (1.789, 4.593e-3), "fuzzy": (1.761, 4.107e-3)},
    },
    "quarter_car_seat": {
        "step": {"passive": (0.8295, 3.359e-3), "lqr": (0.2552, 2.879e-3), "fuzzy": (0.1668, 2.780e-3)},
        "bump": {"passive": (0.6271, 1.565e-3), "lqr": (0.5341, 1.073e-3), "fuzzy": (0.3323, 9.363e-4)},
        "sine": {"passive": (5.319, 1.274e-2), "lqr": (3.272, 5.163e-3), "fuzzy": (2.519, 5.480e-3)},
        "iso_c": {"passive": (2.068, 4.949e-3), "lqr": (0.9436, 4.809e-3), "fuzzy": (0.7655, 4.059e-3)},
    },
}
TABLE_NUMBERS = {"quarter_car": {"step": "7.1", "bump": "7.2", "sine": "7.3", "iso_c": "7.4"},
                 "quarter_car_seat": {"step": "7.6", "bump": "7.7", "sine": "7.8", "iso_c": "7.9"}}

CHOICES = (
    "run length 10 s at dt = 1 ms for every road; metrics over the whole run (the thesis "
    "gives neither)",
    "step: 0.07 m at t = 0.5 s through a first-order lag, tau = 0.01 s (thesis: 'a filter')",
    "bump: one 1-cos bump 0.05 m high, 5 m long at 20 m/s, from t = 0.5 s (thesis Fig. 4.4 "
    "has no numbers)",
    "sine: 0.07 m, 1 Hz, from t = 0 (fully specified; the steady state is 5.340 m/s^2 RMS in "
    "closed form, the thesis prints 5.319)",
    "road type C: ISO 8608 class C geometric mean Gd(n0) = 256e-6 m^3, harmonic superposition, "
    "seed 0, 20 m/s. The thesis' own Table 4.1 value (15.23e-6 m^3) and its shaping filter "
    "eq. 4.16 (pole 2*pi*n0 not scaled by speed, Simulink white noise of unstated sampling) "
    "cannot both hold; its passive 2.068 m/s^2 matches neither, so the ISO class is used",
    "LQR: the thesis weights Q = 1e6 diag(10,5,7,3), R = 1 (seat: Q2 = 1e9 diag(10,5,1,1,7,2), "
    "R2 = I) on our sign-corrected A, B; the thesis printed A with two typos, and if its "
    "simulation used them its gains differ from these",
    "FLC: Table 6.1 rules (rule 25 = ZE) on the smooth Gaussian surface, defaults of "
    "FuzzySettings (input sigma 0.15, output centres (-1,-0.6,-0.3,0,0.3,0.6,1), force 2 kN, "
    "seat force 300 N); 'thesis' scaling: inputs divided by the maxima of |x_s|, |v_s| "
    "(|x_p|, |v_p|) of the passive run on the same road, since the thesis' divide-by-the-"
    "run's-maximum needs the maxima in advance",
    "seat model: the suspension and seat dampers are both semi-active (0-4000 and 0-1000 "
    "N*s/m); thesis comparison = seat acceleration over the passive QUARTER CAR's body "
    "acceleration (as the thesis' tables do), fair comparison = over the passive seat model's "
    "seat acceleration",
)


@dataclass
class Reproduction:
    """Our metrics beside the thesis' for every table.

    Attributes
    ----------
    rows : list of dict
        One per (vehicle, road, controller): ``acc``, ``tire`` (ours, SI), ``thesis_acc``,
        ``thesis_tire``, ``acc_ratio``/``tire_ratio`` (ours over our passive, the thesis'
        baseline), ``fair_acc_ratio`` (seat model: over the passive seat model).
    results : dict
        ``(vehicle, road, controller) -> SimulationResult``.
    """

    rows: list
    results: dict

    def to_dict(self) -> dict:
        return {"rows": self.rows, "improvement_tables": self.improvements(),
                "choices": list(CHOICES)}

    def _row(self, vehicle, road, controller) -> dict:
        return next(r for r in self.rows if (r["vehicle"], r["road"], r["controller"])
                    == (vehicle, road, controller))

    def improvements(self) -> dict:
        """Tables 7.5 and 7.10: FLC improvement [%] in ride comfort and handling."""
        out = {}
        for vehicle, number in (("quarter_car", "7.5"), ("quarter_car_seat", "7.10")):
            table = {}
            for road in ROADS:
                ours = self._row(vehicle, road, "fuzzy")
                th = THESIS[vehicle][road]
                table[road] = {
                    "comfort_thesis": 100 * (1 - th["fuzzy"][0] / th["passive"][0]),
                    "comfort_ours": 100 * (1 - ours["acc_ratio"]),
                    "handling_thesis": 100 * (1 - th["fuzzy"][1] / th["passive"][1]),
                    "handling_ours": 100 * (1 - ours["tire_ratio"]),
                }
                if vehicle == "quarter_car_seat":
                    table[road]["comfort_ours_fair"] = 100 * (1 - ours["fair_acc_ratio"])
            out[number] = table
        return out

    def text(self) -> str:
        """All tables as plain text, each of ours beside the thesis' with the ratio."""
        lines = ["Ratios are to the passive quarter car, as in the thesis; on the seat model the "
                 "fair ratio is to the passive seat model.", ""]
        for vehicle in THESIS:
            for road in ROADS:
                lines += self._table_lines(vehicle, road) + [""]
        for number, table in self.improvements().items():
            seat = number == "7.10"
            lines.append(f"Table {number}: FLC improvement over passive [%] "
                         f"({'seat model' if seat else 'quarter car'}), thesis | ours"
                         + (" | ours, fair (passive seat)" if seat else ""))
            for key, title in (("comfort", "ride comfort"), ("handling", "handling")):
                cells = []
                for road, v in table.items():
                    cell = f"{ROAD_TITLES[road]} {v[f'{key}_thesis']:.1f} | {v[f'{key}_ours']:.1f}"
                    if seat and key == "comfort":
                        cell += f" | {v['comfort_ours_fair']:.1f}"
                    cells.append(cell)
                lines.append(f"  {title:13s} " + ";  ".join(cells))
            lines.append("")
        lines.append("Choices where the thesis is silent:")
        lines += [f"  - {c}" for c in CHOICES]
        return "\n".join(lines)

    def _table_lines(self, vehicle, road) -> list:
        seat = vehicle == "quarter_car_seat"
        head = (f"Table {TABLE_NUMBERS[vehicle][road]}: {ROAD_TITLES[road]} input, "
                f"{'seat model (seat acceleration)' if seat else 'quarter car'}")
        lines = [head, f"  {'':22s}{'thesis (ratio)':>22s}{'ours (ratio)':>22s}"
                       f"{'ours/thesis':>13s}" + (f"{'fair ratio':>22s}" if seat else "")]
        for ctrl in ("passive", "lqr", "fuzzy"):
            r = self._row(vehicle, road, ctrl)
            th = THESIS[vehicle][road]
            for q, (key, unit) in enumerate((("acc", "m/s^2"), ("tire", "m"))):
                t_val, t_ratio = th[ctrl][q], th[ctrl][q] / th["passive"][q]
                ours, ratio = r[key], r[f"{key}_ratio"]
                label = f"{ctrl} {'acc' if key == 'acc' else 'tyre'} [{unit}]"
                line = (f"  {label:22s}{t_val:>13.4g} ({t_ratio:.3f}){ours:>13.4g} ({ratio:.3f})"
                        f"{ours / t_val:>13.3f}")
                if seat:
                    fair = r["fair_acc_ratio"] if key == "acc" else r["fair_tire_ratio"]
                    line += f"{'':>13s}({fair:.3f})"
                lines.append(line)
        return lines

    def figure(self, path=None) -> Figure:
        """Body (quarter car) and seat (seat model) displacement, as thesis Figs. 6.16–6.23."""
        fig = Figure(figsize=(16, 7), layout="constrained")
        axes = fig.subplots(2, len(ROADS), sharex="col")
        for row, (vehicle, state, title) in enumerate((
                ("quarter_car", 0, "body displacement x_s [m]"),
                ("quarter_car_seat", 0, "seat displacement x_p [m]"))):
            for col, road in enumerate(ROADS):
                ax = axes[row, col]
                for ctrl in ("passive", "lqr", "fuzzy"):
                    r = self.results[(vehicle, road, ctrl)]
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


def _controllers(passive_result):
    fuzzy = FuzzyController(FuzzySettings().with_run_maxima(passive_result))
    return {"lqr": LQR(), "fuzzy": fuzzy}


def reproduce(duration: float = 10.0, dt: float = 1e-3, progress: bool = True,
              **sim_options) -> Reproduction:
    """Run passive, thesis LQR and thesis-scaled FLC on the four roads, both vehicles."""
    rows, results = [], {}
    jobs = [(v, r) for v in (QuarterCar(), QuarterCarSeat()) for r in ROADS]
    qc_passive = {}
    for vehicle, road in tqdm(jobs, desc="reproduce", disable=None if progress else True,
                              leave=False):
        opts = dict(duration=duration, dt=dt, **sim_options)
        passive = simulate(ROADS[road], vehicle, Passive(), **opts)
        runs = {"passive": passive}
        runs.update({k: simulate(ROADS[road], vehicle, c, **opts)
                     for k, c in _controllers(passive).items()})
        if vehicle.name == "quarter_car":
            qc_passive[road] = passive
        base = qc_passive[road]  # the thesis' baseline: passive quarter car, body
        for ctrl, res in runs.items():
            acc = res.metrics[f"rms_{vehicle.comfort_output}"]
            tire = res.metrics["rms_tire_deflection"]
            row = {"vehicle": vehicle.name, "road": road, "controller": ctrl,
                   "acc": acc, "tire": tire,
                   "thesis_acc": THESIS[vehicle.name][road][ctrl][0],
                   "thesis_tire": THESIS[vehicle.name][road][ctrl][1],
                   "acc_ratio": acc / base.metrics["rms_body_acc"],
                   "tire_ratio": tire / base.metrics["rms_tire_deflection"],
                   "rms_weighted_acc": res.metrics["rms_weighted_acc"]}
            if vehicle.name == "quarter_car_seat":
                row["fair_acc_ratio"] = acc / passive.metrics["rms_seat_acc"]
                row["fair_tire_ratio"] = tire / passive.metrics["rms_tire_deflection"]
            rows.append(row)
            results[(vehicle.name, road, ctrl)] = res
    return Reproduction(rows, results)
