"""The ``semiactive`` command line: ``simulate``, ``compare``, ``bound``, ``damper``,
``identify`` and ``reproduce``.

Exit status and what goes to stderr:

* **0** — done.
* **2, bad input** — one line ``semiactive: error: …``: an argument argparse rejects; a
  ``ValueError`` (every check of the models, controllers and simulator raises one,
  including a run whose arrays would not fit in memory); an option that would be ignored
  (``--voltage`` for a damper without a voltage input, ``--seed`` for a non-ISO road…);
  a file the user named that cannot be read or written (``FileNotFoundError``,
  ``IsADirectoryError``, ``NotADirectoryError``, ``PermissionError`` on DATA.csv,
  ``--out``, ``--plot``, ``--cache-dir``).
* **1, internal failure** — one line ``semiactive: internal error while <step>: …``
  naming what was being done; ``--debug`` prints the traceback first. This covers
  generated code that could not be compiled or loaded (``BuildError``), IPOPT failing
  (``BoundError``, ``IdentificationError``), a run that went non-finite
  (``SimulationError``) and anything unexpected. ``SimulationError`` is not bad input:
  every input the checks accept (parameter signs, Nyquist, the integrator's stability
  at the step) is meant to simulate, so a non-finite run says that a check or a control
  law is wrong — nothing the user could correct in the arguments they typed — and it
  deserves the traceback and a report.
* **130** — interrupted (Ctrl-C); **141** — stdout closed early (``| head``), silently.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
from pathlib import Path

from ocp.codegen import CACHE_ENV, BuildError
from ocp.factory import (CAR_DAMPERS, CONTROLLERS, DAMPERS, ROADS, VEHICLES, make_controller,
                         make_road, make_vehicle, parse_overrides)
from ocp.integrators import IMPLICIT_METHODS, integrator_names
from ocp.optimize.bound import BoundError, clairvoyant_bound
from ocp.optimize.identify import MODELS as IDENTIFIABLE
from ocp.optimize.identify import IdentificationError, identify_csv
from ocp.plots import plot_comparison, plot_hysteresis, plot_reproduction, plot_result
from ocp.sim.damper import hysteresis_loop
from ocp.sim.simulate import SimulationError, simulate
from ocp.studies.compare import compare, comparison_table
from ocp.studies.reproduce import reproduce

__all__ = ["main"]

DEFAULT_COMPARE_PLOT = "semiactive_compare.png"
#: voltages of ``semiactive damper`` when --voltage is not given
DEFAULT_VOLTAGES = (0.0, 0.75, 1.5, 2.25)
#: ISO 8608 options and their defaults (given with another road, they are refused)
_ISO_OPTIONS = {"road_class": "C", "generator": "harmonic", "seed": 0}
#: what an internal failure of each kind was doing (else the command's current step)
_FAILING_STEP = {BuildError: "compiling generated C code", SimulationError: "simulating",
                 BoundError: "solving the clairvoyant bound",
                 IdentificationError: "identifying the damper parameters"}
#: file errors that are the user's when they concern a path the user named
_PATH_ERRORS = (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"semiactive: error: {message}\n")


class _Step:
    """What the command is doing now, to name it if it fails."""

    def __init__(self, now: str):
        self.now = now


def _debug_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--debug", action="store_true",
                   help="on an internal error, print the full traceback")


def _scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="quarter-car", choices=list(VEHICLES))
    p.add_argument("--road", default="iso8608", choices=list(ROADS))
    p.add_argument("--road-class", help="ISO 8608 class A..H (default C)")
    p.add_argument("--generator", choices=["harmonic", "white-noise"],
                   help="ISO 8608 road generator (default harmonic)")
    p.add_argument("--speed", type=float, help="vehicle speed [m/s] (bump, iso8608; default 20)")
    p.add_argument("--amplitude", type=float,
                   help="step height / sine amplitude / bump height [m] (default 0.07, 0.07, 0.05)")
    p.add_argument("--frequency", type=float, help="sine frequency [Hz] (default 1)")
    p.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    p.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default 0.001)")
    p.add_argument("--seed", type=int, help="ISO road seed (default 0)")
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
    p.add_argument("--backend", choices=["auto", "c", "vm"],
                   help="compiled C or the CasADi virtual machine (default auto: C if a "
                        "compiler works)")
    p.add_argument("--cache-dir", help="compiled-code cache (default $SEMIACTIVE_CACHE or the "
                                       "user cache directory)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE", help="write a figure (png, pdf, svg)")
    _debug_arg(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="semiactive", description="Semi-active suspension design toolkit.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate one controller on one road")
    _scenario_args(sim)
    sim.add_argument("--controller", default="passive", choices=list(CONTROLLERS))
    sim.add_argument("--horizon", type=int, help="MPC horizon [samples] (default 20)")
    sim.add_argument("--preview", action="store_true", help="MPC with road preview")
    sim.add_argument("--out", metavar="FILE.csv", help="save the time series as CSV")
    cmp_ = sub.add_parser("compare", help="all controllers on one road: table and figure")
    _scenario_args(cmp_)
    cmp_.add_argument("--controllers", nargs="+", choices=list(CONTROLLERS),
                      default=list(CONTROLLERS), help="default: all")
    cmp_.add_argument("--no-bound", action="store_true",
                      help="skip the clairvoyant bound (an IPOPT solve of the whole road)")
    cmp_.set_defaults(plot=None)
    bnd = sub.add_parser("bound", help="the clairvoyant optimal bound on one road (IPOPT)")
    _scenario_args(bnd)
    bnd.set_defaults(dt=2e-3)
    dmp = sub.add_parser("damper", help="hysteresis loops of an MR damper model")
    dmp.add_argument("--model", default="spencer", choices=list(DAMPERS))
    dmp.add_argument("--frequency", type=float, default=2.5, help="stroke frequency [Hz]")
    dmp.add_argument("--amplitude", type=float, default=0.015, help="stroke amplitude [m]")
    dmp.add_argument("--voltage", type=float, nargs="+",
                     help="command voltages [V] (spencer: 0-2.25, default 0 0.75 1.5 2.25; "
                          "bingham and bouc-wen have no voltage input)")
    dmp.add_argument("--json", action="store_true", help="print one JSON object")
    dmp.add_argument("--plot", metavar="FILE", help="force-displacement and force-velocity")
    dmp.add_argument("--integrator", choices=list(IMPLICIT_METHODS),
                     help="implicit step (default per model: rodas4 for spencer, radau for "
                          "bouc-wen)")
    dmp.add_argument("--cache-dir", help="compiled-code cache")
    _debug_arg(dmp)
    idf = sub.add_parser("identify", help="fit Bouc-Wen / Spencer parameters to a CSV record")
    idf.add_argument("--model", default="bouc-wen", choices=list(IDENTIFIABLE))
    idf.add_argument("data", metavar="DATA.csv",
                     help="header t,x,v,force[,voltage] in SI (s, m, m/s, N, V)")
    idf.add_argument("--fixed", nargs="+", metavar="NAME",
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
    rep.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default 0.001)")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.add_argument("--plot", metavar="FILE", help="write the response figure (Figs. 6.16-6.23)")
    rep.add_argument("--cache-dir", help="compiled-code cache")
    _debug_arg(rep)
    return parser


def _refuse_ignored(args) -> None:
    """Raise ``ValueError`` for a scenario option the command would silently ignore."""
    if args.road != "iso8608":
        for name in _ISO_OPTIONS:
            if getattr(args, name) is not None:
                raise ValueError(f"--{name.replace('_', '-')} applies to the iso8608 road, "
                                 f"not to the {args.road} road")
    if args.command == "bound":
        for name, why in (("integrator", "it uses the exact discretisation of the linear car"),
                          ("substeps", "it uses the exact discretisation of the linear car"),
                          ("backend", "IPOPT solves it; its runs use the default backend")):
            if getattr(args, name) is not None:
                raise ValueError(f"--{name} does not apply to bound: {why}")


def _scenario(args):
    _refuse_ignored(args)
    vehicle, actuators = make_vehicle(args.vehicle, parse_overrides(args.set), args.damper)
    iso = {k: default if getattr(args, k) is None else getattr(args, k)
           for k, default in _ISO_OPTIONS.items()}
    road = make_road(args.road, speed=args.speed, amplitude=args.amplitude,
                     frequency=args.frequency, **iso)
    options = dict(duration=args.duration, dt=args.dt, integrator=args.integrator,
                   substeps=args.substeps, backend=args.backend or "auto",
                   cache_dir=args.cache_dir)
    return vehicle, actuators, road, options


def _simulate(args, step: _Step) -> None:
    vehicle, actuators, road, options = _scenario(args)
    controller = make_controller(args.controller, vehicle, actuators, horizon=args.horizon,
                                 preview=args.preview)
    result = simulate(road, vehicle, controller, actuators=actuators, progress=not args.json,
                      **options)
    step.now = "writing the results"
    if args.out:
        result.to_csv(args.out)
    if args.plot:
        plot_result(result, args.plot)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return
    info = result.info
    steps = f", {info['substeps']} substeps" if info["substeps"] > 1 else ""
    print(f"{info['controller']} on {info['road']}, {vehicle.name} with {info['actuators']}, "
          f"{info['duration']:g} s at dt = {info['dt']:g} s "
          f"({info['integrator']}{steps}, {info['backend']} backend)")
    for key, value in result.metrics.items():
        print(f"  {key:32s} {value:.6g}")
    for i, name in enumerate(result.command_names):
        cmd = result.commands[:, i]
        print(f"  {'command ' + name:32s} mean {cmd.mean():.4g}, range {cmd.min():.4g} to "
              f"{cmd.max():.4g}")
    for label, path in (("time series", args.out), ("figure", args.plot)):
        if path:
            print(f"{label} written to {path}")


def _bound_of(vehicle, actuators, road, options, progress: bool):
    """The bound, with IPOPT's iteration bar on a terminal when ``progress``."""
    return clairvoyant_bound(road, vehicle, actuators=actuators, duration=options["duration"],
                             dt=options["dt"], cache_dir=options["cache_dir"],
                             progress=progress)


