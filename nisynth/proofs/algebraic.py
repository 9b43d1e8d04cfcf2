"""Exact real algebraic numbers and exact root counts.

A real algebraic number is stored as its minimal polynomial over QQ (irreducible, primitive,
integer coefficients) and a rational isolating interval ``[lo, hi]`` that contains exactly one
root of it — the representation behind sympy's ``CRootOf``. Comparisons and signs are decided
exactly by refining intervals until they separate (distinct algebraic numbers always do) and by
Sturm counts (:meth:`sympy.Poly.count_roots`); values of rational functions at an algebraic
number are enclosed with rigorous interval arithmetic (:mod:`mpmath` ``iv``) and identified as
the unique root of a resultant inside the enclosure.

Also here: the number of open right-half-plane roots of a rational polynomial by the Routh
array in exact rational arithmetic, with rigorous complex root enclosures (python-flint / Arb)
as the fallback for singular Routh arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from fractions import Fraction

import mpmath
import sympy as sp

from ..poly import fraction, routh_column

__all__ = [
    "AlgebraicReal",
    "real_roots",
    "compare",
    "compare_q",
    "sign_at",
    "identify",
    "rhp_count",
    "root_balls",
    "iv_poly",
    "from_rational",
    "enclose_ratio",
    "to_fraction_interval",
]

_MAX_REFINE = 400


def primitive_zz(p: sp.Poly) -> sp.Poly:
    """The primitive integer polynomial of ``p`` with a positive leading coefficient (over ZZ)."""
    p = sp.Poly(p, p.gen, domain="QQ")
    _, pp = p.clear_denoms()
    pp = pp.primitive()[1]
    if pp.LC() < 0:
        pp = -pp
    return sp.Poly(pp.as_expr(), p.gen, domain="ZZ")


@dataclass(frozen=True)
class AlgebraicReal:
    """A real algebraic number: the unique root of ``poly`` in ``[lo, hi]``.

    Attributes
    ----------
    poly : sympy.Poly
        Irreducible over QQ, primitive integer coefficients, positive leading coefficient.
    lo, hi : Fraction
        Isolating interval (``lo == hi`` when the number is rational).
    """

    poly: sp.Poly
    lo: Fraction
    hi: Fraction

    @property
    def is_rational(self) -> bool:
        return self.poly.degree() == 1

    def rational(self) -> Fraction | None:
        """The number as a ``Fraction`` when it is rational (``poly`` of degree 1), else ``None``.

        Returns
        -------
        Fraction or None
        """
        if not self.is_rational:
            return None
        a, b = (int(c) for c in self.poly.all_coeffs())
        return Fraction(-b, a)

    def refine(self, eps: Fraction | float) -> AlgebraicReal:
        """A copy with interval width at most ``eps``.

        Parameters
        ----------
        eps : Fraction or float
            Largest width of the isolating interval (converted exactly to a rational).

        Returns
        -------
        AlgebraicReal
            ``self`` when the interval is already that narrow; a point interval for a rational.
        """
        if self.lo == self.hi or self.hi - self.lo <= Fraction(eps):
            return self
        q = self.rational()
        if q is not None:
            return AlgebraicReal(self.poly, q, q)
        a, b = self.poly.refine_root(
            sp.Rational(self.lo), sp.Rational(self.hi), eps=sp.Rational(Fraction(eps))
        )
        return AlgebraicReal(self.poly, Fraction(int(a.p), int(a.q)), Fraction(int(b.p), int(b.q)))

    def __float__(self) -> float:
        r = self.refine(Fraction(1, 2**60) * max(1, abs(self.lo)))
        return float((r.lo + r.hi) / 2)

    def digits(self, n: int = 10) -> str:
        """Decimal value with ``n`` significant digits (interval refined below the last digit).

        Parameters
        ----------
        n : int
            Number of significant digits.

        Returns
        -------
        str
        """
        r = self.refine(Fraction(1, 10 ** (n + 3)) * max(1, abs(int(self.lo))))
        return mpmath.nstr(mpmath.mpf(r.lo.numerator) / r.lo.denominator, n)

    def poly_str(self, var: str = "x") -> str:
        """The defining polynomial as text, e.g. ``"x**2 - 2"``.

        Parameters
        ----------
        var : str
            Name of the polynomial's variable.

        Returns
        -------
        str
        """
        return str(sp.Poly(self.poly.as_expr(), self.poly.gen).as_expr().subs(self.poly.gen, sp.Symbol(var)))

    def to_dict(self, var: str = "x") -> dict:
        """JSON-ready dictionary: ``polynomial`` (text), ``interval`` (``[lo, hi]`` as strings) and
        ``value`` (float).

        Parameters
        ----------
        var : str
            Name of the polynomial's variable.

        Returns
        -------
        dict
        """
        return {
            "polynomial": self.poly_str(var),
            "interval": [str(self.lo), str(self.hi)],
            "value": float(self),
        }

    def latex(self, var: str = "x") -> str:
        """LaTeX (math mode, no ``$``): "root of p(var) = 0 in [lo, hi]".

        Parameters
        ----------
        var : str
            Name of the polynomial's variable.

        Returns
        -------
        str
        """
        v = sp.Symbol(var)
        return (
            rf"\text{{root of }} {sp.latex(self.poly.as_expr().subs(self.poly.gen, v))} = 0 "
            rf"\text{{ in }} [{sp.latex(sp.Rational(self.lo))}, {sp.latex(sp.Rational(self.hi))}]"
        )

    def __str__(self) -> str:
        return f"root of {self.poly_str()} in [{self.lo}, {self.hi}] (≈ {self.digits(10)})"


def from_rational(q: Fraction | int, gen: sp.Symbol | None = None) -> AlgebraicReal:
    q = Fraction(q)
    x = gen or sp.Symbol("x")
    return AlgebraicReal(sp.Poly(q.denominator * x - q.numerator, x, domain="ZZ"), q, q)


def real_roots(p: sp.Poly) -> list[tuple[AlgebraicReal, int]]:
    """Distinct real roots of ``p`` with multiplicities, in increasing order."""
    p = sp.Poly(p, p.gen, domain="QQ")
    if p.degree() <= 0:
        return []
    out: list[tuple[AlgebraicReal, int]] = []
    _, factors = p.factor_list()
    for f, mult in factors:
        fp = primitive_zz(f)
        for (a, b), _m in fp.intervals():
            out.append(
                (
                    AlgebraicReal(
                        fp,
                        Fraction(int(sp.Rational(a).p), int(sp.Rational(a).q)),
                        Fraction(int(sp.Rational(b).p), int(sp.Rational(b).q)),
                    ),
                    mult,
                )
            )
    # order them exactly
    import functools

    out.sort(key=functools.cmp_to_key(lambda u, v: compare(u[0], v[0])))
    return out


def compare(a: AlgebraicReal, b: AlgebraicReal) -> int:
    """Exact sign of ``a - b`` (-1, 0, 1)."""
    same = a.poly.all_coeffs() == b.poly.all_coeffs()
    if same:
        lo, hi = max(a.lo, b.lo), min(a.hi, b.hi)
        if lo <= hi and a.poly.count_roots(sp.Rational(lo), sp.Rational(hi)) == 1:
            return 0
    for k in range(_MAX_REFINE):
        if a.hi < b.lo:
            return -1
        if b.hi < a.lo:
            return 1
        w = max(a.hi - a.lo, b.hi - b.lo, Fraction(1, 2**60)) / 4
        a, b = a.refine(w), b.refine(w)
        if k > 0 and a.lo == a.hi and b.lo == b.hi:
            return (a.lo > b.lo) - (a.lo < b.lo)
    raise ArithmeticError("algebraic numbers could not be separated")  # pragma: no cover


def compare_q(a: AlgebraicReal, q: Fraction) -> int:
    """Exact sign of ``a - q`` for a rational ``q``."""
    return compare(a, from_rational(q, a.poly.gen))


def sign_at(h: sp.Poly, a: AlgebraicReal) -> int:
    """Exact sign of the polynomial ``h`` at the algebraic number ``a``."""
    h = sp.Poly(h.as_expr(), h.gen, domain="QQ")
    if h.is_zero:
        return 0
    hx = sp.Poly(h.as_expr().subs(h.gen, a.poly.gen), a.poly.gen, domain="QQ")
    if hx.rem(sp.Poly(a.poly, a.poly.gen, domain="QQ")).is_zero:
        return 0
    r = a
    for _ in range(_MAX_REFINE):
        if r.lo == r.hi:
            v = hx.eval(sp.Rational(r.lo))
            return int(sp.sign(v))
        if hx.count_roots(sp.Rational(r.lo), sp.Rational(r.hi)) == 0:
            return int(sp.sign(hx.eval(sp.Rational(r.lo))))
        r = r.refine((r.hi - r.lo) / 8)
    raise ArithmeticError("sign could not be decided")  # pragma: no cover


@contextmanager
def _ivprec(bits: int):
    old = mpmath.iv.prec
    mpmath.iv.prec = int(bits)
    try:
        yield
    finally:
        mpmath.iv.prec = old


def _iv(q: Fraction):
    """Rigorous enclosure of a rational number at the current interval precision."""
    return mpmath.iv.mpf(q.numerator) / q.denominator


def _mpf_fraction(x) -> Fraction:
    m, e = mpmath.mpf(x).man_exp
    return Fraction(int(m)) * Fraction(2) ** int(e)


def iv_poly(p: sp.Poly, lo: Fraction, hi: Fraction):
    """Rigorous enclosure of ``p([lo, hi])`` by interval Horner evaluation (mpmath ``iv``)."""
    X = mpmath.iv.mpf([_iv(lo).a, _iv(hi).b]) if lo != hi else _iv(lo)
    acc = mpmath.iv.mpf(0)
    for c in p.all_coeffs():
        c = sp.Rational(c)
        acc = acc * X + _iv(Fraction(int(c.p), int(c.q)))
    return acc


def identify(
    target: sp.Poly,
    enclose: Callable[[int, int], tuple[Fraction, Fraction]],
) -> tuple[AlgebraicReal, int]:
    """Identify a real number known to be a root of ``target`` from rigorous enclosures.

    ``enclose(level, bits)`` returns a rational interval ``[lo, hi]`` guaranteed to contain the
    number, tighter for larger ``level``. The number is the root of ``target`` once the
    interval contains exactly one real root of ``target`` (all irreducible factors counted).

    Returns the number (with the irreducible factor as its polynomial) and the bits used.
    """
    _, factors = sp.Poly(target, target.gen, domain="QQ").factor_list()
    prims = [primitive_zz(f) for f, _ in factors]
    for level in range(1, 60):
        bits = 53 + 16 * level
        lo, hi = enclose(level, bits)
        lo_r, hi_r = sp.Rational(lo), sp.Rational(hi)
        hits = [f for f in prims if f.count_roots(lo_r, hi_r) > 0]
        total = sum(f.count_roots(lo_r, hi_r) for f in hits)
        if total == 1:
            f = hits[0]
            if f.degree() == 1:
                q = Fraction(-int(f.all_coeffs()[1]), int(f.all_coeffs()[0]))
                return AlgebraicReal(f, q, q), bits
            # shrink to a proper isolating interval of f
            for (a, b), _m in f.intervals(inf=lo_r, sup=hi_r):
                return AlgebraicReal(
                    f,
                    Fraction(int(sp.Rational(a).p), int(sp.Rational(a).q)),
                    Fraction(int(sp.Rational(b).p), int(sp.Rational(b).q)),
                ), bits
    raise ArithmeticError("enclosure did not isolate a root of the target polynomial")  # pragma: no cover


def to_fraction_interval(v) -> tuple[Fraction, Fraction]:
    """The exact rational endpoints of an mpmath ``iv.mpf`` (already outward rounded)."""
    return _mpf_fraction(v.a.a), _mpf_fraction(v.b.b)


def enclose_ratio(
    num: sp.Poly,
    den: sp.Poly,
    a: AlgebraicReal,
    level: int,
    bits: int,
    scale: tuple[AlgebraicReal, bool] | None = None,
) -> tuple[Fraction, Fraction]:
    """Enclosure of ``num(a)/den(a)`` (optionally divided by another algebraic number)."""
    r = a.refine(Fraction(1, 2 ** (8 * level)) * max(1, abs(a.hi)))
    with _ivprec(bits):
        v = iv_poly(num, r.lo, r.hi) / iv_poly(den, r.lo, r.hi)
        if scale is not None:
            b = scale[0].refine(Fraction(1, 2 ** (8 * level)) * max(1, abs(scale[0].hi)))
            bv = mpmath.iv.mpf([_iv(b.lo).a, _iv(b.hi).b])
            v = v / bv if scale[1] else v * bv
        return to_fraction_interval(v)


def rhp_count(p: sp.Poly) -> tuple[int | None, list]:
    """Number of roots with ``Re s > 0`` by the Routh array in exact rational arithmetic.

    Returns ``(count, first_column)``; ``count`` is ``None`` when the array is singular (a
    zero in the first column: roots on or symmetric about the imaginary axis), in which case
    use :func:`root_balls`.
    """
    c = [fraction(v) for v in p.all_coeffs()]
    n = len(c) - 1
    if n <= 0:
        return 0, c[:1]
    first = routh_column(c)
    if any(v == 0 for v in first):
        return None, first
    changes = sum(1 for u, v in zip(first, first[1:]) if (u > 0) != (v > 0))
    return changes, first


def root_balls(p: sp.Poly) -> list[tuple[complex, float, int, int]]:
    """Rigorous enclosures of all complex roots (Arb via python-flint).

    Returns ``(midpoint, radius, sign of Re (-1/0/1, 0 = undecided), multiplicity)``.
    """
    import flint

    _, pz = sp.Poly(p, p.gen, domain="QQ").clear_denoms()
    coeffs = [int(c) for c in reversed(sp.Poly(pz, p.gen).all_coeffs())]
    out = []
    for z, mult in flint.fmpz_poly(coeffs).complex_roots():
        re = z.real
        lo, hi = float(re.lower()), float(re.upper())
        sgn = 1 if lo > 0 else (-1 if hi < 0 else 0)
        out.append(
            (
                complex(float(z.real.mid()), float(z.imag.mid())),
                float(abs(z.rad())) if hasattr(z, "rad") else 0.0,
                sgn,
                int(mult),
            )
        )
    return out
