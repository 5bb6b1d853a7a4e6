"""The ``semiactive`` command line's arguments (:func:`build_parser`)."""
from __future__ import annotations

import argparse

from ocp.factory import CAR_DAMPERS, CONTROLLERS, DAMPERS, ROADS, VEHICLES, compiled_laws
from ocp.integrators import IMPLICIT_METHODS, integrator_names
from ocp.optimize.identify import MODELS as IDENTIFIABLE
from ocp.sim.batch import DEFAULT_CHUNK
from ocp.studies.backends import BACKENDS

__all__ = ["build_parser", "DEFAULT_COMPARE_PLOT", "DEFAULT_VOLTAGES", "ISO_OPTIONS"]

DEFAULT_COMPARE_PLOT = "semiactive_compare.png"
#: voltages of ``semiactive damper`` when --voltage is not given
DEFAULT_VOLTAGES = (0.0, 0.75, 1.5, 2.25)
#: ISO 8608 options and their defaults (given with another road, they are refused)
ISO_OPTIONS = {"road_class": "C", "generator": "harmonic", "seed": 0}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"semiactive: error: {message}\n")


def _path(text: str) -> str:
    """A file or folder argument: an empty one is refused (it would name the working
    directory, or nothing, and the command would exit 0 having written nothing)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path")
    return text


class _Distinct(argparse.Action):
    """A list option (``nargs="+"``) whose values are each given once: a repeat would run
    twice in a table, or be merged into one key of the JSON."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = []
        for value in values:
            if value in seen:
                shown = f"{value:g}" if isinstance(value, float) else value
                raise argparse.ArgumentError(self, f"{shown} is given twice; give each once")
            seen.append(value)
        setattr(namespace, self.dest, values)


def _debug_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--debug", action="store_true",
                   help="on an internal error, print the full traceback")


def _vehicle_args(p: argparse.ArgumentParser) -> None:
    """The vehicle, its suspension actuator and its integration."""
    p.add_argument("--vehicle", default="quarter-car", choices=list(VEHICLES))
    p.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default %(default)g)")
    p.add_argument("--damper", default="ideal", choices=list(CAR_DAMPERS),
                   help="suspension actuator: the ideal semi-active one or an MR damper model "
                        "scaled to the car (default ideal)")
    p.add_argument("--integrator", choices=integrator_names(),
                   help="default: zoh for linear plants, rk4 for nonlinear ones, rodas4 with "
                        "an MR damper")
    p.add_argument("--substeps", type=int,
                   help="integrator steps per sample with an MR damper (default: steps <= 0.1 ms)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a vehicle parameter (e.g. bs=1500) or b_min/b_max; repeatable")


