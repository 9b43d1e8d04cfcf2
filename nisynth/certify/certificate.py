"""Certificates: verdicts that carry their own evidence.

A :class:`Certificate` says whether a property holds, and why: the witness (LMI solution,
Sturm chain, violating frequency, ...), and every check that nisynth re-ran on that witness
with its own tolerances. ``verdict == "holds"`` is only ever produced when every check
passed with room; a marginal re-check gives ``"inconclusive"``.
"""

from __future__ import annotations

import html
import json
import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

import numpy as np

__all__ = ["Check", "Certificate", "Verdict", "to_jsonable", "combine_verdicts"]

Verdict = Literal["holds", "fails", "inconclusive"]
VERDICTS = ("holds", "fails", "inconclusive")


@dataclass(frozen=True)
class Check:
    """One re-verified condition.

    Attributes
    ----------
    name : str
        Short identifier, e.g. ``"Y > 0"``.
    passed : bool or None
        ``True`` passed with room, ``False`` violated, ``None`` marginal/undecided.
    value : float, str or None
        The measured quantity (e.g. ``lambda_min(Y)``), or an exact value as a string.
    tol : float or None
        Tolerance it was compared against.
    detail : str
        One sentence a person can read.
    """

    name: str
    passed: bool | None
    value: Any = None
    tol: float | None = None
    detail: str = ""

    def to_dict(self) -> dict:
        return {"name": self.name, "passed": self.passed, "value": to_jsonable(self.value),
                "tol": to_jsonable(self.tol), "detail": self.detail}


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`nisynth.certify`.

    Attributes
    ----------
    property : str
        ``"ni"``, ``"sni"``, ``"ssni"`` or ``"lossless"``.
    verdict : {"holds", "fails", "inconclusive"}
    method : str
        ``"exact"``, ``"lmi"``, ``"spectral"``, ``"auto"`` or ``"lemma1"``.
    witness : dict
        The evidence (arrays are read-only numpy arrays).
    checks : tuple of Check
        Every re-verified condition, in order.
    reasons : tuple of str
        Why the verdict is what it is (one line each).
    solver : dict
        Solver name, status, time, residuals, conditioning (LMI methods).
    parts : tuple of Certificate
        Sub-certificates (``"auto"`` and structured network certificates).
    system : dict
        Size of the system certified (n, inputs, outputs) and minimal-realization facts.
    """

    property: str
    verdict: Verdict
    method: str
    witness: dict = field(default_factory=dict)
    checks: tuple[Check, ...] = ()
    reasons: tuple[str, ...] = ()
    solver: dict = field(default_factory=dict)
    parts: tuple[Certificate, ...] = ()
    system: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")
        if self.verdict == "holds" and any(c.passed is not True for c in self.checks):
            bad = [c.name for c in self.checks if c.passed is not True]
            raise ValueError(f"a 'holds' certificate cannot contain failed/marginal checks {bad}")

    @property
    def holds(self) -> bool:
        """``True`` only for a verified ``"holds"`` verdict."""
        return self.verdict == "holds"

    def __bool__(self) -> bool:  # pragma: no cover - convenience
        return self.holds

    # ----------------------------------------------------------- rendering
    def explain(self) -> str:
        """Plain-text account of the verdict, its witness and checks."""
        lines = [f"{self.property.upper()}: {self.verdict} (method: {self.method})"]
        if self.system:
            lines.append("  system: " + ", ".join(f"{k}={_short(v)}" for k, v in self.system.items()))
        for r in self.reasons:
            lines.append(f"  - {r}")
        if self.checks:
            lines.append("  checks:")
            for c in self.checks:
                mark = {True: "ok  ", False: "FAIL", None: "??  "}[c.passed]
                val = "" if c.value is None else f" value={_short(c.value)}"
                tol = "" if c.tol is None else f" tol={c.tol:.3g}"
                det = f" — {c.detail}" if c.detail else ""
                lines.append(f"    [{mark}] {c.name}{val}{tol}{det}")
        if self.witness:
            lines.append("  witness: " + ", ".join(f"{k}={_short(v)}" for k, v in self.witness.items()))
        if self.solver:
            lines.append("  solver: " + ", ".join(f"{k}={_short(v)}" for k, v in self.solver.items()))
        for p in self.parts:
            lines.extend("  " + ln for ln in p.explain().splitlines())
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.explain()

    def _repr_html_(self) -> str:
        color = {"holds": "#1a7f37", "fails": "#cf222e", "inconclusive": "#9a6700"}[self.verdict]
        rows = "".join(
            f"<tr><td>{html.escape(c.name)}</td><td>{ {True: '✔', False: '✘', None: '?'}[c.passed]}</td>"
            f"<td>{html.escape(_short(c.value))}</td><td>{'' if c.tol is None else f'{c.tol:.3g}'}</td>"
            f"<td>{html.escape(c.detail)}</td></tr>" for c in self.checks)
        reasons = "".join(f"<li>{html.escape(r)}</li>" for r in self.reasons)
        parts = "".join(f"<div style='margin-left:1.5em'>{p._repr_html_()}</div>" for p in self.parts)
        table = (f"<table><tr><th>check</th><th></th><th>value</th><th>tol</th><th>detail</th></tr>"
                 f"{rows}</table>") if rows else ""
        return (f"<div><b>{html.escape(self.property.upper())}</b>: "
                f"<span style='color:{color};font-weight:bold'>{self.verdict}</span> "
                f"<i>({html.escape(self.method)})</i><ul>{reasons}</ul>{table}{parts}</div>")

    def to_dict(self) -> dict:
        """JSON-ready dictionary (arrays become nested lists, rationals strings)."""
        return {
            "property": self.property,
            "verdict": self.verdict,
            "holds": self.holds,
            "method": self.method,
            "reasons": list(self.reasons),
            "checks": [c.to_dict() for c in self.checks],
            "witness": to_jsonable(self.witness),
            "solver": to_jsonable(self.solver),
            "system": to_jsonable(self.system),
            "parts": [p.to_dict() for p in self.parts],
        }

    def to_json(self, **kw: Any) -> str:
        return json.dumps(self.to_dict(), **kw)


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.size <= 6:
            return np.array2string(v, precision=4, separator=", ")
        return f"array{v.shape}"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)) and len(v) > 6:
        return f"[{len(v)} items]"
    s = str(v)
    return s if len(s) <= 80 else s[:77] + "..."


def to_jsonable(obj: Any) -> Any:
    """Convert numpy, Fraction, sympy and dataclass-like objects to JSON-compatible data."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    if isinstance(obj, (complex, np.complexfloating)):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    if isinstance(obj, Fraction):
        return str(obj)
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
        return [to_jsonable(x) for x in obj.tolist()] if obj.ndim else to_jsonable(obj.item())
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [to_jsonable(v) for v in obj]
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    mod = type(obj).__module__ or ""
    if mod.startswith("sympy"):
        return str(obj)
    return str(obj)


def combine_verdicts(verdicts: list[str]) -> tuple[str, str]:
    """Combine independent methods' verdicts: agreement gives that verdict; a 'holds' and a
    'fails' together give 'inconclusive'; otherwise a verified verdict wins over
    'inconclusive'. Returns (verdict, reason)."""
    s = set(verdicts)
    if "holds" in s and "fails" in s:
        return "inconclusive", "methods disagree (one holds, one fails)"
    if "holds" in s:
        return "holds", "at least one method verified it and none refuted it"
    if "fails" in s:
        return "fails", "at least one method refuted it with a re-checked witness and none verified it"
    return "inconclusive", "no method could decide"