def _compare(args, step: _Step) -> None:
    vehicle, actuators, road, options = _scenario(args)
    names = ["passive"] + [n for n in args.controllers if n != "passive"]
    controllers = [make_controller(n, vehicle, actuators) for n in names]
    results = compare(controllers, road, vehicle, actuators=actuators,
                      progress=not args.json, **options)
    mr = [a.label for a in actuators if a.continuous]
    step.now = "solving the clairvoyant bound"
    bound = (None if args.no_bound or mr
             else _bound_of(vehicle, actuators, road, options, progress=not args.json))
    step.now = "writing the results"
    plot_path = args.plot or DEFAULT_COMPARE_PLOT
    plot_comparison(results + ([bound.result] if bound else []), plot_path)
    if args.json:
        runs = results + ([bound.result] if bound else [])
        print(json.dumps({r.info["controller"]: r.to_dict() for r in runs}, indent=2))
        return
    print(f"{road.describe()}, {vehicle.name}, {args.duration:g} s at dt = {args.dt:g} s"
          + (f", {', '.join(mr)}" if mr else "") + "\n")
    print(comparison_table(results, bound=bound))
    if mr and not args.no_bound:
        print("\n(no clairvoyant bound: it is posed for the ideal actuator)")
    print(f"\nfigure written to {plot_path}")


