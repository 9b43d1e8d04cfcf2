"""The ``nisynth`` command line.

``nisynth run|certify|kstar|analyse|simulate|prove|synthesize PROBLEM.toml [--json] [--out DIR]``.
``nisynth campaign PROBLEM.toml [--workers N] [--dask ADDRESS] [--resume] [--out DIR] [--json]``.

Every command prints one JSON object on stdout with ``--json``, also when it fails:
``{"error": {"message": ..., "type": ..., "exit": ...}}``; without ``--json`` an error is one
line on stderr. ``--debug`` (before or after the command) shows the traceback instead.
``--memory-limit SIZE`` (e.g. ``8G``; default 2G or ``NISYNTH_MEMORY_LIMIT``) bounds the
estimated memory of a network's analysis; larger problems are refused up front.

Exit status: 0 success; 2 bad input (problem file, arguments, output path); 1 internal
failure; 3 the command ran but found no design (``synthesize`` with status ``infeasible``,
``not_found`` or ``ill_posed``; the status and its reason are in the output); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import NisynthError

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_INTERNAL", "EXIT_BAD_INPUT", "EXIT_NO_DESIGN"]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_NO_DESIGN = 3

_EXIT_CODES = """exit status:
  0    success
  1    internal failure (rerun with --debug for the traceback)
  2    bad input: problem file, arguments or output path (the message names file, [table], key)
  3    ran but found no design (synthesize: status infeasible, not_found or ill_posed)
  130  interrupted

with --json exactly one JSON object is printed on stdout, also on error:
  {"error": {"message": "...", "type": "ProblemError", "exit": 2}}"""

#: (help line, description) of each command taking a problem file
_COMMANDS = {
    "run": (
        "run every stage the problem files configure and write a report",
        "Run every stage each problem file configures (certify; analyse and prove with [network]; "
        "synthesize with [requirements]; simulate with simulation tables) and write an HTML report, "
        "results.json and the figures to --out. Every file is validated before any work.",
    ),
    "certify": (
        "certify NI / SNI of a controller",
        "Certify NI, SNI, SSNI or lossless of a controller given by a problem file ([controller], "
        "[certify]), by --expr, or by --num/--den. Each property x method gives a verdict with "
        "a witness nisynth re-checks.",
    ),
    "kstar": (
        "exact critical gain k* of the formation loop",
        "Exact critical gain k* of the loop L_M (x) k C(s)/s. Reads [controller] and [network] "
        "(Assumption 1 must hold: L_M = L + P > 0); simulation tables are not built.",
    ),
    "analyse": (
        "k*, margins, decentralized gains and robustness",
        "k*, gain/phase/delay margins at the operating gain, single-agent losses (DIC), "
        "eigenvalue loci, NI margin, and robust k* with [uncertainty]. Reads [controller], "
        "[network], [analysis] (k | k_fraction, velocity, allow_unstable) and [uncertainty]; "
        "the operating gain defaults to the [simulation] gain, else a fraction of k*.",
    ),
    "simulate": (
        "simulate the problem's scenario",
        "Simulate the scenario of [formation], [reference], [agents], [[events]] and "
        "[simulation] on [network] with [controller]; --out saves the plots (checked before "
        "the simulation starts).",
    ),
    "prove": (
        "check the paper's claims exactly on the problem's data",
        "Check the paper's chain of results exactly on [controller] and [network], with the findings.",
    ),
    "synthesize": (
        "synthesize a certified SNI controller from [requirements]",
        "Synthesize a certified SNI controller meeting [requirements] (with [network], "
        "[uncertainty] and the simulation tables to verify it). Exit 3 when no design is "
        "found (the output says why).",
    ),
    "campaign": (
        "run the problem's [campaign]: scenario sweeps, locally or on Dask",
        "Run the scenario sweep of [campaign] (with [controller], [network] and the simulation "
        "tables): every scenario analysed and simulated, results table, summary and plots.",
    ),
}


class _UsageError(NisynthError):
    """A command line that argparse cannot parse."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # exit 2 (argparse's own convention), reported by main
        raise _UsageError(message)


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return n


def _default_problems() -> list[Path]:
    from .stages import default_problem_files

    return default_problem_files()