def _scenario_args(p: argparse.ArgumentParser) -> None:
    _vehicle_args(p)
    p.add_argument("--road", default="iso8608", choices=list(ROADS))
    p.add_argument("--road-class", help="ISO 8608 class A..H (default C)")
    p.add_argument("--generator", choices=["harmonic", "white-noise"],
                   help="ISO 8608 road generator (default harmonic)")
    p.add_argument("--speed", type=float, help="vehicle speed [m/s] (bump, iso8608; default 20)")
    p.add_argument("--amplitude", type=float,
                   help="step height / sine amplitude / bump height [m] (default 0.07, 0.07, 0.05)")
    p.add_argument("--frequency", type=float, help="sine frequency [Hz] (default 1)")
    p.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    p.add_argument("--seed", type=int, help="ISO road seed (default 0)")
    p.add_argument("--backend", choices=["auto", "c", "vm"],
                   help="compiled C or the CasADi virtual machine (default auto: C if a "
                        "compiler works)")
    p.add_argument("--cache-dir", type=_path,
                   help="compiled-code cache (default $SEMIACTIVE_CACHE or the user cache "
                        "directory)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", type=_path, metavar="FILE", help="write a figure (png, pdf, svg)")
    _debug_arg(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="semiactive", description="Semi-active suspension design toolkit.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate one controller on one road")
    _scenario_args(sim)
    sim.add_argument("--controller", default="passive", choices=list(CONTROLLERS))
    sim.add_argument("--horizon", type=int,
                     help="MPC horizon [samples] (default 500, in 25 blocks)")
    sim.add_argument("--preview", action="store_true", help="MPC with road preview")
    sim.add_argument("--out", type=_path, metavar="FILE.csv", help="save the time series as CSV")
    cmp_ = sub.add_parser("compare", help="all controllers on one road: table and figure")
    _scenario_args(cmp_)
    cmp_.add_argument("--controllers", nargs="+", action=_Distinct, choices=list(CONTROLLERS),
                      help="default: every controller that runs on the vehicle")
    cmp_.add_argument("--no-bound", action="store_true",
                      help="skip the clairvoyant bound (an IPOPT solve of the whole road)")
    cmp_.set_defaults(plot=DEFAULT_COMPARE_PLOT)  # the comparison always draws its figure
    bnd = sub.add_parser("bound", help="the clairvoyant optimal bound on one road (IPOPT)")
    _scenario_args(bnd)
    bnd.set_defaults(dt=2e-3)
    dmp = sub.add_parser("damper", help="hysteresis loops of an MR damper model")
    dmp.add_argument("--model", default="spencer", choices=list(DAMPERS))
    dmp.add_argument("--frequency", type=float, default=2.5, help="stroke frequency [Hz]")
    dmp.add_argument("--amplitude", type=float, default=0.015, help="stroke amplitude [m]")
    dmp.add_argument("--voltage", type=float, nargs="+", action=_Distinct,
                     help="command voltages [V] (spencer: 0-2.25, default 0 0.75 1.5 2.25; "
                          "bingham and bouc-wen have no voltage input)")
    dmp.add_argument("--json", action="store_true", help="print one JSON object")
    dmp.add_argument("--plot", type=_path, metavar="FILE",
                     help="force-displacement and force-velocity")
    dmp.add_argument("--integrator", choices=list(IMPLICIT_METHODS),
                     help="implicit step (default per model: rodas4 for spencer, radau for "
                          "bouc-wen)")
    dmp.add_argument("--cache-dir", type=_path, help="compiled-code cache")
    _debug_arg(dmp)
    idf = sub.add_parser("identify", help="fit Bouc-Wen / Spencer parameters to a CSV record")
    idf.add_argument("--model", default="bouc-wen", choices=list(IDENTIFIABLE))
    idf.add_argument("data", type=_path, metavar="DATA.csv",
                     help="header t,x,v,force[,voltage] in SI (s, m, m/s, N, V)")
    idf.add_argument("--fixed", nargs="+", action=_Distinct, metavar="NAME",
                     help="parameters held at their initial values (replaces the default: "
                          "bouc-wen n A; spencer n A eta c1b)")
    idf.add_argument("--initial", action="append", default=[], metavar="NAME=VALUE",
                     help="initial guess of a parameter (SI; default the thesis value); "
                          "repeatable")
    idf.add_argument("--hessian", default="gauss-newton",
                     choices=["gauss-newton", "exact", "limited-memory"],
                     help="IPOPT second derivatives (default gauss-newton)")
    idf.add_argument("--substeps", type=int, default=1,
                     help="collocation intervals per sample (default 1)")
    idf.add_argument("--json", action="store_true", help="print one JSON object")
    _debug_arg(idf)
    rep = sub.add_parser("reproduce", help="the thesis' Tables 7.1-7.10, ours beside the thesis'")
    rep.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    rep.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default %(default)g)")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.add_argument("--plot", type=_path, metavar="FILE",
                     help="write the response figure (Figs. 6.16-6.23)")
    rep.add_argument("--cache-dir", type=_path, help="compiled-code cache")
    _debug_arg(rep)
    gen = sub.add_parser("codegen", help="the controller and the plant as C99 for an ECU or a "
                                         "HIL rig")
    _vehicle_args(gen)
    gen.add_argument("--controller", default="skyhook-continuous",
                     choices=compiled_laws(),
                     help="a compiled law (default skyhook-continuous)")
    gen.add_argument("--out", type=_path, metavar="DIR", required=True,
                     help="a new or empty folder (created), or one of an earlier export, "
                          "whose files are replaced; nothing else is touched")
    gen.add_argument("--prefix", default="sa", help="prefix of the C identifiers and files")
    gen.add_argument("--json", action="store_true", help="print one JSON object")
    _debug_arg(gen)
    _sweep_args(sub.add_parser("sweep", help="controllers x settings x ISO roads: a table of "
                                             "every run and the comfort / road-holding front"))
    return parser


def _sweep_args(p: argparse.ArgumentParser) -> None:
    """``semiactive sweep``: the product, where it runs, what it writes."""
    p.add_argument("--vehicle", default="quarter-car", choices=list(VEHICLES))
    p.add_argument("--damper", default="ideal", choices=list(CAR_DAMPERS),
                   help="suspension actuator (default ideal)")
    p.add_argument("--controllers", nargs="+", choices=list(CONTROLLERS),
                   default=list(compiled_laws()),
                   help="compiled laws (default: all but the MPC)")
    p.add_argument("--road-classes", nargs="+", default=["C"], metavar="CLASS",
                   help="ISO 8608 classes or ranges, e.g. A..E (default C)")
    p.add_argument("--speeds", nargs="+", type=float, default=[20.0], metavar="M_S",
                   help="vehicle speeds [m/s] (default 20)")
    p.add_argument("--seeds", type=int, default=1, help="road seeds 0..N-1 (default 1)")
    p.add_argument("--grid", action="append", default=[], metavar="FIELD=V1,V2,...",
                   help="values of a vehicle parameter (bs, ms...), b_min/b_max, or a "
                        "controller setting (c_sky, c_gnd, alpha, c_hyb, f_cross...); "
                        "repeatable")
    p.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    p.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default %(default)g)")
    p.add_argument("--out", type=_path, metavar="FILE",
                   help="the table (.parquet or .csv); finished tasks are kept in FILE.parts/ "
                        "and the same command resumes an interrupted sweep")
    p.add_argument("--backend", default="local", choices=list(BACKENDS),
                   help="local: this process on all cores; dask: a local Dask cluster, or "
                        "--scheduler's (default local)")
    p.add_argument("--scheduler", metavar="ADDR", help="a Dask scheduler (with --backend dask)")
    p.add_argument("--workers", type=int,
                   help="threads (local) or worker processes of the local Dask cluster "
                        "(default: every CPU)")
    p.add_argument("--task-runs", type=int, default=DEFAULT_CHUNK,
                   help=f"most runs per task (default {DEFAULT_CHUNK})")
    p.add_argument("--plot", type=_path, metavar="FILE", help="the Pareto front (png, pdf, svg)")
    p.add_argument("--bound", action="store_true",
                   help="add the clairvoyant bound per vehicle and road condition (IPOPT, "
                        "~10-20 s a road of 10 s)")
    p.add_argument("--bound-seeds", type=int, help="seeds the bound averages (default 1)")
    p.add_argument("--cache-dir", type=_path, help="compiled-code cache")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _debug_arg(p)
