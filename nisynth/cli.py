"""The ``nisynth`` command line.

``nisynth run|certify|kstar|analyse|simulate|prove|synthesize PROBLEM.toml [--json] [--out DIR]``.
``nisynth campaign PROBLEM.toml [--workers N] [--dask ADDRESS] [--resume] [--out DIR] [--json]``.
``--json`` prints one JSON object on stdout; errors go to stderr as one line with a
non-zero exit status (2 for bad input, 1 for an internal failure).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .errors import NisynthError

__all__ = ["main", "build_parser"]

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse's own convention)
        self.exit(EXIT_BAD_INPUT, f"nisynth: error: {message}\n")


def _default_problems() -> list[Path]:
    from .stages import default_problem_files

    return default_problem_files()


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="nisynth", description="Negative-imaginary systems toolkit: certify, analyse, prove, "
                "simulate formation control of robot teams.")
    p.add_argument("--debug", action="store_true", help="show Python tracebacks on errors")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run every stage the problem files configure and write a report")
    r.add_argument("problems", nargs="*", type=Path,
                   help="problem files (default: the shipped reference problems)")
    r.add_argument("--out", type=Path, default=Path("nisynth-report"), help="output directory")
    r.add_argument("--json", action="store_true", help="print results.json to stdout as well")

    c = sub.add_parser("certify", help="certify NI / SNI of a controller")
    c.add_argument("problem", nargs="?", type=Path, help="problem file")
    c.add_argument("--num", nargs="+", type=float, help="numerator coefficients, highest power first")
    c.add_argument("--den", nargs="+", type=float, help="denominator coefficients, highest power first")
    c.add_argument("--expr", help="transfer function in s, e.g. '(s^2+s+1)/((s+1)(2s+1)(s^2+2s+5))'")
    c.add_argument("--property", action="append", choices=["ni", "sni", "ssni", "lossless"],
                   help="property to certify (repeatable; default from the problem, else ni and sni)")
    c.add_argument("--method", action="append", choices=["auto", "exact", "lmi", "spectral"],
                   help="method (repeatable; default auto)")
    c.add_argument("--json", action="store_true")

    for name, helptext in (("kstar", "exact critical gain k* of the formation loop"),
                           ("analyse", "k*, margins, decentralized gains and robustness"),
                           ("simulate", "simulate the problem's scenario"),
                           ("prove", "check the paper's claims exactly on the problem's data"),
                           ("synthesize", "synthesize a certified SNI controller from [requirements]")):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("problem", type=Path)
        s.add_argument("--json", action="store_true")
        if name in ("simulate", "synthesize"):
            s.add_argument("--out", type=Path, default=None, help="directory for plots")
    sub.choices["analyze"] = sub.choices["analyse"]

    g = sub.add_parser("campaign", help="run the problem's [campaign]: scenario sweeps, locally or on Dask")
    g.add_argument("problem", type=Path)
    g.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    g.add_argument("--dask", metavar="ADDRESS", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    g.add_argument("--resume", action="store_true", help="keep the scenarios already saved in --out")
    g.add_argument("--out", type=Path, default=None,
                   help="results folder (default: nisynth-campaign/<problem name>)")
    g.add_argument("--no-plots", action="store_true", help="skip the summary plots")
    g.add_argument("--json", action="store_true")
    return p


def _emit(payload: dict, text: str, as_json: bool) -> None:
    if as_json:
        print(json.dumps(payload, indent=2))
    else:
        print(text)


def _cmd_certify(args: argparse.Namespace) -> int:
    from . import stages
    from .lti import as_system
    from .problem import CertifySpec, load_problem, parse_expr

    given = [args.problem is not None, args.expr is not None,
             args.num is not None or args.den is not None]
    if sum(given) != 1:
        raise NisynthError("give exactly one of PROBLEM.toml, --expr, or --num/--den")
    if args.problem is not None:
        prob = load_problem(args.problem)
        system, spec, label = prob.controller, prob.certify, prob.name
    else:
        if args.expr is not None:
            system = as_system(parse_expr(args.expr))
            label = args.expr
        else:
            if args.num is None or args.den is None:
                raise NisynthError("--num and --den must be given together")
            system = as_system((args.num, args.den))
            label = f"num={args.num} den={args.den}"
        spec = CertifySpec()
    if args.property:
        spec = CertifySpec(tuple(args.property), spec.methods)
    if args.method:
        spec = CertifySpec(spec.properties, tuple(args.method))
    res = stages.certify_stage(system, spec)
    text = "\n\n".join(c.explain() for c in res["certificates"])
    _emit({"system": label, **res["json"]}, f"{label}\n{text}", args.json)
    return 0


def _cmd_stage(args: argparse.Namespace) -> int:
    from . import stages
    from .problem import load_problem

    prob = load_problem(args.problem)
    fn = {"kstar": stages.kstar_stage, "analyse": stages.analyse_stage, "analyze": stages.analyse_stage,
          "simulate": stages.simulate_stage, "prove": stages.prove_stage,
          "synthesize": stages.synthesize_stage}[args.command]
    kwargs: dict[str, Any] = {}
    if args.command in ("simulate", "synthesize"):
        kwargs["out"] = args.out
    res = fn(prob, **kwargs)
    _emit(res["json"], res["text"], args.json)
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from .report import run_report

    files = list(args.problems) or _default_problems()
    res = run_report(files, args.out, progress=not args.json)
    if args.json:
        print(json.dumps(res["json"], indent=2))
    else:
        print(f"report written to {res['html']}")
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from .campaigns import campaign
    from .problem import load_problem

    prob = load_problem(args.problem)
    out = args.out if args.out is not None else Path("nisynth-campaign") / prob.name
    res = campaign(prob, workers=args.workers, dask=args.dask, out=out, resume=args.resume,
                   progress=not args.json, plots=not args.no_plots)
    _emit({**res.summary(), "table": str(Path(out) / "campaign.csv")},
          f"{res.explain()}\ntable, summary and plots in {out}", args.json)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nisynth`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = {"certify": _cmd_certify, "run": _cmd_run}.get(args.command, _cmd_stage)
    if args.command == "campaign":
        handler = _cmd_campaign
    try:
        return handler(args)
    except NisynthError as exc:
        if args.debug:
            raise
        msg = " ".join(str(exc).split())
        print(f"nisynth: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into a program that stopped reading (e.g. head)
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("nisynth: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal failure still gets one readable line
        if args.debug:
            raise
        msg = " ".join(f"{type(exc).__name__}: {exc}".split())
        print(f"nisynth: internal error: {msg} (rerun with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
