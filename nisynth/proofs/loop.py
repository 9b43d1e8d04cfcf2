"""Exact frequency polynomials of a SISO C(s) = N(s)/D(s) and the gain margin of C(s)/s.

With ``x = w^2`` (docs/theory.md §5.4, §7.3, §7.8):

* ``N(jw) D(-jw) = r(x) - j w q(x)`` (real polynomials r, q),
* ``|D(jw)|^2 = d(x)``,

so ``Re C(jw) = r/d``, ``Im C(jw) = -w q/d``, and ``C(jw)/(jw) = (Im C(jw) - j Re C(jw))/w``.
The loop ``g C(s)/s`` crosses the negative real axis exactly at the positive roots ``x_c`` of
``r`` with value ``-q(x_c)/d(x_c)``; the closed loop ``s D(s) + g N(s)`` has roots ``± j w_c``
iff ``g = d(x_c)/q(x_c)``. Hence the gain margin ``GM(C/s) = min_c d(x_c)/q(x_c)`` is a root of
``Res_x(r(x), g q(x) - d(x))``, identified by rigorous interval enclosures.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from ..poly import even_odd_sympy
from .algebraic import AlgebraicReal, compare, enclose_ratio, identify, real_roots, sign_at
from .inputs import RationalTF, S, W, X

__all__ = [
    "FrequencyPolys",
    "frequency_polys",
    "Crossing",
    "crossings",
    "gain_margin",
    "kstar_exact",
    "G_SYM",
    "K_SYM",
    "LAM",
]

G_SYM = sp.Symbol("g")
K_SYM = sp.Symbol("k")
LAM = sp.Symbol("lambda")


@dataclass(frozen=True)
class FrequencyPolys:
    """``r, q, d`` in ``x = w^2`` (see module docstring), over QQ."""

    r: sp.Poly
    q: sp.Poly
    d: sp.Poly

    def identity(self, tf: RationalTF) -> sp.Expr:
        """``N(jw)D(-jw) - (r(w^2) - j w q(w^2))`` (expands to 0)."""
        P = tf.num.as_expr().subs(S, sp.I * W) * tf.den.as_expr().subs(S, -sp.I * W)
        return sp.expand(P - (self.r.as_expr().subs(X, W**2) - sp.I * W * self.q.as_expr().subs(X, W**2)))


def frequency_polys(tf: RationalTF) -> FrequencyPolys:
    """Exact ``r, q, d`` of ``tf``."""
    Dm = sp.Poly(tf.den.as_expr().subs(S, -S), S, domain="QQ")
    E, O = even_odd_sympy(tf.num * Dm, X)
    dE, _ = even_odd_sympy(tf.den * Dm, X)
    return FrequencyPolys(E, -O, dE)


@dataclass(frozen=True)
class Crossing:
    """One negative-real-axis crossing of ``C(jw)/(jw)``: ``x_c = w_c^2``, gain ``g_c``."""

    x: AlgebraicReal
    g: AlgebraicReal
    bits: int


def crossings(tf: RationalTF, fp: FrequencyPolys | None = None) -> tuple[list[Crossing], sp.Poly]:
    """All positive roots of ``r`` and the gains ``g_c = d(x_c)/q(x_c)`` (where ``q(x_c) > 0``).

    Returns the crossings (sorted by gain) and the resultant ``Res_x(r, g q - d)``.
    """
    fp = fp or frequency_polys(tf)
    res = sp.Poly(
        sp.resultant(fp.r.as_expr(), G_SYM * fp.q.as_expr() - fp.d.as_expr(), X), G_SYM, domain="QQ"
    )
    if res.is_zero:
        from ..errors import ModelError

        raise ModelError(
            f"{tf.name or 'C'}: r, q and d share a root (a pole of C on the imaginary axis), so the "
            "crossings of C(jw)/(jw) and its gain margin are undefined"
        )
    out: list[Crossing] = []
    for xr, _m in real_roots(fp.r):
        if xr.hi <= 0 or (
            xr.lo <= 0 and compare(xr, AlgebraicReal(sp.Poly(X, X), Fraction(0), Fraction(0))) <= 0
        ):
            continue
        if sign_at(fp.q, xr) <= 0:
            continue  # a positive-real-axis crossing (impossible for SNI C)
        g, bits = identify(res, lambda level, bits, xr=xr: enclose_ratio(fp.d, fp.q, xr, level, bits))
        out.append(Crossing(xr, g, bits))
    import functools

    out.sort(key=functools.cmp_to_key(lambda a, b: compare(a.g, b.g)))
    return out, res


def gain_margin(tf: RationalTF) -> tuple[Crossing | None, list[Crossing], sp.Poly, FrequencyPolys]:
    """The critical crossing (smallest gain; ``None`` when ``r`` has no positive root)."""
    fp = frequency_polys(tf)
    cs, res = crossings(tf, fp)
    return (cs[0] if cs else None), cs, res, fp


def kstar_exact(gm: AlgebraicReal, lam_max: AlgebraicReal) -> tuple[AlgebraicReal, sp.Poly, int]:
    """``k* = GM / lambda_max`` as an algebraic number.

    ``k*`` is a root of ``Res_lambda(m_lambda(lambda), m_GM(k lambda))`` (``m`` the minimal
    polynomials), identified by a rigorous enclosure of the quotient.
    """
    mg = gm.poly.as_expr().subs(gm.poly.gen, K_SYM * LAM)
    ml = lam_max.poly.as_expr().subs(lam_max.poly.gen, LAM)
    res = sp.Poly(sp.resultant(ml, mg, LAM), K_SYM, domain="QQ")
    one = sp.Poly(1, gm.poly.gen, domain="QQ")
    ident = sp.Poly(gm.poly.gen, gm.poly.gen, domain="QQ")

    def enc(level: int, bits: int):
        return enclose_ratio(ident, one, gm, level, bits, scale=(lam_max, True))

    k, bits = identify(res, enc)
    return k, res, bits