def _common(p: argparse.ArgumentParser, *, top: bool = False) -> None:
    """``--debug`` and ``--memory-limit``, accepted before and after the command (a subcommand's
    default must not override the value given before it, hence ``SUPPRESS``)."""
    p.add_argument(
        "--debug",
        action="store_true",
        default=False if top else argparse.SUPPRESS,
        help="show Python tracebacks on errors",
    )
    p.add_argument(
        "--memory-limit",
        metavar="SIZE",
        default=None if top else argparse.SUPPRESS,
        help="refuse problems whose analysis is estimated to need more memory, e.g. 8G "
        "(default 2G, or NISYNTH_MEMORY_LIMIT)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``nisynth`` (usage errors raise a :class:`NisynthError`)."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = _Parser(
        prog="nisynth",
        description="Negative-imaginary systems toolkit: certify, analyse, prove, "
        "simulate formation control of robot teams.",
        epilog=_EXIT_CODES,
        formatter_class=fmt,
    )
    _common(p, top=True)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name: str) -> argparse.ArgumentParser:
        helptext, desc = _COMMANDS[name]
        s = sub.add_parser(
            name, help=helptext, description=textwrap.fill(desc, 88), epilog=_EXIT_CODES, formatter_class=fmt
        )
        _common(s)
        return s

    json_help = "print the result (or the error) as one JSON object on stdout"
    r = add("run")
    r.add_argument(
        "problems", nargs="*", type=Path, help="problem files (default: the shipped reference problems)"
    )
    r.add_argument("--out", type=Path, default=Path("nisynth-report"), help="output directory")
    r.add_argument("--json", action="store_true", help="print results.json to stdout as well")

    c = add("certify")
    c.add_argument("problem", nargs="?", type=Path, help="problem file")
    c.add_argument("--num", nargs="+", type=float, help="numerator coefficients, highest power first")
    c.add_argument("--den", nargs="+", type=float, help="denominator coefficients, highest power first")
    c.add_argument("--expr", help="transfer function in s, e.g. '(s^2+s+1)/((s+1)(2s+1)(s^2+2s+5))'")
    c.add_argument(
        "--property",
        action="append",
        choices=["ni", "sni", "ssni", "lossless"],
        help="property to certify (repeatable; default from the problem, else ni and sni)",
    )
    c.add_argument(
        "--method",
        action="append",
        choices=["auto", "exact", "lmi", "spectral"],
        help="method (repeatable; default auto)",
    )
    c.add_argument("--json", action="store_true", help=json_help)

    for name in ("kstar", "analyse", "simulate", "prove", "synthesize"):
        s = add(name)
        s.add_argument("problem", type=Path, help="problem file (TOML)")
        s.add_argument("--json", action="store_true", help=json_help)
        if name in ("simulate", "synthesize"):
            s.add_argument("--out", type=Path, default=None, help="directory for plots")
    sub.choices["analyze"] = sub.choices["analyse"]

    g = add("campaign")
    g.add_argument("problem", type=Path, help="problem file (TOML) with a [campaign] table")
    g.add_argument("--workers", type=_positive_int, default=None, help="local processes (default: all cores)")
    g.add_argument(
        "--dask", metavar="ADDRESS", default=None, help="Dask scheduler address, e.g. tcp://host:8786"
    )
    g.add_argument("--resume", action="store_true", help="keep the scenarios already saved in --out")
    g.add_argument("--overwrite", action="store_true", help="replace a campaign already saved in --out")
    g.add_argument(
        "--out", type=Path, default=None, help="results folder (default: nisynth-campaign/<problem name>)"
    )
    g.add_argument("--no-plots", action="store_true", help="skip the summary plots")
    g.add_argument("--json", action="store_true", help=json_help)
    return p


def _dumps(payload: Any) -> str:
    """One JSON document: every value made JSON-ready first (arrays, fractions, non-finite floats)."""
    from .results import to_jsonable

    return json.dumps(to_jsonable(payload), indent=2, allow_nan=False)


def _emit(payload: dict, text: str, as_json: bool) -> None:
    if as_json:
        print(_dumps(payload))
    else:
        print(text)


