"""The ``semiactive`` command line: ``simulate``, ``compare``, ``bound`` and ``reproduce``.

Bad input exits with status 2 and one line on stderr (``semiactive: error: …``).
"""
from __future__ import annotations

import argparse
import json
import sys

from ocp.factory import (CAR_DAMPERS, CONTROLLERS, DAMPERS, ROADS, VEHICLES, make_controller,
                         make_road, make_vehicle, parse_overrides)
from ocp.integrators import IMPLICIT_METHODS, integrator_names
from ocp.optimize.bound import clairvoyant_bound
from ocp.optimize.identify import MODELS as IDENTIFIABLE
from ocp.optimize.identify import identify_csv
from ocp.plots import plot_comparison, plot_hysteresis, plot_reproduction, plot_result
from ocp.sim.damper import hysteresis_loop
from ocp.sim.simulate import simulate
from ocp.studies.compare import compare, comparison_table
from ocp.studies.reproduce import reproduce

__all__ = ["main"]

DEFAULT_COMPARE_PLOT = "semiactive_compare.png"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"semiactive: error: {message}\n")


def _scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="quarter-car", choices=list(VEHICLES))
    p.add_argument("--road", default="iso8608", choices=list(ROADS))
    p.add_argument("--road-class", default="C", help="ISO 8608 class A..H (default C)")
    p.add_argument("--generator", default="harmonic", choices=["harmonic", "white-noise"],
                   help="ISO 8608 road generator")
    p.add_argument("--speed", type=float, help="vehicle speed [m/s] (bump, iso8608; default 20)")
    p.add_argument("--amplitude", type=float,
                   help="step height / sine amplitude / bump height [m] (default 0.07, 0.07, 0.05)")
    p.add_argument("--frequency", type=float, help="sine frequency [Hz] (default 1)")
    p.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    p.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default 0.001)")
    p.add_argument("--seed", type=int, default=0, help="ISO road seed (default 0)")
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
    p.add_argument("--backend", default="auto", choices=["auto", "c", "vm"])
    p.add_argument("--cache-dir", help="compiled-code cache (default $SEMIACTIVE_CACHE or the "
                                       "user cache directory)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE", help="write a figure (png, pdf, svg)")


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
    dmp.add_argument("--voltage", type=float, nargs="+", default=[0.0, 0.75, 1.5, 2.25],
                     help="command voltages [V] (Spencer: 0-2.25)")
    dmp.add_argument("--json", action="store_true", help="print one JSON object")
    dmp.add_argument("--plot", metavar="FILE", help="force-displacement and force-velocity")
    dmp.add_argument("--integrator", choices=list(IMPLICIT_METHODS),
                     help="implicit step (default per model: rodas4 for spencer, radau for "
                          "bouc-wen)")
    dmp.add_argument("--cache-dir", help="compiled-code cache")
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
    rep = sub.add_parser("reproduce", help="the thesis' Tables 7.1-7.10, ours beside the thesis'")
    rep.add_argument("--duration", type=float, default=10.0, help="run length [s] (default 10)")
    rep.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default 0.001)")
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.add_argument("--plot", metavar="FILE", help="write the response figure (Figs. 6.16-6.23)")
    rep.add_argument("--cache-dir", help="compiled-code cache")
    return parser


def _scenario(args):
    vehicle, actuators = make_vehicle(args.vehicle, parse_overrides(args.set), args.damper)
    road = make_road(args.road, road_class=args.road_class, speed=args.speed,
                     amplitude=args.amplitude, frequency=args.frequency, seed=args.seed,
                     generator=args.generator)
    options = dict(duration=args.duration, dt=args.dt, integrator=args.integrator,
                   substeps=args.substeps, backend=args.backend, cache_dir=args.cache_dir)
    return vehicle, actuators, road, options


def _simulate(args) -> None:
    vehicle, actuators, road, options = _scenario(args)
    controller = make_controller(args.controller, vehicle, actuators, horizon=args.horizon,
                                 preview=args.preview)
    result = simulate(road, vehicle, controller, actuators=actuators, progress=not args.json,
                      **options)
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


def _bound_of(vehicle, actuators, road, options):
    return clairvoyant_bound(road, vehicle, actuators=actuators, duration=options["duration"],
                             dt=options["dt"], cache_dir=options["cache_dir"])


def _compare(args) -> None:
    vehicle, actuators, road, options = _scenario(args)
    names = ["passive"] + [n for n in args.controllers if n != "passive"]
    controllers = [make_controller(n, vehicle, actuators) for n in names]
    results = compare(controllers, road, vehicle, actuators=actuators,
                      progress=not args.json, **options)
    mr = [a.label for a in actuators if a.continuous]
    bound = None if args.no_bound or mr else _bound_of(vehicle, actuators, road, options)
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


def _bound(args) -> None:
    vehicle, actuators, road, options = _scenario(args)
    bound = _bound_of(vehicle, actuators, road, options)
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


def _damper(args) -> None:
    damper = DAMPERS[args.model]()
    volts = args.voltage if damper.voltage_range[1] > 0 else [0.0]  # no voltage input
    loops = [hysteresis_loop(damper, frequency=args.frequency, amplitude=args.amplitude,
                             voltage=v, integrator=args.integrator, cache_dir=args.cache_dir)
             for v in volts]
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


def _identify(args) -> None:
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


def _reproduce(args) -> None:
    rep = reproduce(duration=args.duration, dt=args.dt, progress=not args.json,
                    cache_dir=args.cache_dir)
    if args.plot:
        plot_reproduction(rep, args.plot)
    if args.json:
        print(json.dumps(rep.to_dict(), indent=2))
        return
    print(rep.text())
    if args.plot:
        print(f"\nfigure written to {args.plot}")


def main(argv=None) -> int:
    """Entry point of the ``semiactive`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        commands = {"simulate": _simulate, "compare": _compare, "reproduce": _reproduce,
                    "bound": _bound, "damper": _damper, "identify": _identify}
        commands[args.command](args)
    except (ValueError, RuntimeError, OSError) as exc:  # SimulationError is a RuntimeError
        print(f"semiactive: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