def _bound(args, step: _Step) -> None:
    vehicle, actuators, road, options = _scenario(args)
    bound = _bound_of(vehicle, actuators, road, options, progress=not args.json)
    step.now = "writing the results"
    if args.plot:
        plot_result(bound.result, args.plot)
    if args.json:
        print(json.dumps(bound.result.to_dict(), indent=2))
        return
    info = bound.result.info
    print(f"clairvoyant bound on {info['road']}, {vehicle.name}, {info['duration']:g} s at "
          f"dt = {info['dt']:g} s: IPOPT {info['solver_status']}, {info['iterations']} "
          f"iterations, {info['solve_seconds']:.2f} s")
    for key, value in bound.result.metrics.items():
        print(f"  {key:32s} {value:.6g}")


def _damper(args, step: _Step) -> None:
    damper = DAMPERS[args.model]()
    if damper.voltage_range[1] == 0.0 and args.voltage is not None:
        raise ValueError(f"--voltage does not apply to the {args.model} damper: it has no "
                         f"voltage input (its parameters are fitted at one current); use "
                         f"--model spencer")
    if damper.nz == 0 and args.integrator is not None:
        raise ValueError(f"--integrator does not apply to the {args.model} damper: its force "
                         f"is algebraic, it has no internal states to integrate")
    if args.voltage is not None:
        volts = args.voltage
    else:
        volts = DEFAULT_VOLTAGES if damper.voltage_range[1] > 0.0 else (0.0,)
    loops = [hysteresis_loop(damper, frequency=args.frequency, amplitude=args.amplitude,
                             voltage=v, integrator=args.integrator, cache_dir=args.cache_dir)
             for v in volts]
    step.now = "writing the results"
    if args.plot:
        plot_hysteresis(loops, args.plot)
    if args.json:
        print(json.dumps({"model": damper.name, "frequency": args.frequency,
                          "amplitude": args.amplitude, "integrator": loops[0].info["integrator"],
                          "dt": loops[0].info["dt"],
                          "peak_force": {f"{lp.voltage:g}": lp.peak_force for lp in loops}},
                         indent=2))
        return
    print(f"{damper.name} damper, {args.frequency:g} Hz, {args.amplitude:g} m stroke "
          f"({loops[0].info['integrator']}, dt = {loops[0].info['dt']:g} s)")
    for lp in loops:
        print(f"  {lp.voltage:5.2f} V   peak force {lp.peak_force:8.1f} N")


