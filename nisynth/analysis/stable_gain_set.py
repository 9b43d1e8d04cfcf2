"""The exact stable gain set of a scalar (SISO) loop: its polynomials, the exact Routh test and
the Arb isolation of the critical gains.

Setting (docs/theory.md §7.2-§7.3): a scalar loop ``g C(s) G(s)`` with ``C G = n/d`` (products of
the given polynomials, no cancellation, so the internal modes of both blocks are kept; ``G = 1/s``
by default) has the closed-loop characteristic polynomial ``d(s) + g n(s)``. Its stable gain set
is ``S = {g > 0 : d + g n Hurwitz}``. ``S`` is computed *exactly*: a root of ``d + g n`` is on the
imaginary axis at ``s = jw`` (w > 0) iff ``x = w^2`` is a positive root of
``h(x) = d_o(x) n_e(x) - d_e(x) n_o(x)`` (``p(jw) = p_e(w^2) + j w p_o(w^2)``) and then
``g = -(d_e n_e + x d_o n_o)/(n_e^2 + x n_o^2)`` (docs/theory.md §7.3: for ``G = 1/s`` these are
the negative-real-axis crossings of ``C(jw)/(jw)``, ``Re C(jw) = 0``). The roots are isolated
rigorously (python-flint / Arb, rational coefficients), the crossing gains enclosed in certified
balls; the gains ``-d(0)/n(0)`` (root through the origin) and ``-lc(d)/lc(n)`` (root through
infinity) are added. Between consecutive critical gains the root count in the right half plane
is constant, so one exact Routh test (rational arithmetic, :func:`hurwitz_exact`) at a rational
gain strictly inside each interval decides the whole interval. ``GM`` ends the stable interval
of ``S`` starting at 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, cast

import flint
import numpy as np
import scipy.signal as ssig

from ..errors import ModelError
from ..lti import LTISystem, as_system
from ..poly import even_odd_fmpq, fmpq_poly_hi, fractions_hi, routh_column

__all__ = [
    "ScalarStableSet",
    "hurwitz_exact",
    "loop_polynomials",
    "rational_coefficients",
    "scalar_stable_set",
]

_PREC = 160  # bits of the Arb computations


def rational_coefficients(sys: LTISystem) -> tuple[list[Fraction], list[Fraction], bool]:
    """``(num, den)`` as Fractions (highest power first) and whether they are the user's exact
    coefficients. State-space input goes through ``ss2tf`` (``den = det(sI - A)``, so hidden
    modes stay in the characteristic polynomial)."""
    if not sys.is_siso:
        raise ModelError(f"a SISO model is required here, got {sys.p} x {sys.m}")
    if sys.rational is not None:
        num, den = sys.rational
        return list(num), list(den), sys.rational_source == "exact"
    if sys.n == 0:
        return [Fraction(float(sys.D[0, 0]))], [Fraction(1)], False
    n, d = ssig.ss2tf(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
    return [Fraction(float(c)) for c in np.atleast_2d(n)[0]], [Fraction(float(c)) for c in d], False


def loop_polynomials(C: Any, agent: Any = None) -> tuple[list[Fraction], list[Fraction], bool]:
    """Numerator and denominator (Fractions, highest power first) of the scalar loop
    ``C(s) G(s)`` with ``G = 1/s`` by default; the characteristic polynomial of a mode with
    gain g is ``den + g num`` (products of the given polynomials, no cancellation, so the
    internal modes of both blocks are kept). The flag tells whether all coefficients were exact."""
    cs = as_system(C)
    nc, dc, exc = rational_coefficients(cs)
    if agent is None:
        na, da, exa = [Fraction(1)], [Fraction(1), Fraction(0)], True
    else:
        na, da, exa = rational_coefficients(as_system(agent))
    num = fmpq_poly_hi(nc) * fmpq_poly_hi(na)
    den = fmpq_poly_hi(dc) * fmpq_poly_hi(da)
    return list(fractions_hi(num)), list(fractions_hi(den)), exc and exa


def hurwitz_exact(coeffs: list[Fraction]) -> bool:
    """Exact Routh test (rational arithmetic): ``True`` iff every root has ``Re < 0``.

    A Hurwitz polynomial has positive coefficients (after normalising the leading one) and a
    regular Routh array whose first-column entries are all positive (they are ratios of
    consecutive Hurwitz determinants); any zero or sign change means a root in the closed
    right half plane."""
    c = list(coeffs)
    while len(c) > 1 and c[0] == 0:
        c.pop(0)
    if len(c) == 1:
        return c[0] != 0
    if c[0] < 0:
        c = [-x for x in c]
    if any(x <= 0 for x in c):
        return False
    col = routh_column(c)
    return len(col) == len(c) and all(v > 0 for v in col)


# ========================================================================= scalar stable set
@dataclass(frozen=True)
class ScalarStableSet:
    """The exact stable gain set ``S = {g > 0 : den + g num Hurwitz}`` of a scalar loop.

    Attributes
    ----------
    intervals : tuple of (float, float)
        Open stable intervals, ascending (``math.inf`` allowed as the right end).
    critical : tuple of (float, float, float, float)
        Every critical gain ``(g, omega, g_lo, g_hi)``: an imaginary-axis root ``j omega``
        (``omega = 0``: through the origin, ``math.inf``: through infinity), with a certified
        enclosure ``[g_lo, g_hi]`` of g.
    gm : float
        Right end of the stable interval starting at 0 (``0.0`` if small gains are unstable,
        ``math.inf`` if no crossing ends it).
    gm_bracket : (float, float)
    omega : float
        Frequency of the crossing at ``gm`` (``nan`` when ``gm`` is infinite or 0).
    exact : bool
        Coefficients were the user's exact rationals (else binary64 values taken exactly).
    fixed_modes : str
        Description of a common factor of ``num`` and ``den`` (closed-loop modes that no gain moves).
    """

    intervals: tuple[tuple[float, float], ...]
    critical: tuple[tuple[float, float, float, float], ...]
    gm: float
    gm_bracket: tuple[float, float]
    omega: float
    exact: bool
    fixed_modes: str = ""

    def contains(self, g: float | np.ndarray) -> np.ndarray:
        """Whether each g lies in S (open intervals)."""
        g = np.asarray(g, dtype=float)
        out = np.zeros(g.shape, dtype=bool)
        for a, b in self.intervals:
            out |= (g > a) & (g < b)
        return out


def _ball(x: flint.arb) -> tuple[float, float, float]:
    """Midpoint and an outward-rounded float enclosure of an Arb ball."""
    return (
        float(x.mid()),
        math.nextafter(float(x.lower()), -math.inf),
        math.nextafter(float(x.upper()), math.inf),
    )


def scalar_stable_set(num: list[Fraction], den: list[Fraction], *, exact: bool = True) -> ScalarStableSet:
    """Exact stable set of the gain g in ``den(s) + g num(s)`` (see the module docstring).

    Parameters
    ----------
    num, den : list of Fraction
        Loop numerator and denominator, highest power first.
    exact : bool
        Recorded in the result (whether the coefficients are the user's exact values).
    """
    n, d = fmpq_poly_hi(num), fmpq_poly_hi(den)
    if n.is_zero():
        raise ModelError("the loop numerator is identically zero (controller or agent is zero)")
    if d.is_zero():
        raise ModelError("the loop denominator is identically zero")
    old = flint.ctx.prec
    flint.ctx.prec = _PREC
    try:
        return _stable_set(n, d, exact)
    finally:
        flint.ctx.prec = old


def _stable_set(n: flint.fmpq_poly, d: flint.fmpq_poly, exact: bool) -> ScalarStableSet:
    c = n.gcd(d)
    fixed = ""
    fixed_ok = True
    if c.degree() > 0:
        fixed_ok = hurwitz_exact(list(fractions_hi(c)))
        fixed = (
            f"common factor of degree {c.degree()} of numerator and denominator: closed-loop "
            f"modes fixed for every gain, {'stable' if fixed_ok else 'NOT stable'}"
        )
        n, d = n // c, d // c
    ne, no = even_odd_fmpq(n)
    de, do = even_odd_fmpq(d)
    h = do * ne - de * no
    P = de * ne + flint.fmpq_poly([0, 1]) * do * no
    Q = ne * ne + flint.fmpq_poly([0, 1]) * no * no
    crit: list[tuple[float, float, float, float]] = []
    if not h.is_zero() and h.degree() > 0:
        # drop roots where n(jw) = 0 (Q = 0) or d(jw) = 0 (open-loop axis poles, g = 0)
        hs = h
        for bad in (Q, de * de + flint.fmpq_poly([0, 1]) * do * do):
            g_ = hs.gcd(bad)
            while g_.degree() > 0:
                hs = hs // g_
                g_ = hs.gcd(bad)
        sqf = hs // hs.gcd(hs.derivative()) if hs.degree() > 0 else hs
        if sqf.degree() > 0:
            Pa, Qa = flint.arb_poly(P), flint.arb_poly(Q)
            roots = cast("list[tuple[flint.acb, int]]", sqf.complex_roots())  # (root, multiplicity)
            for root, _mult in roots:
                if root.imag != 0:
                    continue
                x = root.real
                if not x > 0:
                    continue
                g = -Pa(x) / Qa(x)
                if g > 0:
                    gm_, glo, ghi = _ball(g)
                    crit.append((gm_, float(x.sqrt().mid()), glo, ghi))
                elif not g < 0:  # undecided sign at this precision: keep as a candidate
                    gm_, glo, ghi = _ball(g)
                    if ghi > 0:
                        crit.append((max(gm_, 0.0), float(x.sqrt().mid()), max(glo, 0.0), ghi))
    # root through the origin: d(0) + g n(0) = 0
    n0, d0 = n[0], d[0]
    if n0 != 0:
        g0 = -d0 / n0
        if g0 > 0:
            f = float(g0)
            crit.append((f, 0.0, math.nextafter(f, 0.0), math.nextafter(f, math.inf)))
    # degree drop (root through infinity)
    if n.degree() == d.degree():
        gi = -d[d.degree()] / n[n.degree()]
        if gi > 0:
            f = float(gi)
            crit.append((f, math.inf, math.nextafter(f, 0.0), math.nextafter(f, math.inf)))
    crit.sort(key=lambda t: t[0])
    # merge overlapping balls
    merged: list[tuple[float, float, float, float]] = []
    for t in crit:
        if merged and t[2] <= merged[-1][3]:
            a = merged[-1]
            merged[-1] = (a[0], a[1], min(a[2], t[2]), max(a[3], t[3]))
        else:
            merged.append(t)
    edges = [0.0] + [t[0] for t in merged] + [math.inf]
    stable_flags = []
    for i in range(len(edges) - 1):
        if i == 0:
            rep = Fraction(merged[0][2]) / 2 if merged else Fraction(1)
        elif i == len(edges) - 2:
            rep = Fraction(merged[-1][3]) * 2 + 1
        else:
            rep = (Fraction(merged[i - 1][3]) + Fraction(merged[i][2])) / 2
        if rep <= 0:
            rep = Fraction(merged[i][2]) / 2 if merged and merged[i][2] > 0 else Fraction(1, 10**12)
        poly = d + n * flint.fmpq(rep.numerator, rep.denominator)
        stable_flags.append(fixed_ok and hurwitz_exact(list(fractions_hi(poly))))
    intervals = tuple((edges[i], edges[i + 1]) for i in range(len(edges) - 1) if stable_flags[i])
    if stable_flags and stable_flags[0]:
        if merged:
            gm, gmb, om = merged[0][0], (merged[0][2], merged[0][3]), merged[0][1]
        else:
            gm, gmb, om = math.inf, (math.inf, math.inf), math.nan
    else:
        gm, gmb, om = 0.0, (0.0, 0.0), math.nan
    return ScalarStableSet(intervals, tuple(merged), gm, gmb, om, exact, fixed)
