"""Exact pole location of a rational transfer function: isolated roots, Routh test, pole witnesses.

Used by the exact SISO certifier (:mod:`nisynth.certify.exact`); no floating point decides
anything here (floats only display a root).

A real algebraic number is held by a square-free rational polynomial and a rational isolating
interval (:class:`IsolatedRoot`); the interval is bisected exactly
(:func:`nisynth.poly.halve`) when a narrower one is wanted, and the positive roots are
isolated with Sturm chains (:func:`nisynth.poly.isolate_positive`). Whether a polynomial is
Hurwitz is decided by its Routh array over Q (:func:`routh_test`): all first-column entries
positive; a zero entry means not Hurwitz.

Pole location, exactly (docs/theory.md §5.4). Let ``D = s^k0 Dp`` with ``Dp(0) != 0`` and
``S = gcd(Dp(s), Dp(-s))`` (monic). ``S`` collects every root ``r`` of ``Dp`` whose mirror
``-r`` is also a root, with its multiplicity; in particular all imaginary-axis roots. ``S``
is even, ``S(s) = beta(-s^2)``; its roots are on the imaginary axis exactly when every root
of ``beta`` is real and positive (Sturm count of each square-free factor), and the axis
poles are ``+-j sqrt(x0)`` for the positive roots ``x0`` of ``beta``, with multiplicity
their multiplicity in ``beta``. The rest ``Dp / S`` has no pair of roots ``+-r``, hence no
imaginary-axis root, and its Routh array over Q decides whether it is Hurwitz
(:func:`pole_structure`).

A pole witness (:func:`poles_witness`, :func:`rhp_witness`) is an exact polynomial factor of
the denominator holding a pole in the closed right half plane: an irreducible factor that
fails the Routh test, a factor of ``S`` with roots off the axis, ``s^k0``, or the factor
``f(-s^2)`` of an imaginary-axis pole with the isolating interval of ``x0 = w0^2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import fmpq, fmpq_poly

from ..poly import (
    even_odd_fmpq,
    fraction,
    from_x_to_s2,
    halve,
    isolate_positive,
    reflect,
    routh_column,
    to_fmpq,
    trailing_zeros,
)
from .exact_numbers import poly_text, rational_brief, sign, sqrt_float, sqrt_text, to_float

__all__: list[str] = []


# ------------------------------------------------------------------ isolated roots
@dataclass(frozen=True)
class IsolatedRoot:
    """A real root held by a square-free rational polynomial and an isolating interval
    ``(lo, hi)`` with ``poly(lo) != 0 != poly(hi)`` (``lo == hi``: the root is rational)."""

    poly: fmpq_poly
    lo: fmpq
    hi: fmpq
    mult: int = 1

    @property
    def exact(self) -> bool:
        return self.lo == self.hi

    def approx(self) -> float:
        return to_float((self.lo + self.hi) / 2)

    def omega(self) -> float:
        """``sqrt`` of the midpoint (the frequency of a root in ``x = w^2``), overflow-safe."""
        return sqrt_float((self.lo + self.hi) / 2)

    def omega_text(self, digits: int = 10) -> str:
        return sqrt_text((self.lo + self.hi) / 2, digits)

    def refine(self, rel: float = 1e-12) -> IsolatedRoot:
        """Bisect (sign change: the root is simple) until ``hi - lo <= rel * hi``."""
        lo, hi, f = self.lo, self.hi, self.poly
        if lo == hi:
            return self
        tol = to_fmpq(rel) if rel > 0 else fmpq(0)
        while hi - lo > tol * hi:
            lo, hi = halve(f, lo, hi)  # (mid, mid) at an exact root ends the loop
        return IsolatedRoot(f, lo, hi, self.mult)

    def halve(self) -> IsolatedRoot:
        lo, hi = halve(self.poly, self.lo, self.hi)
        return IsolatedRoot(self.poly, lo, hi, self.mult)

    def interval(self) -> list[Fraction]:
        return [fraction(self.lo), fraction(self.hi)]


def isolate_positive_roots(
    f: fmpq_poly, mult: int = 1, chain: list[fmpq_poly] | None = None
) -> list[IsolatedRoot]:
    """The roots in ``(0, inf)`` of a square-free ``f`` with ``f(0) != 0``
    (:func:`nisynth.poly.isolate_positive`), held as :class:`IsolatedRoot` of multiplicity ``mult``."""
    return [IsolatedRoot(f, lo, hi, mult) for lo, hi in isolate_positive(f, chain)]


# ------------------------------------------------------------------ Routh array
@dataclass(frozen=True)
class RouthTest:
    """The first column of the Routh array over Q, whether the polynomial is Hurwitz, and the
    number of sign changes in the column (``None`` when a zero entry appeared)."""

    column: tuple[fmpq, ...]
    hurwitz: bool
    sign_changes: int | None  # None when a zero appeared in the first column

    def text(self) -> str:
        col = "[" + ", ".join(rational_brief(c, 40) for c in self.column) + "]"
        if self.sign_changes is None:
            return f"Routh first column {col} (zero entry: not Hurwitz)"
        return f"Routh first column {col}, {self.sign_changes} sign change(s)"


def routh_test(p: fmpq_poly) -> RouthTest:
    """Routh array over Q: Hurwitz iff all ``deg p + 1`` first-column entries are positive
    (leading coefficient made positive); a zero entry means not Hurwitz."""
    c = list(reversed(p.coeffs()))
    n = len(c) - 1
    if c[0] < 0:
        c = [-v for v in c]
    if n <= 0:
        return RouthTest((c[0],), True, 0)
    col = routh_column(c)
    if any(v == 0 for v in col):
        return RouthTest(tuple(col), False, None)
    changes = sum(1 for a, b in zip(col, col[1:]) if sign(a) != sign(b))
    return RouthTest(tuple(col), changes == 0, changes)


def _rhp_root(p: fmpq_poly) -> complex:
    """Root of largest real part (numerical, for display only)."""
    roots = [complex(r) for r, _ in p.complex_roots()]
    return max(roots, key=lambda z: z.real)


# ================================================================ pole structure
@dataclass(frozen=True)
class PoleStructure:
    """The exact pole structure of a denominator ``D = s^k0 Dp``: ``sym = gcd(Dp(s), Dp(-s))``,
    the rest ``Dp / sym`` with its Routh test, the imaginary-axis poles and the factors of
    ``sym`` whose roots are off the axis."""

    k0: int  # multiplicity of the pole at s = 0
    sym: fmpq_poly  # gcd(Dp(s), Dp(-s)), even
    rest: fmpq_poly  # Dp / sym: no imaginary-axis roots
    rest_routh: RouthTest
    axis: tuple[IsolatedRoot, ...]  # positive roots x0 = w0^2 of beta, with multiplicity
    off_axis: tuple[fmpq_poly, ...]  # factors f(-s^2) of sym holding right-half-plane roots

    @property
    def rhp(self) -> bool:
        return (not self.rest_routh.hurwitz) or bool(self.off_axis)


def pole_structure(den: fmpq_poly) -> PoleStructure:
    """The :class:`PoleStructure` of the denominator ``den``."""
    k0 = trailing_zeros(den)
    dp = den.right_shift(k0) if k0 else den
    sym = dp.gcd(reflect(dp))
    rest = dp // sym
    axis: list[IsolatedRoot] = []
    off: list[fmpq_poly] = []
    if sym.degree() > 0:
        beta, odd = even_odd_fmpq(sym)
        if not odd.is_zero():  # pragma: no cover - gcd(p(s), p(-s)) is even when p(0) != 0
            raise AssertionError("symmetric part of the denominator is not even")
        _, facs = beta.factor_squarefree()
        for f, m in facs:
            roots = isolate_positive_roots(f, int(m))
            axis += roots
            if len(roots) < f.degree():
                off.append(from_x_to_s2(f))
    axis.sort(key=lambda r: r.lo)
    return PoleStructure(k0, sym, rest, routh_test(rest), tuple(axis), tuple(off))


def rhp_witness(poles: PoleStructure) -> dict:
    """An exact polynomial factor of the denominator holding a root with ``Re s > 0``."""
    if not poles.rest_routh.hurwitz:
        _, facs = poles.rest.factor()
        for f, _m in facs:
            rt = routh_test(f)
            if not rt.hurwitz:
                z = _rhp_root(f)
                return {
                    "factor": poly_text(f, "s"),
                    "routh": rt.text(),
                    "root": z,
                    "why": "irreducible factor with no imaginary-axis root that fails the Routh test",
                }
    f = poles.off_axis[0]
    return {
        "factor": poly_text(f, "s"),
        "root": _rhp_root(f),
        "why": "factor of gcd(D(s), D(-s)) whose roots come in pairs +-r off the imaginary axis",
    }


def poles_witness(po: PoleStructure) -> dict:
    """The first pole of ``po`` with ``Re s >= 0`` (right half plane, origin, imaginary axis)."""
    if po.rhp:
        return {"kind": "right-half-plane pole", **rhp_witness(po)}
    if po.k0 > 0:
        return {"kind": "pole at s = 0", "factor": f"s^{po.k0}" if po.k0 > 1 else "s", "multiplicity": po.k0}
    r = po.axis[0].refine(1e-15)
    return {
        "kind": "imaginary-axis pole",
        "factor": poly_text(from_x_to_s2(r.poly), "s"),
        "x_interval": r.interval(),
        "omega": r.omega(),
        "omega_text": r.omega_text(),
        "multiplicity": r.mult,
    }
