"""The exact frequency polynomials of a SISO transfer function and its imaginary-axis residues.

Used by the exact SISO certifier (:mod:`nisynth.certify.exact`). For ``G = N/D`` with
rational coefficients (docs/theory.md §5.4):

* ``N(s) D(-s)`` is a real polynomial; at ``s = jw`` its odd part gives
  ``Im( N(jw) D(-jw) ) = -w q(w^2)`` and its even part ``Re( N(jw) D(-jw) ) = r(w^2)``
  (:func:`nisynth.poly.frequency_polys_fmpq`). With ``d(x) = |D(j sqrt x)|^2``,

  ``G(jw) = (r(x) - j w q(x)) / d(x)``,  ``H(w) = -2 Im G(jw) = 2 w q(x) / d(x)``,  ``x = w^2``.

* Write ``q = x^k qt`` with ``qt(0) != 0``. On ``w > 0`` away from pole frequencies the
  sign of ``H`` is the sign of ``qt(w^2)``. Root counts on ``(0, inf)`` come from Sturm
  chains ``p0 = qt, p1 = qt', p_{i+1} = -rem(p_{i-1}, p_i)`` computed over Q; the number
  of distinct roots in ``(0, inf)`` is ``V(0) - V(inf)`` (sign variations). The chain is
  the certificate. :func:`analyse` also counts the roots of each factor of the square-free
  factorisation ``qt = prod f_i^i``.

* At an imaginary-axis pole ``jw0`` (``w0 > 0``, ``x0 = w0^2``) the residue is
  ``K0 = lim (s - jw0) j G(s) = j N(jw0) / D'(jw0) = (-w0 sigma(x0) + j rho(x0)) / |D'(jw0)|^2``
  with ``rho = Ne De' + x No Do'`` and ``sigma = No De' - Ne Do'`` (even and odd parts in
  ``x``). Its realness and sign at the algebraic ``x0`` are decided exactly
  (:func:`axis_residues`): ``x0`` is held by a rational isolating interval of a square-free
  polynomial, which is bisected until the polynomial whose sign is wanted has no root in it
  (its Sturm count is 0, :func:`nisynth.poly.sign_at_root`); no floating point is involved.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from flint import fmpq, fmpq_poly

from ..poly import (
    even_odd_fmpq,
    fraction,
    frequency_polys_fmpq,
    sign_at_root,
    sign_variations,
    sturm_chain,
    sturm_count,
    to_fmpq,
    trailing_zeros,
)
from .exact_numbers import to_float
from .exact_poles import IsolatedRoot, PoleStructure, RouthTest, pole_structure, routh_test
from .exact_transfer import ExactTF

__all__: list[str] = []


@dataclass
class FrequencyAnalysis:
    """The exact frequency polynomials of ``tf`` (``q``, ``r``, ``d``; ``q = x^k qt``), the Sturm
    chain of ``qt`` with its sign variations ``v0`` and ``vinf`` at 0 and infinity (``None`` when
    ``q = 0``), the square-free factors of ``qt`` with their root counts in ``(0, inf)``, and the
    pole structure and Routh test of the denominator."""

    tf: ExactTF
    q: fmpq_poly
    r: fmpq_poly
    d: fmpq_poly
    k: int
    qt: fmpq_poly
    chain: list[fmpq_poly]
    v0: int | None
    vinf: int | None
    sqf: list[tuple[fmpq_poly, int, int]]  # (factor, multiplicity, roots in (0, inf))
    poles: PoleStructure
    routh: RouthTest
    extra: dict = field(default_factory=dict)

    @property
    def q_zero(self) -> bool:
        return self.q.is_zero()

    @property
    def qt0(self) -> fmpq:
        return self.qt(fmpq(0))

    @property
    def n_pos_roots(self) -> int:
        return 0 if self.v0 is None else self.v0 - self.vinf

    @property
    def odd_roots(self) -> int:
        return sum(c for _, m, c in self.sqf if m % 2 == 1)

    @property
    def ni_frequency_ok(self) -> bool:
        return self.q_zero or (self.odd_roots == 0 and self.qt0 > 0)

    def im_g(self, w: Fraction) -> Fraction | None:
        """Exact ``Im G(jw)`` at a rational ``w`` (``None`` at a pole)."""
        x = to_fmpq(w * w)
        dv = self.d(x)
        if dv == 0:
            return None
        return -w * fraction(self.q(x)) / fraction(dv)

    def g_float(self, w: float) -> complex:
        """``G(jw)`` from the exact polynomials, evaluated in binary64 from exact values."""
        wf = Fraction(w)
        x = to_fmpq(wf * wf)
        dv = fraction(self.d(x))
        return complex(to_float(fraction(self.r(x)) / dv), to_float(-wf * fraction(self.q(x)) / dv))


def analyse(tf: ExactTF) -> FrequencyAnalysis:
    """The :class:`FrequencyAnalysis` of an exact transfer function (``extra["chains"]`` holds the
    Sturm chain of each square-free factor of ``qt``)."""
    num, den = tf.num, tf.den
    q, d, r = frequency_polys_fmpq(num, den)
    poles = pole_structure(den)
    if q.is_zero():
        return FrequencyAnalysis(tf, q, r, d, 0, q, [], None, None, [], poles, routh_test(den))
    k = trailing_zeros(q)
    qt = q.right_shift(k) if k else q
    chain = sturm_chain(qt)
    zero = fmpq(0)
    v0, vinf = sign_variations(chain, zero), sign_variations(chain, None)
    sqf = []
    chains: list[list[fmpq_poly]] = []
    if qt.degree() > 0:
        _, facs = qt.factor_squarefree()
        for f, m in facs:
            fchain = chain if len(facs) == 1 and m == 1 else sturm_chain(f)
            sqf.append((f, int(m), sturm_count(fchain, zero, None)))
            chains.append(fchain)
    an = FrequencyAnalysis(tf, q, r, d, k, qt, chain, v0, vinf, sqf, poles, routh_test(den))
    an.extra["chains"] = chains
    return an


# ------------------------------------------------------------------ residues
@dataclass(frozen=True)
class AxisResidue:
    """The residue ``K0`` at the imaginary-axis pole held by ``root`` (``x0 = w0^2``): whether it is
    real and its sign (both exact), and a float value for display."""

    root: IsolatedRoot
    real: bool
    sign: int  # sign of K0 when real
    approx: complex


def axis_residues(an: FrequencyAnalysis) -> list[AxisResidue]:
    """``K0 = j N(jw0)/D'(jw0) = (-w0 sigma(x0) + j rho(x0)) / |D'(jw0)|^2`` with
    ``rho = Ne De' + x No Do'`` and ``sigma = No De' - Ne Do'``."""
    if not an.poles.axis:
        return []
    ne, no = even_odd_fmpq(an.tf.num)
    dd = an.tf.den.derivative()
    de, do = even_odd_fmpq(dd)
    xpoly = fmpq_poly([0, 1])
    rho = ne * de + xpoly * no * do
    sigma = no * de - ne * do
    mag = de * de + xpoly * do * do
    out = []
    for root in an.poles.axis:
        if root.mult != 1:
            continue
        real = sign_at_root(rho, root.poly, root.lo, root.hi) == 0
        sg = -sign_at_root(sigma, root.poly, root.lo, root.hi)
        rr = root.refine(1e-15)
        xm = (rr.lo + rr.hi) / 2
        m = mag(xm)
        approx = (
            complex(-to_float(sigma(xm) / m) * rr.omega(), to_float(rho(xm) / m)) if m != 0 else complex(0)
        )
        out.append(AxisResidue(root, real, sg, approx))
    return out
