"""The ``etop`` command line: a thin layer over the library.

Every command prints one line ``etop: error: ...`` on stderr and exits with status 2 on bad
input (``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
import traceback
from collections.abc import Sequence
from pathlib import Path

from etop import cli_batch
from etop.cli_batch import nonempty
from etop.cli_process import EXIT_TERMINATED, Terminated, command_process
from etop.errors import EtopError
from etop.evaluate import Evaluation, evaluate
from etop.generator import SCALES, generate
from etop.instance import Instance
from etop.io import (
    check_output_file,
    instance_to_dict,
    load_plan,
    save_instance,
    save_plan,
)
from etop.plan import Plan
from etop.result import Result, Status
from etop.solvers import RESERVED_PARAMS, get_solver, solvers
from etop.suites import SUITES, resolve_instance, suite

IMAGE_SUFFIXES = (".png", ".pdf", ".svg")
EXIT_BAD_INPUT = 2
#: Line width of the ``etop solvers`` listing.
LISTING_WIDTH = 100
EXIT_INTERNAL = 3


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line, like every other etop error."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise EtopError(f"{message} (see '{self.prog} --help')")


def parse_params(pairs: Sequence[str]) -> dict[str, str]:
    """``["key=value", ...]`` to a dict of strings (the solver's Param types convert them).

    The seed and the time limit have their own options: as ``--param`` they would reach the
    solver twice."""
    params: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise EtopError(f"--param expects key=value, got {pair!r}")
        if key in RESERVED_PARAMS:
            raise EtopError(f"--param {pair}: {key} is not a solver parameter; use "
                            f"--{key.replace('_', '-')}")
        params[key] = value.strip()
    return params


# ---- commands ------------------------------------------------------------------------------
def cmd_generate(args: argparse.Namespace) -> int:
    instance = generate(args.scale, args.seed, num_uavs=args.uavs, num_targets=args.targets,
                        map_size=args.map_size, tmax=args.tmax, name=args.name)
    if args.output:
        save_instance(instance, args.output)
        print(f"wrote {args.output}: {instance!r}", file=sys.stderr)
    else:
        print(json.dumps(instance_to_dict(instance), indent=1))
    return 0


def cmd_suite(args: argparse.Namespace) -> int:
    out = Path(args.output)
    for instance in suite(args.name):
        save_instance(instance, out / f"{instance.name}.json")
        print(out / f"{instance.name}.json")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    instance = resolve_instance(args.instance)
    reachable = instance.reachable.any(axis=0)
    speeds = ", ".join(f"{s:g}" for s in instance.speeds)
    print(f"instance      {instance.name}")
    print(f"UAVs K        {instance.num_uavs} (speeds {speeds})")
    print(f"targets n     {instance.n}")
    print(f"tmax          {instance.tmax:g}")
    print(f"total reward  {instance.total_reward:g}")
    print(f"reachable     {int(reachable.sum())} of {instance.n} targets by some UAV "
          f"(reward {instance.reachable_reward:g})")
    if instance.end is not None:
        print(f"end point     ({instance.end[0]:g}, {instance.end[1]:g})")
    return 0


def plan_argument(path: str, instance: Instance) -> tuple[Plan, Evaluation]:
    """A plan file and its evaluation; EtopError when the plan does not fit the instance
    (unknown or repeated target, wrong number of routes): that is bad input, not an
    infeasible plan."""
    plan = load_plan(path)
    if plan.instance and plan.instance != instance.name:
        print(f"etop: warning: {path} was made for instance {plan.instance!r}, not "
              f"{instance.name!r}", file=sys.stderr)
    evaluation = evaluate(instance, plan)
    if not evaluation.structurally_valid:
        first = next(v for v in evaluation.violations if v.kind != "over_time")
        raise EtopError(f"{path}: {first.message}")
    return plan, evaluation


def cmd_evaluate(args: argparse.Namespace) -> int:
    instance = resolve_instance(args.instance)
    plan, evaluation = plan_argument(args.plan, instance)
    if args.json:
        data = evaluation.to_dict()
        print(json.dumps({key: data[key] for key in
                          ("reward", "feasible", "route_times", "violations")}))
    else:
        print(f"reward {evaluation.reward:g} of {instance.total_reward:g}; "
              f"{'feasible' if evaluation.feasible else 'INFEASIBLE'}")
        for k, (time, route) in enumerate(zip(evaluation.route_times, plan.routes,
                                              strict=False)):
            print(f"  UAV {k} (speed {instance.speeds[k]:g}): time {time:.4f} of "
                  f"{instance.tmax:g}, {len(route)} targets {list(route)}")
        for violation in evaluation.violations:
            print(f"  violation: {violation.message}")
    return 0 if evaluation.feasible else 1


def _print_result(result: Result) -> None:
    bound = "" if result.bound is None else (
        f", bound {result.bound:g}, gap {100 * (result.gap or 0.0):.2f}%")
    print(f"{result.instance}: {result.method} {result.status}, reward {result.reward:g}"
          f"{bound}, {result.seconds:.2f} s")
    if result.message:
        print(f"  {result.message}")
    for k, route in enumerate(result.routes):
        print(f"  UAV {k}: {route}")


def cmd_solve(args: argparse.Namespace) -> int:
    instance = resolve_instance(args.instance)
    if args.output:
        check_output_file(args.output)  # before the run, so that no result is lost
    params: dict[str, object] = dict(parse_params(args.param))
    if args.warm_start:
        params["warm_start"] = load_plan(args.warm_start).as_lists()
    solver = get_solver(args.method)
    result = solver(instance, seed=args.seed, time_limit=args.time_limit, **params)
    if args.seed is not None and solver.deterministic:  # (after the call: it checks the seed)
        print(f"etop: note: method {solver.name!r} is deterministic: --seed changes nothing",
              file=sys.stderr)
    if args.output:
        save_plan(result.plan, args.output, instance.name)
    if args.json:
        print(result.to_json())
    else:
        _print_result(result)
    return 0 if result.status != Status.ERROR else 1


def cmd_bound(args: argparse.Namespace) -> int:
    instance = resolve_instance(args.instance)
    result = get_solver(args.method)(instance, time_limit=args.time_limit)
    source = result.stats.get("bound_source", "unknown")
    if result.bound is None:
        raise EtopError(f"method {args.method!r} computed no bound")
    print(f"{instance.name}: reachable-reward bound {instance.reachable_reward:g}")
    print(f"{instance.name}: bound {result.bound:g} ({source}); best plan {result.reward:g}; "
          f"{result.status}, {result.seconds:.2f} s")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from etop.plotting import plot_plan  # matplotlib loads only for this command

    output = check_output_file(args.output)
    if output.suffix.lower() not in IMAGE_SUFFIXES:
        raise EtopError(f"{output}: the plot is written as an image; name it "
                        f"{' or '.join(IMAGE_SUFFIXES)}")
    instance = resolve_instance(args.instance)
    plan = plan_argument(args.plan, instance)[0] if args.plan else None
    ax = plot_plan(instance, plan)
    output.parent.mkdir(parents=True, exist_ok=True)
    ax.figure.savefig(output, dpi=120, bbox_inches="tight")
    print(f"wrote {output}", file=sys.stderr)
    return 0


def cmd_solvers(args: argparse.Namespace) -> int:
    for name in solvers():
        try:
            solver = get_solver(name)
        except EtopError as exc:
            print(f"{name:10s} (unavailable: {exc})")
            continue
        kind = "deterministic" if solver.deterministic else "seeded"
        if missing := solver.missing():
            kind += f"; needs {', '.join(missing)}: {solver.install}"
        print(textwrap.fill(f"{solver.description} [{kind}]", LISTING_WIDTH,
                            initial_indent=f"{name:10s} ", subsequent_indent=" " * 11))
        settings = {key: f"{key}={_default_text(solver.defaults[key])}"
                    for key in solver.params}
        width = max(map(len, settings.values()), default=0) + 2
        for key, spec in solver.params.items():
            accepted = spec.describe(optional=solver.defaults[key] is None)
            text = f"{spec.help}; {accepted}" if spec.help else accepted
            print(textwrap.fill(text, LISTING_WIDTH, initial_indent=" " * 4
                                + settings[key].ljust(width),
                                subsequent_indent=" " * (4 + width)))
    return 0


def _default_text(value: object) -> str:
    """A default as it is written after ``--param key=`` (``none`` for None)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return str(value).lower()
    return "''" if value == "" else str(value)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="etop", description="Extended Team Orienteering Problem toolkit: "
                     "proven optima, bounds, heuristics and gap reports.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("generate", help="generate a random instance (paper's distributions)")
    p.add_argument("--scale", default="small", help=f"{', '.join(SCALES)} (default small)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--uavs", type=int, help="override the number of UAVs K")
    p.add_argument("--targets", type=int, help="override the number of targets n")
    p.add_argument("--map-size", type=float, help="override the map size M")
    p.add_argument("--tmax", type=float, help="override T_max (default M/15)")
    p.add_argument("--name", help="instance name (default <scale>-seed<seed>)")
    p.add_argument("-o", "--output", type=nonempty, help="instance JSON file (default: print)")
    p.set_defaults(run=cmd_generate)

    p = sub.add_parser("suite", help="write a named suite's instances to a folder")
    p.add_argument("name", choices=sorted(SUITES))
    p.add_argument("-o", "--output", required=True, type=nonempty, help="folder")
    p.set_defaults(run=cmd_suite)

    p = sub.add_parser("show", help="summarise an instance")
    p.add_argument("instance", type=nonempty, help="instance file (etop JSON or Chao .txt) "
                   "or a name such as small-03 or p4.2.a")
    p.set_defaults(run=cmd_show)

    p = sub.add_parser("evaluate", help="score a plan; exit 0 feasible, 1 infeasible, 2 bad input")
    p.add_argument("instance", type=nonempty)
    p.add_argument("plan", type=nonempty, help="plan JSON file")
    p.add_argument("--json", action="store_true", help="print the evaluation as JSON")
    p.set_defaults(run=cmd_evaluate)

    p = sub.add_parser("solve", help="run one method on one instance")
    p.add_argument("instance", type=nonempty)
    p.add_argument("--method", "-m", required=True, help="solver name (see 'etop solvers')")
    p.add_argument("--time-limit", type=float, help="seconds")
    p.add_argument("--seed", type=int)
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="solver parameter, repeatable")
    p.add_argument("--warm-start", metavar="PLAN", type=nonempty,
                   help="plan JSON handed to the solver")
    p.add_argument("-o", "--output", type=nonempty, help="write the plan JSON here")
    p.add_argument("--json", action="store_true", help="print the Result JSON")
    p.set_defaults(run=cmd_solve)

    p = sub.add_parser("bound", help="the best upper bound etop can compute, with its source")
    p.add_argument("instance", type=nonempty)
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds (default 60)")
    p.add_argument("--method", default="exact", help="bounding solver (default exact)")
    p.set_defaults(run=cmd_bound)

    p = sub.add_parser("plot", help="draw an instance and a plan (the paper's Fig. 1)")
    p.add_argument("instance", type=nonempty)
    p.add_argument("plan", nargs="?", type=nonempty)
    p.add_argument("-o", "--output", required=True, type=nonempty, help="PNG file")
    p.set_defaults(run=cmd_plot)

    p = sub.add_parser("solvers", help="list the available methods and their parameters")
    p.set_defaults(run=cmd_solvers)

    cli_batch.add_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        with command_process():
            args = build_parser().parse_args(argv)
            return args.run(args)
    except EtopError as exc:
        if debug:
            traceback.print_exc()
        print(f"etop: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # a path the user gave cannot be read or written
        if debug:
            traceback.print_exc()
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"etop: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("etop: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("etop: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except Exception as exc:  # a bug in etop or a plug-in: one line unless --debug
        if debug:
            traceback.print_exc()
        print(f"etop: internal error: {type(exc).__name__}: {exc} (rerun with --debug)",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
