"""The SNI property of a rational SISO transfer function as proof steps.

The decision is nisynth's exact certifier (``nisynth.certify.certify(G, "sni",
method="exact")``: Sturm sequence of ``q(x)`` with ``Im(N(jw)D(-jw)) = -w q(w^2)`` and an exact
Hurwitz test of the denominator; docs/theory.md §5.4). This module only wraps its certificate as
:class:`~nisynth.proofs.proof.Step` objects. An independent cross-check (not deciding the
claim) counts the positive roots of ``q`` with sympy and the right-half-plane roots of the
denominator with an exact Routh array.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from ..poly import count_positive_roots
from .algebraic import rhp_count
from .inputs import RationalTF
from .loop import frequency_polys
from .proof import Step

__all__ = ["sni_certificate", "sni_step", "sni_detail_steps", "sni_crosscheck_step"]


def sni_certificate(tf: RationalTF) -> tuple[Any, str]:
    """Run the exact certifier; returns ``(certificate or None, reason when None)``."""
    try:
        from ..certify import certify
        from ..lti import as_system

        sys = as_system(
            ([sp.Rational(c) for c in tf.num.all_coeffs()], [sp.Rational(c) for c in tf.den.all_coeffs()])
        )
        return certify(sys, "sni", method="exact"), ""
    except ImportError as exc:  # the exact certifier module is not installed
        return None, f"exact certifier unavailable ({exc})"


def _cert_summary(cert: Any) -> str:
    reasons = list(getattr(cert, "reasons", ()) or ())
    return "; ".join(str(r) for r in reasons[:3])


def sni_step(tf: RationalTF, name: str = "G", statement: str | None = None) -> tuple[Step, Any]:
    """One step: ``name`` is SNI, decided by the exact certificate."""
    stmt = statement or f"{name}(s) = {tf} is SNI (Definition 2: stable, Im {name}(jw) < 0 for w > 0)"
    cert, why = sni_certificate(tf)
    if cert is None:
        return Step(
            stmt, f"certify({name}, 'sni', method='exact')", "Sturm sequence", "inconclusive", why
        ), None
    witness = getattr(cert, "witness", {}) or {}
    chain = witness.get("sturm_chain") or witness.get("sturm") or witness.get("chain")
    expr = f"Sturm chain of q: {chain}" if chain is not None else f"certify({name}, 'sni', method='exact')"
    return Step(
        stmt,
        str(expr),
        "Sturm sequence",
        cert.verdict,
        _cert_summary(cert),
        evidence={"certificate": cert.to_dict() if hasattr(cert, "to_dict") else str(cert)},
        obj=cert,
    ), cert


def sni_detail_steps(cert: Any) -> list[Step]:
    """The certificate's individual checks as (non-deciding) steps."""
    out = []
    for c in getattr(cert, "checks", ()) or ():
        text = f"{c.name} {c.detail}".lower()
        method = "Sturm sequence" if "sturm" in text else "exact rational arithmetic"
        verdict = {True: "holds", False: "fails", None: "inconclusive"}[c.passed]
        out.append(
            Step(f"certificate check: {c.name}", str(c.value), method, verdict, c.detail, required=False)
        )
    return out


def sni_crosscheck_step(tf: RationalTF, name: str = "G") -> Step:
    """Independent cross-check: Routh count of D and Sturm count of q on (0, inf)."""
    fp = frequency_polys(tf)
    n_rhp, _ = rhp_count(tf.den)
    q = fp.q
    if q.is_zero:
        pos, q0 = None, 0
    else:
        qt = q
        while qt.eval(0) == 0 and not qt.is_zero:
            qt = sp.Poly(sp.cancel(qt.as_expr() / qt.gen), qt.gen)
        pos = count_positive_roots(qt)
        q0 = qt.eval(0)
    stable = n_rhp == 0 and tf.den.eval(0) != 0 and _no_axis_roots(tf.den)
    ok = stable and pos == 0 and q0 > 0 and tf.num.degree() <= tf.den.degree()
    return Step(
        f"cross-check: q(x) = {q.as_expr()} has no root in (0, inf), q~(0) > 0, D Hurwitz",
        f"Im({name}(jw)) = -w q(w^2)/d(w^2), q = {q.as_expr()}",
        "Sturm sequence",
        "holds" if ok else "fails",
        f"positive roots of q: {pos}; q~(0) = {q0}; Routh RHP count of D: {n_rhp}",
        required=False,
        evidence={"q": str(q.as_expr()), "positive_roots": pos, "rhp_roots_of_D": n_rhp},
    )


def _no_axis_roots(D: sp.Poly) -> bool:
    from ..poly import even_odd_sympy
    from .inputs import X

    E, O = even_odd_sympy(D, X)
    g = sp.gcd(E, O)
    return g.degree() == 0 or g.count_roots(0, None) == 0
