"""Problem files: one TOML document describing a controller, a network, and what to do with them.

A problem file has one table per concern; every table is optional except ``[controller]``::

    [problem]      name, description
    [controller]   num + den | expr | A, B, C, D ; name
    [certify]      properties = ["ni", "sni"], methods = ["auto"]
    [network]      agents, edges, pinning, shape  (parsed by nisynth.network)
    [analysis]     k | k_fraction, velocity
    [uncertainty]  family and parameter box  (parsed by nisynth.analysis.uncertainty)
    [formation] [reference] [agents] [[events]] [simulation]   (parsed by nisynth.sim)
    [requirements] what a synthesized controller must meet  (parsed by nisynth.synthesis)
    [campaign]     scenario sweeps: grid / seeded random  (parsed by nisynth.campaigns)

Unknown tables and keys, and bad values, raise :class:`nisynth.errors.ProblemError` naming the
file, the table and the key. Only this module (with ``report.py`` and ``cli.py``) touches files.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ModelError, NetworkError, NisynthError, ProblemError
from .lti import LTISystem, as_system

__all__ = ["Problem", "load_problem", "parse_problem", "controller_from_dict", "parse_expr",
           "SIM_SECTIONS", "SECTIONS"]

#: sections read by the simulator's parser (nisynth.sim.scenario_from_dict)
SIM_SECTIONS = ("formation", "reference", "agents", "events", "simulation")
#: every section a problem file may have
SECTIONS = ("problem", "controller", "certify", "network", "analysis", "uncertainty", *SIM_SECTIONS,
            "requirements", "campaign")

_CERT_PROPS = ("ni", "sni", "ssni", "lossless")
_CERT_METHODS = ("auto", "exact", "lmi", "spectral")


@dataclass(frozen=True)
class CertifySpec:
    """What ``[certify]`` asks for: properties x methods."""

    properties: tuple[str, ...] = ("ni", "sni")
    methods: tuple[str, ...] = ("auto",)


@dataclass(frozen=True)
class AnalysisSpec:
    """``[analysis]``: the operating gain and the target velocity for the ramp lag."""

    k: float | None = None
    k_fraction: float | None = None
    velocity: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class Problem:
    """A loaded problem file (immutable).

    Attributes
    ----------
    name, description : str
    path : pathlib.Path or None
    controller : LTISystem
        The distributed controller C(s).
    certify : CertifySpec
    network : nisynth.network.Network or None
    analysis : AnalysisSpec
    uncertainty : object or None
        An uncertainty family (``nisynth.analysis.uncertainty``).
    scenario : object or None
        The simulation scenario (``nisynth.sim.Scenario``) when simulation tables exist.
    requirements : object or None
        Synthesis requirements (``nisynth.synthesis.Requirements``) from ``[requirements]``.
    raw : dict
        The parsed TOML document.
    campaign : nisynth.campaigns.Sweep or None
        The scenario sweep of a ``[campaign]`` section.
    """

    name: str
    description: str
    path: Path | None
    controller: LTISystem
    certify: CertifySpec = field(default_factory=CertifySpec)
    network: Any = None
    analysis: AnalysisSpec = field(default_factory=AnalysisSpec)
    uncertainty: Any = None
    scenario: Any = None
    raw: dict = field(default_factory=dict, repr=False)
    requirements: Any = None
    campaign: Any = None

    @property
    def stages(self) -> tuple[str, ...]:
        """Stages this problem configures, in pipeline order."""
        st = ["certify"]
        if self.network is not None:
            st += ["analyse", "prove"]
        if getattr(self, "requirements", None) is not None:
            st.append("synthesize")
        if self.scenario is not None:
            st.append("simulate")
        return tuple(st)


# --------------------------------------------------------------------- helpers
def _keys(table: Any, allowed: tuple[str, ...], section: str, file: str | None) -> dict:
    if not isinstance(table, dict):
        raise ProblemError(f"must be a table, got {type(table).__name__}", file=file, section=section)
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise ProblemError(f"unknown key(s) {bad}; allowed: {sorted(allowed)}", file=file,
                           section=section, key=bad[0])
    return table


def _number(v: Any, section: str, key: str, file: str | None, *, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProblemError(f"must be a number, got {v!r}", file=file, section=section, key=key)
    x = float(v)
    if x != x or x in (float("inf"), float("-inf")):
        raise ProblemError(f"must be finite, got {v!r}", file=file, section=section, key=key)
    if positive and x <= 0:
        raise ProblemError(f"must be > 0, got {v!r}", file=file, section=section, key=key)
    return x


def parse_expr(text: str):
    """Parse a rational function of ``s`` written like ``(s^2+s+1)/((s+1)(2s+1))``.

    ``^`` means power and implicit multiplication is allowed; decimals are kept exact
    (``0.1`` becomes ``1/10``) so that the exact certifier sees the number the user wrote.
    """
    import sympy as sp
    from sympy.parsing.sympy_parser import (
        convert_xor,
        implicit_multiplication_application,
        rationalize,
        standard_transformations,
    )
    from sympy.parsing.sympy_parser import parse_expr as _parse

    s = sp.Symbol("s")
    tr = standard_transformations + (implicit_multiplication_application, convert_xor, rationalize)
    try:
        expr = _parse(str(text), local_dict={"s": s}, transformations=tr, evaluate=True)
    except Exception as exc:  # sympy raises many types here; report one clear error
        raise ModelError(f"cannot parse expression {text!r}: {exc}") from exc
    extra = {str(x) for x in expr.free_symbols} - {"s"}
    if extra:
        raise ModelError(f"expression {text!r} uses unknown symbol(s) {sorted(extra)}; only s is allowed")
    return expr


def controller_from_dict(table: dict, *, file: str | None = None, section: str = "controller") -> LTISystem:
    """Build the controller from a ``[controller]`` table (num/den, expr, or A/B/C/D)."""
    t = _keys(table, ("num", "den", "expr", "A", "B", "C", "D", "name"), section, file)
    name = str(t.get("name", ""))
    forms = [f for f, ks in (("tf", ("num", "den")), ("expr", ("expr",)), ("ss", ("A", "B", "C", "D")))
             if any(k in t for k in ks)]
    if len(forms) != 1:
        raise ProblemError("give exactly one of num+den, expr, or A+B+C+D"
                           + (f" (found {forms})" if forms else ""), file=file, section=section)
    try:
        if forms[0] == "tf":
            for k in ("num", "den"):
                if k not in t:
                    raise ProblemError("num and den must both be given", file=file, section=section, key=k)
                if not isinstance(t[k], list) or not t[k]:
                    raise ProblemError(f"must be a non-empty list of coefficients, got {t[k]!r}",
                                       file=file, section=section, key=k)
            return as_system((t["num"], t["den"]), name=name)
        if forms[0] == "expr":
            return as_system(parse_expr(t["expr"]), name=name)
        missing = [k for k in "ABCD" if k not in t]
        if missing:
            raise ProblemError(f"state-space form needs A, B, C, D; missing {missing}", file=file,
                               section=section, key=missing[0])
        return as_system((t["A"], t["B"], t["C"], t["D"]), name=name)
    except ModelError as exc:
        key = {"tf": "num", "expr": "expr", "ss": "A"}[forms[0]]
        raise ProblemError(str(exc), file=file, section=section, key=key) from exc


def _certify_spec(table: dict, file: str | None) -> CertifySpec:
    t = _keys(table, ("properties", "methods", "method"), "certify", file)
    props = t.get("properties", ["ni", "sni"])
    if isinstance(props, str):
        props = [props]
    if not isinstance(props, list) or not props:
        raise ProblemError(f"must be a non-empty list, got {props!r}", file=file, section="certify",
                           key="properties")
    for p in props:
        if p not in _CERT_PROPS:
            raise ProblemError(f"unknown property {p!r}; allowed {list(_CERT_PROPS)}", file=file,
                               section="certify", key="properties")
    if "method" in t and "methods" in t:
        raise ProblemError("give method or methods, not both", file=file, section="certify", key="method")
    methods = t.get("methods", [t["method"]] if "method" in t else ["auto"])
    if isinstance(methods, str):
        methods = [methods]
    for m in methods:
        if m not in _CERT_METHODS:
            raise ProblemError(f"unknown method {m!r}; allowed {list(_CERT_METHODS)}", file=file,
                               section="certify", key="methods")
    return CertifySpec(tuple(props), tuple(methods))


def _analysis_spec(table: dict, file: str | None) -> AnalysisSpec:
    t = _keys(table, ("k", "k_fraction", "velocity"), "analysis", file)
    if "k" in t and "k_fraction" in t:
        raise ProblemError("give k or k_fraction, not both", file=file, section="analysis", key="k")
    k = _number(t["k"], "analysis", "k", file, positive=True) if "k" in t else None
    kf = None
    if "k_fraction" in t:
        kf = _number(t["k_fraction"], "analysis", "k_fraction", file, positive=True)
    v = None
    if "velocity" in t:
        vv = t["velocity"]
        if not isinstance(vv, list) or len(vv) != 2:
            raise ProblemError(f"must be [vx, vy], got {vv!r}", file=file, section="analysis", key="velocity")
        v = tuple(_number(x, "analysis", "velocity", file) for x in vv)
    return AnalysisSpec(k, kf, v)


# ---------------------------------------------------------------------- loading
def parse_problem(doc: dict, *, path: str | Path | None = None) -> Problem:
    """Build a :class:`Problem` from a parsed TOML document."""
    file = str(path) if path is not None else None
    if not isinstance(doc, dict):
        raise ProblemError("problem document must be a table", file=file)
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise ProblemError(f"unknown section [{unknown[0]}]; known sections: {list(SECTIONS)}",
                           file=file, section=unknown[0])
    meta = _keys(doc.get("problem", {}), ("name", "description"), "problem", file)
    if "controller" not in doc:
        raise ProblemError("missing required section [controller]", file=file, section="controller")
    controller = controller_from_dict(doc["controller"], file=file)
    cert = _certify_spec(doc.get("certify", {}), file)
    network = None
    if "network" in doc:
        from .network import network_from_dict

        try:
            network = network_from_dict(doc["network"], file=file)
        except NetworkError as exc:
            raise ProblemError(str(exc), file=file, section="network") from exc
    analysis = _analysis_spec(doc.get("analysis", {}), file)
    uncertainty = None
    if "uncertainty" in doc:
        from .analysis.uncertainty import family_from_dict

        uncertainty = family_from_dict(doc["uncertainty"], file=file)
    scenario = None
    if any(s in doc for s in SIM_SECTIONS):
        if network is None:
            raise ProblemError("simulation sections need a [network] section", file=file,
                               section=next(s for s in SIM_SECTIONS if s in doc))
        from .sim import scenario_from_dict

        scenario = scenario_from_dict(doc, controller=controller, network=network, file=file)
    campaign = None
    if "campaign" in doc:
        from .campaigns.sweep import sweep_from_dict

        campaign = sweep_from_dict(doc["campaign"], file=file)
    requirements = None
    if "requirements" in doc:
        from .synthesis.requirements import requirements_from_dict

        requirements = requirements_from_dict(doc["requirements"], file=file, network=network,
                                              uncertainty=uncertainty, reference=controller,
                                              scenario=scenario)
    name = str(meta.get("name") or (Path(file).stem if file else "problem"))
    return Problem(name, str(meta.get("description", "")), Path(file) if file else None, controller,
                   cert, network, analysis, uncertainty, scenario, doc, requirements=requirements,
                   campaign=campaign)


def load_problem(path: str | Path) -> Problem:
    """Read and validate a TOML problem file (see the module docstring for its tables)."""
    p = Path(path)
    if not p.is_file():
        raise ProblemError("no such problem file", file=str(p))
    try:
        with p.open("rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(f"not valid TOML: {exc}", file=str(p)) from exc
    try:
        return parse_problem(doc, path=p)
    except ProblemError:
        raise
    except NisynthError as exc:
        raise ProblemError(str(exc), file=str(p)) from exc