def _identify(args, step: _Step) -> None:
    initial = {}
    for name, value in parse_overrides(args.initial).items():
        try:
            initial[name] = float(value)
        except ValueError:
            raise ValueError(f"--initial {name}={value}: not a number") from None
    result = identify_csv(args.model, args.data, initial=initial or None, fixed=args.fixed,
                          hessian=args.hessian, substeps=args.substeps)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2, default=float))
        return
    print(result.text())


def _reproduce(args, step: _Step) -> None:
    rep = reproduce(duration=args.duration, dt=args.dt, progress=not args.json,
                    cache_dir=args.cache_dir)
    step.now = "writing the results"
    if args.plot:
        plot_reproduction(rep, args.plot)
    if args.json:
        print(json.dumps(rep.to_dict(), indent=2))
        return
    print(rep.text())
    if args.plot:
        print(f"\nfigure written to {args.plot}")


_COMMANDS = {"simulate": (_simulate, "simulating"),
             "compare": (_compare, "simulating the controllers"),
             "bound": (_bound, "solving the clairvoyant bound"),
             "damper": (_damper, "computing the hysteresis loops"),
             "identify": (_identify, "identifying the damper parameters"),
             "reproduce": (_reproduce, "reproducing the thesis' tables")}


def _one_line(exc: BaseException) -> str:
    """The exception's message on one line (CasADi's span dozens), at most 500 characters."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 500 else text[:499] + "\u2026"


def _user_paths(args):
    """``(files, folders)`` the user named: DATA.csv, --out, --plot; --cache-dir or
    ``$SEMIACTIVE_CACHE``."""
    files = [getattr(args, k, None) for k in ("data", "out", "plot")]
    if args.command == "compare":
        files.append(args.plot or DEFAULT_COMPARE_PLOT)
    folders = [getattr(args, "cache_dir", None) or os.environ.get(CACHE_ENV)]
    return ([Path(p).expanduser().resolve() for p in files if p],
            [Path(p).expanduser().resolve() for p in folders if p])


def _is_bad_path(exc: BaseException, args) -> bool:
    """Whether ``exc`` is a file error on a file the user named, or in or on the way to a
    folder the user named."""
    if not isinstance(exc, _PATH_ERRORS) or not isinstance(exc.filename, (str, os.PathLike)):
        return False
    failed = Path(exc.filename).expanduser().resolve()
    files, folders = _user_paths(args)
    return failed in files or any(failed == d or d in failed.parents or failed in d.parents
                                  for d in folders)


def main(argv=None) -> int:
    """Entry point of the ``semiactive`` console script; returns the exit status (module
    docstring: 2 bad input, 1 internal failure)."""
    args = build_parser().parse_args(argv)
    command, first_step = _COMMANDS[args.command]
    step = _Step(first_step)
    try:
        command(args, step)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
    except KeyboardInterrupt:
        print("semiactive: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (| head): nothing more to say
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 141
    except Exception as exc:  # noqa: BLE001 - every failure ends in one line
        if args.debug:
            traceback.print_exc()
        if isinstance(exc, ValueError) or _is_bad_path(exc, args):
            if isinstance(exc, _PATH_ERRORS):
                message = f"cannot use {exc.filename}: {exc.strerror}"
            else:
                message = _one_line(exc)
            print(f"semiactive: error: {message}", file=sys.stderr)
            return 2
        doing = next((v for k, v in _FAILING_STEP.items() if isinstance(exc, k)), step.now)
        hint = "" if args.debug else " (--debug prints the traceback)"
        print(f"semiactive: internal error while {doing}: {_one_line(exc)}{hint}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