def _check_out(out: Any, option: str = "--out") -> None:
    """Refuse an output directory that cannot be created or written, before any work."""
    from .errors import ArgumentError

    if out is None:
        return
    path = Path(out)
    if path.exists():
        if not path.is_dir():
            raise ArgumentError(f"{option} {path}: exists and is not a directory; give a directory")
        if not os.access(path, os.W_OK | os.X_OK):
            raise ArgumentError(f"{option} {path}: directory is not writable")
        return
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ArgumentError(f"{option} {path}: cannot create the directory, {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ArgumentError(f"{option} {path}: cannot create the directory, {parent} is not writable")


def _load(args: argparse.Namespace) -> Any:
    from .problem import load_problem

    return load_problem(args.problem, memory_limit=getattr(args, "memory_limit", None))


def _cmd_certify(args: argparse.Namespace) -> int:
    from . import stages
    from .lti import as_system
    from .problem import CertifySpec, parse_expr

    given = [args.problem is not None, args.expr is not None, args.num is not None or args.den is not None]
    if sum(given) != 1:
        raise NisynthError("give exactly one of PROBLEM.toml, --expr, or --num/--den")
    if args.problem is not None:
        prob = _load(args)
        system, spec, label = prob.controller, prob.certify, prob.name
        if system is None:  # a damping design for a plant: the plant is what there is to certify
            system, label = prob.plant, f"{prob.name}: plant"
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
    return EXIT_OK


def _cmd_stage(args: argparse.Namespace) -> int:
    from . import stages

    _check_out(getattr(args, "out", None))
    prob = _load(args)
    fn = {
        "kstar": stages.kstar_stage,
        "analyse": stages.analyse_stage,
        "analyze": stages.analyse_stage,
        "simulate": stages.simulate_stage,
        "prove": stages.prove_stage,
        "synthesize": stages.synthesize_stage,
    }[args.command]
    kwargs: dict[str, Any] = {}
    if args.command in ("simulate", "synthesize"):
        kwargs["out"] = args.out
    res = fn(prob, **kwargs)
    _emit(res["json"], res["text"], args.json)
    if args.command == "synthesize" and getattr(res["result"], "status", "optimal") != "optimal":
        if not args.json:
            print(
                f"nisynth: no design found (status {res['result'].status}): {res['result'].reason}",
                file=sys.stderr,
            )
        return EXIT_NO_DESIGN
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from .report import run_report

    _check_out(args.out)
    files = list(args.problems) or _default_problems()
    with _memory_limit_env(getattr(args, "memory_limit", None)):
        res = run_report(files, args.out, progress=not args.json)
    if args.json:
        print(_dumps(res["json"]))
    else:
        print(f"report written to {res['html']}")
    return EXIT_OK


def _cmd_campaign(args: argparse.Namespace) -> int:
    from .campaigns import campaign

    _check_out(args.out)
    prob = _load(args)
    out = args.out if args.out is not None else Path("nisynth-campaign") / prob.name
    res = campaign(
        prob,
        workers=args.workers,
        dask=args.dask,
        out=out,
        resume=args.resume,
        overwrite=args.overwrite,
        progress=not args.json,
        plots=not args.no_plots,
    )
    _emit(
        {**res.summary(), "table": str(Path(out) / "campaign.csv")},
        f"{res.explain()}\ntable, summary and plots in {out}",
        args.json,
    )
    return EXIT_OK


@contextmanager
def _memory_limit_env(value: Any):
    """``NISYNTH_MEMORY_LIMIT`` set to ``value`` (checked) while the block runs (for loaders
    that read the environment)."""
    if value is None:
        yield
        return
    from .problem import memory_limit

    old = os.environ.get("NISYNTH_MEMORY_LIMIT")
    os.environ["NISYNTH_MEMORY_LIMIT"] = str(memory_limit(value))
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("NISYNTH_MEMORY_LIMIT", None)
        else:
            os.environ["NISYNTH_MEMORY_LIMIT"] = old


def _fail(exc: BaseException | None, message: str, code: int, as_json: bool, kind: str = "error") -> int:
    """Report a failure: one JSON object on stdout with ``--json``, else one line on stderr."""
    msg = " ".join(message.split())
    if as_json:
        err = {"message": msg, "type": type(exc).__name__ if exc is not None else "UsageError", "exit": code}
        print(json.dumps({"error": err}, indent=2))
    else:
        print("nisynth: interrupted" if code == 130 else f"nisynth: {kind}: {msg}", file=sys.stderr)
    return code


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nisynth`` console script (returns the exit status, see the module
    docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    wants_json = "--json" in argv
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return _fail(None, str(exc), EXIT_BAD_INPUT, wants_json)
    as_json = bool(getattr(args, "json", False))
    handler = {"certify": _cmd_certify, "run": _cmd_run, "campaign": _cmd_campaign}.get(
        args.command, _cmd_stage
    )
    try:
        return handler(args)
    except NisynthError as exc:
        if args.debug:
            raise
        return _fail(exc, str(exc), EXIT_BAD_INPUT, as_json)
    except BrokenPipeError:  # output piped into a program that stopped reading (e.g. head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt as exc:
        return _fail(exc, "interrupted", 130, as_json, kind="interrupted")
    except OSError as exc:  # the file system refused a read or write: bad input, not a bug
        if args.debug:
            raise
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return _fail(exc, f"{where}{exc.strerror or exc}", EXIT_BAD_INPUT, as_json)
    except Exception as exc:  # an internal failure still gets one readable line
        if args.debug:
            raise
        return _fail(
            exc,
            f"{type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
            EXIT_INTERNAL,
            as_json,
            kind="internal error",
        )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
