"""Exact certification of SISO negative-imaginary properties (rational arithmetic, no grid).

For ``G = N/D`` with rational coefficients (docs/theory.md §5.4):

* ``N(s) D(-s)`` is a real polynomial; at ``s = jw`` its odd part gives
  ``Im( N(jw) D(-jw) ) = -w q(w^2)`` and its even part ``Re( N(jw) D(-jw) ) = r(w^2)``.
  With ``d(x) = |D(j sqrt x)|^2``,

  ``G(jw) = (r(x) - j w q(x)) / d(x)``,  ``H(w) = -2 Im G(jw) = 2 w q(x) / d(x)``,  ``x = w^2``.

* Write ``q = x^k qt`` with ``qt(0) != 0``. On ``w > 0`` away from pole frequencies the
  sign of ``H`` is the sign of ``qt(w^2)``. Root counts on ``(0, inf)`` come from Sturm
  chains ``p0 = qt, p1 = qt', p_{i+1} = -rem(p_{i-1}, p_i)`` computed over Q; the number
  of distinct roots in ``(0, inf)`` is ``V(0) - V(inf)`` (sign variations). The chain is
  the certificate.

Properties (docs/theory.md §2.1-§2.5, §5.4):

* **SNI**: ``D`` Hurwitz (exact Routh array over Q; a zero in the first column means not
  Hurwitz), ``deg N <= deg D``, ``qt`` has no root in ``(0, inf)`` and ``qt(0) > 0``.
* **NI** (Mabrok et al. 2014 definition, free-body poles allowed): no pole in ``Re s > 0``;
  imaginary-axis poles ``jw0`` (``w0 > 0``) simple with residue
  ``K0 = lim (s - jw0) j G(s) = j N(jw0) / D'(jw0)`` real and ``>= 0``; a pole at the origin
  at most double with ``lim s^2 G(s) >= 0``; in the square-free factorisation
  ``qt = prod f_i^i`` every factor of odd multiplicity has no root in ``(0, inf)``, and
  ``qt(0) > 0`` (or ``q`` identically zero).
* **SSNI**: SNI, ``k = 0`` (``lim_{w->0} H/w = 2 q(0)/d(0) > 0``) and ``deg q = deg D - 1``
  (``lim_{w->inf} w H(w) > 0``), docs/theory.md §2.4.
* **Lossless NI**: NI and ``q`` identically zero (``H = 0``), docs/theory.md §2.5.

Pole location, exactly. Let ``D = s^k0 Dp`` with ``Dp(0) != 0`` and
``S = gcd(Dp(s), Dp(-s))`` (monic). ``S`` collects every root ``r`` of ``Dp`` whose mirror
``-r`` is also a root, with its multiplicity; in particular all imaginary-axis roots. ``S``
is even, ``S(s) = beta(-s^2)``; its roots are on the imaginary axis exactly when every root
of ``beta`` is real and positive (Sturm count of each square-free factor), and the axis
poles are ``+-j sqrt(x0)`` for the positive roots ``x0`` of ``beta``, with multiplicity
their multiplicity in ``beta``. The rest ``Dp / S`` has no pair of roots ``+-r``, hence no
imaginary-axis root, and its Routh array over Q decides whether it is Hurwitz. Residue
signs at an algebraic ``x0`` are decided exactly: ``x0`` is held by a rational isolating
interval of a square-free polynomial, which is bisected until the polynomial whose sign is
wanted has no root in it (its Sturm count is 0); no floating point is involved.

Failure witnesses can be re-evaluated by a user: a rational frequency ``w*`` with
``Im G(jw*) > 0`` computed exactly (a :class:`fractions.Fraction`), also re-evaluated in
float64 through :func:`nisynth.lti.freqresp`; an exact polynomial factor holding a pole in
the closed right half plane; a residue sign; or, for an SNI failure that only touches
zero, the exact root as a polynomial with a rational isolating interval.

Rational data. When the model carries ``rational`` coefficients (transfer-function input)
they are used as given (``rational_source`` says whether they were exact rationals or
binary64 floats converted exactly). Otherwise the float matrices are converted exactly
(``Fraction(float)``) and ``G = N/D`` is computed exactly from
``det(sI - A + BC) = det(sI - A) (1 + C (sI - A)^{-1} B)`` (characteristic polynomials over
Q, python-flint; :func:`nisynth.lti.exact_siso`). The gcd of ``N`` and ``D`` is cancelled
exactly; no floating-point reduction is involved, and the verdict is exact for the rational
data analysed. The reduced transfer function is re-evaluated exactly from the data as given
(the given polynomials, or an exact complex solve of ``(jwI - A) x = B``) at rational test
frequencies, and so is every frequency witness before it is reported.

Hidden modes. The cancelled factor (``det(sI - A) / D`` for state-space data, the common
factor of the given numerator and denominator otherwise) holds exactly the hidden modes of
the realization. With ``realization="internal"`` (the default) they are judged exactly:
SNI/SSNI need them in ``Re s < 0``, NI/lossless need none in ``Re s > 0``; a violating mode
is the witness (``witness["hidden_mode"]``). ``realization="transfer"`` judges the transfer
function only.

Rounding sensitivity. An exact verdict on binary64 data can hinge on coefficients that are
pure rounding noise: a similarity transform of a relative-degree-two model leaves
``CB ~ 1e-17`` instead of 0 (the data then have relative degree one, and ``CB < 0`` makes them
exactly non-NI), and ``det A ~ 1e-17`` replaces a free-body pole at the origin. For
float-derived data the certifier therefore also analyses the transfer function with such
rounding-level coefficients set to zero, ``tol = 100 n eps``. The test is scale-aware: an end
coefficient ``c_k`` counts as rounding noise only when its term ``|c_k| w^k`` is at most ``tol``
times the polynomial's magnitude ``max_j |c_j| w^j`` over the band of pole and zero frequencies
(the nonzero roots once it is removed), i.e. at the lowest of them for trailing denominator
coefficients and at the highest for leading numerator coefficients, since a coefficient small
against the largest one can still dominate at low or high frequency. A numerator coefficient
must also leave ``q`` unchanged up to ``1e3 tol`` on that band (unless ``Im G`` is itself at
rounding level there), and for state-space data have rounding-level Markov parameters
(``|CB| <= tol ||C|| ||B||``, ``|CAB| <= tol ||C|| ||A|| ||B||``). When the two verdicts differ
the certificate is ``"inconclusive"`` and names the coefficients; exact rational input is never
second-guessed.

Options (besides ``realization``, ``rtol``, ``minreal_tol``): ``max_denominator_bits``
(default :data:`DEFAULT_MAX_BITS`), the largest bit length of a coefficient numerator or
denominator accepted; larger data give ``"inconclusive"`` instead of an unbounded
computation. ``minreal_tol`` is accepted for uniformity with the other methods and ignored:
the exact reduction uses no tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

import mpmath
import numpy as np
from flint import fmpq, fmpq_mat, fmpq_poly

from ..errors import ArgumentError, ModelError
from ..lti import LTISystem, as_system, exact_matrices, exact_siso, freqresp
from ..poly import (
    even_odd_fmpq,
    fmpq_poly_hi,
    fraction,
    fractions_hi,
    frequency_polys_fmpq,
    from_x_to_s2,
    halve,
    isolate_positive,
    reflect,
    routh_column,
    sign_at_root,
    sign_variations,
    sturm_chain,
    sturm_count,
    to_fmpq,
    trailing_zeros,
)
from .certificate import Certificate, Check
from .common import Prepared, check_options, fail_certificate, prepare, rel_tol

__all__ = ["certify_exact", "exact_transfer_function", "DEFAULT_MAX_BITS"]

#: default of the ``max_denominator_bits`` option
DEFAULT_MAX_BITS = 1 << 15

_EPS = float(np.finfo(float).eps)


# =============================================================== polynomial helpers
def _mpf(c: Any) -> mpmath.mpf:
    """A rational (fmpq, Fraction, int) as an 80-bit mpmath number (any magnitude)."""
    if isinstance(c, fmpq):
        p, q = int(c.p), int(c.q)
    elif isinstance(c, Fraction):
        p, q = c.numerator, c.denominator
    else:
        return mpmath.mpf(c)
    with mpmath.workprec(80):
        return mpmath.mpf(p) / q


def _flt(c: Any) -> float:
    """Nearest float of a rational; ``+-inf`` beyond the float64 range, never an exception."""
    return float(_mpf(c))


def _num(c: Any, digits: int = 10) -> str:
    """Decimal text of a rational of any magnitude (safe formatter for messages)."""
    return mpmath.nstr(_mpf(c), digits)


def _sqrt_flt(c: Any) -> float:
    """``sqrt`` of a nonnegative rational as a float (``inf`` beyond the float64 range)."""
    with mpmath.workprec(80):
        return float(mpmath.sqrt(_mpf(c)))


def _sqrt_num(c: Any, digits: int = 10) -> str:
    with mpmath.workprec(80):
        return mpmath.nstr(mpmath.sqrt(_mpf(c)), digits)


def _sign(v: Any) -> int:
    return (v > 0) - (v < 0)


def _fmt(p: fmpq_poly, var: str = "x") -> str:
    """Readable exact string, e.g. ``5*x^2 - 7*x + 12`` (sympy-parsable)."""
    cs = p.coeffs()
    terms = []
    for i in range(len(cs) - 1, -1, -1):
        c = cs[i]
        if c == 0:
            continue
        a = -c if c < 0 else c
        mon = "" if i == 0 else (var if i == 1 else f"{var}^{i}")
        body = mon if (mon and a == 1) else (f"{a}*{mon}" if mon else str(a))
        terms.append(("-" if c < 0 else "+", body))
    if not terms:
        return "0"
    out = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    for sg, body in terms[1:]:
        out += f" {sg} {body}"
    return out


def _brief(p: fmpq_poly, var: str = "x", limit: int = 160) -> str:
    """Exact string when short, else a float rendering marked ``~`` (the exact polynomial
    is kept in the witness)."""
    txt = _fmt(p, var)
    if len(txt) <= limit:
        return txt
    cs = p.coeffs()
    terms = [
        f"{'+' if c > 0 else ''}{_num(c, 6)}*{var}^{i}" for i, c in reversed(list(enumerate(cs))) if c != 0
    ]
    return "~ " + " ".join(terms) + " (exact in the witness)"


def _qstr(c: Any, limit: int = 200) -> str:
    """Exact text of a rational when it is at most about ``limit`` digits, else ``~decimal``."""
    p, q = (int(c.p), int(c.q)) if isinstance(c, fmpq) else (Fraction(c).numerator, Fraction(c).denominator)
    if max(abs(p).bit_length(), q.bit_length()) > 3.33 * limit:
        return f"~{_num(c, 10)}"
    return str(Fraction(p, q))


def _brief_num(c: fmpq, limit: int = 60) -> str:
    txt = _qstr(c, limit)
    return txt if len(txt) <= limit else f"~{_num(c, 10)}"


def _bits(p: fmpq_poly) -> int:
    return max([max(int(c.p).bit_length(), int(c.q).bit_length()) for c in p.coeffs()] + [0])


# ------------------------------------------------------------------ Sturm chains
@dataclass(frozen=True)
class _Root:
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
        return _flt((self.lo + self.hi) / 2)

    def omega(self) -> float:
        """``sqrt`` of the midpoint (the frequency of a root in ``x = w^2``), overflow-safe."""
        return _sqrt_flt((self.lo + self.hi) / 2)

    def omega_text(self, digits: int = 10) -> str:
        return _sqrt_num((self.lo + self.hi) / 2, digits)

    def refine(self, rel: float = 1e-12) -> _Root:
        """Bisect (sign change: the root is simple) until ``hi - lo <= rel * hi``."""
        lo, hi, f = self.lo, self.hi, self.poly
        if lo == hi:
            return self
        tol = to_fmpq(rel) if rel > 0 else fmpq(0)
        while hi - lo > tol * hi:
            lo, hi = halve(f, lo, hi)  # (mid, mid) at an exact root ends the loop
        return _Root(f, lo, hi, self.mult)

    def halve(self) -> _Root:
        lo, hi = halve(self.poly, self.lo, self.hi)
        return _Root(self.poly, lo, hi, self.mult)

    def interval(self) -> list[Fraction]:
        return [fraction(self.lo), fraction(self.hi)]


def _isolate_positive(f: fmpq_poly, mult: int = 1, chain: list[fmpq_poly] | None = None) -> list[_Root]:
    """The roots in ``(0, inf)`` of a square-free ``f`` with ``f(0) != 0``
    (:func:`nisynth.poly.isolate_positive`), held as :class:`_Root` of multiplicity ``mult``."""
    return [_Root(f, lo, hi, mult) for lo, hi in isolate_positive(f, chain)]


# ------------------------------------------------------------------ Routh array
@dataclass(frozen=True)
class _Routh:
    column: tuple[fmpq, ...]
    hurwitz: bool
    sign_changes: int | None  # None when a zero appeared in the first column

    def text(self) -> str:
        col = "[" + ", ".join(_brief_num(c, 40) for c in self.column) + "]"
        if self.sign_changes is None:
            return f"Routh first column {col} (zero entry: not Hurwitz)"
        return f"Routh first column {col}, {self.sign_changes} sign change(s)"


def _routh(p: fmpq_poly) -> _Routh:
    """Routh array over Q: Hurwitz iff all ``deg p + 1`` first-column entries are positive
    (leading coefficient made positive); a zero entry means not Hurwitz."""
    c = list(reversed(p.coeffs()))
    n = len(c) - 1
    if c[0] < 0:
        c = [-v for v in c]
    if n <= 0:
        return _Routh((c[0],), True, 0)
    col = routh_column(c)
    if any(v == 0 for v in col):
        return _Routh(tuple(col), False, None)
    changes = sum(1 for a, b in zip(col, col[1:]) if _sign(a) != _sign(b))
    return _Routh(tuple(col), changes == 0, changes)


def _rhp_root(p: fmpq_poly) -> complex:
    """Root of largest real part (numerical, for display only)."""
    roots = [complex(r) for r, _ in p.complex_roots()]
    return max(roots, key=lambda z: z.real)


# ================================================================ pole structure
@dataclass(frozen=True)
class _Poles:
    k0: int  # multiplicity of the pole at s = 0
    sym: fmpq_poly  # gcd(Dp(s), Dp(-s)), even
    rest: fmpq_poly  # Dp / sym: no imaginary-axis roots
    rest_routh: _Routh
    axis: tuple[_Root, ...]  # positive roots x0 = w0^2 of beta, with multiplicity
    off_axis: tuple[fmpq_poly, ...]  # factors f(-s^2) of sym holding right-half-plane roots

    @property
    def rhp(self) -> bool:
        return (not self.rest_routh.hurwitz) or bool(self.off_axis)


def _pole_structure(den: fmpq_poly) -> _Poles:
    k0 = trailing_zeros(den)
    dp = den.right_shift(k0) if k0 else den
    sym = dp.gcd(reflect(dp))
    rest = dp // sym
    axis: list[_Root] = []
    off: list[fmpq_poly] = []
    if sym.degree() > 0:
        beta, odd = even_odd_fmpq(sym)
        if not odd.is_zero():  # pragma: no cover - gcd(p(s), p(-s)) is even when p(0) != 0
            raise AssertionError("symmetric part of the denominator is not even")
        _, facs = beta.factor_squarefree()
        for f, m in facs:
            roots = _isolate_positive(f, int(m))
            axis += roots
            if len(roots) < f.degree():
                off.append(from_x_to_s2(f))
    axis.sort(key=lambda r: r.lo)
    return _Poles(k0, sym, rest, _routh(rest), tuple(axis), tuple(off))


def _rhp_witness(poles: _Poles) -> dict:
    """An exact polynomial factor of the denominator holding a root with ``Re s > 0``."""
    if not poles.rest_routh.hurwitz:
        _, facs = poles.rest.factor()
        for f, _m in facs:
            rt = _routh(f)
            if not rt.hurwitz:
                z = _rhp_root(f)
                return {
                    "factor": _fmt(f, "s"),
                    "routh": rt.text(),
                    "root": z,
                    "why": "irreducible factor with no imaginary-axis root that fails the Routh test",
                }
    f = poles.off_axis[0]
    return {
        "factor": _fmt(f, "s"),
        "root": _rhp_root(f),
        "why": "factor of gcd(D(s), D(-s)) whose roots come in pairs +-r off the imaginary axis",
    }


# ============================================================ exact transfer function
def _exact_matrices(sys: LTISystem) -> tuple[fmpq_mat, fmpq_mat, fmpq_mat, fmpq]:
    """Exact ``(A, B, C, D)`` of a SISO realization (:func:`nisynth.lti.exact_matrices`)."""
    n = sys.n
    Ae, Be, Ce, De = exact_matrices(sys)
    A = fmpq_mat(n, n, [to_fmpq(v) for row in Ae for v in row])
    B = fmpq_mat(n, 1, [to_fmpq(v) for row in Be for v in row])
    C = fmpq_mat(1, n, [to_fmpq(v) for row in Ce for v in row])
    return A, B, C, to_fmpq(De[0][0])


@dataclass(frozen=True)
class _TF:
    num: fmpq_poly
    den: fmpq_poly  # positive leading coefficient
    cancelled: fmpq_poly  # monic common factor removed: the hidden modes of the given data
    source: str  # "exact", "float" or "state-space"
    note: str
    exact_hidden: bool  # the cancelled factor is exactly the realization's hidden part
    full_num: fmpq_poly | None = None  # before cancellation (None for a modified transfer function)
    full_den: fmpq_poly | None = None


def _cancel(num: fmpq_poly, den: fmpq_poly) -> tuple[fmpq_poly, fmpq_poly, fmpq_poly]:
    g = num.gcd(den) if not num.is_zero() else den / den.leading_coefficient()
    num, den = num // g, den // g
    if den.leading_coefficient() < 0:
        num, den = -num, -den
    return num, den, g


def _exact_tf(prep: Prepared) -> _TF:
    """Exact coprime transfer function of the data as given and its hidden factor
    (:func:`nisynth.lti.exact_siso`: no floating-point reduction is involved)."""
    ex = exact_siso(prep.original)
    if ex.source == "state-space":
        given = (
            "exact rational state-space entries as given"
            if prep.original.rational_abcd is not None
            else "state-space matrices (float64) converted exactly to rationals"
        )
        note = (
            f"{given}; transfer function computed exactly from characteristic polynomials over Q "
            "and reduced by an exact gcd"
        )
    elif ex.source == "exact":
        note = "coefficients are exact rationals as given"
    else:
        note = (
            "float64 coefficients were converted exactly to rationals (Fraction(float)); "
            "the verdict is exact for those binary64 values"
        )
    return _TF(
        fmpq_poly_hi(ex.num),
        fmpq_poly_hi(ex.den),
        fmpq_poly_hi(ex.hidden),
        ex.source,
        note,
        True,
        fmpq_poly_hi(ex.full_num),
        fmpq_poly_hi(ex.full_den),
    )


def exact_transfer_function(system: Any) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...], str]:
    """Exact coprime ``(num, den, source)`` of a SISO model, highest power first.

    ``den`` has a positive leading coefficient; the scaling of the data is kept.

    Uses the model's rational coefficients when present, otherwise the exact transfer
    function of its (float) realization; the gcd is cancelled exactly
    (:func:`nisynth.lti.exact_siso`). ``source`` is ``"exact"``, ``"float"`` or ``"state-space"``.
    """
    sys = as_system(system)
    if not sys.is_siso:
        raise ArgumentError(
            f"exact_transfer_function needs a SISO system; got {sys.m} inputs, {sys.p} outputs"
        )
    ex = exact_siso(sys)
    return ex.num, ex.den, ex.source


def _g_original(prep: Prepared, tf: _TF, w: Fraction) -> tuple[Fraction, Fraction] | None:
    """Exact ``(Re, Im)`` of ``G(jw)`` evaluated from the data as given (``None`` at a pole of the
    given data): the given polynomials for transfer-function data, an exact complex linear solve
    ``(jwI - A) x = B`` for state-space data."""
    sys = prep.original
    if tf.source != "state-space" or sys.n == 0:
        num, den = tf.full_num, tf.full_den
        xw = to_fmpq(w * w)
        ne, no = even_odd_fmpq(num)
        de, do = even_odd_fmpq(den)
        a, b = fraction(ne(xw)), w * fraction(no(xw))
        c, d = fraction(de(xw)), w * fraction(do(xw))
        m = c * c + d * d
        if m == 0:
            return None
        return (a * c + b * d) / m, (b * c - a * d) / m
    A, B, C, dd = _exact_matrices(sys)
    n = sys.n
    wq = to_fmpq(w)
    M = fmpq_mat(2 * n, 2 * n)
    rhs = fmpq_mat(2 * n, 1)
    for i in range(n):
        for j in range(n):
            M[i, j] = -A[i, j]
            M[n + i, n + j] = -A[i, j]
        M[i, n + i] = -wq
        M[n + i, i] = wq
        rhs[i, 0] = B[i, 0]
    try:
        x = M.solve(rhs)
    except ZeroDivisionError:
        return None
    re = dd + sum((C[0, j] * x[j, 0] for j in range(n)), fmpq(0))
    im = sum((C[0, j] * x[n + j, 0] for j in range(n)), fmpq(0))
    return fraction(re), fraction(im)


#: relative size (per unit of degree) below which a coefficient of float-derived data counts
#: as rounding noise in :func:`_rounding_alternative`
ROUNDING_RTOL = 100 * _EPS

#: a numerator coefficient removed as rounding noise may change ``q`` by at most this factor
#: times the rounding tolerance relative to ``q`` (cancellation in ``Im N(jw) D(-jw)`` amplifies
#: coefficient noise), see :func:`_q_insensitive`
Q_ROUNDING_FACTOR = 1e3


def _log_abs(c: fmpq) -> float:
    """``log|c|`` without overflow (``-inf`` for 0)."""
    if c == 0:
        return -math.inf
    return (math.log(abs(int(c.p))) if abs(int(c.p)) < 2**1000 else int(c.p).bit_length() * math.log(2)) - (
        math.log(int(c.q)) if int(c.q) < 2**1000 else int(c.q).bit_length() * math.log(2)
    )


def _root_magnitudes(p: fmpq_poly) -> list[float]:
    """Magnitudes of the nonzero roots of ``p`` (float64, for scaling heuristics only; empty when
    the coefficients defeat float64)."""
    if p.is_zero():
        return []
    k = trailing_zeros(p)
    p = p.right_shift(k) if k else p
    if p.degree() < 1:
        return []
    c = [_flt(v) for v in p.coeffs()]
    if not all(math.isfinite(v) for v in c) or c[-1] == 0 or c[0] == 0:
        return []
    return [float(abs(z)) for z in _float_roots(c[::-1]) if 0 < abs(z) < math.inf]


def _terms_negligible(coeffs: list[fmpq], ends: list[int], w: float, tol: float) -> bool:
    """``|c_i| w^i <= tol * max_{j not in ends} |c_j| w^j`` for every ``i`` in ``ends`` (in logs:
    no overflow at any magnitude)."""
    lw = math.log(w)
    ref = max(_log_abs(c) + j * lw for j, c in enumerate(coeffs) if j not in ends)
    return all(_log_abs(coeffs[i]) + i * lw <= math.log(tol) + ref for i in ends)


def _negligible(
    coeffs: list[fmpq], other: fmpq_poly, tol: float, from_top: bool, fallback: float, kmax: int = 3
) -> list[int]:
    """Indices (ascending powers) of the end coefficients that are at rounding level.

    The ``k`` end coefficients (``k <= kmax``, the smallest that works; the ``k``-th from the
    chosen end must be nonzero) are negligible when each term ``|c_i| w^i`` is at most ``tol``
    times the polynomial's magnitude ``max_j |c_j| w^j`` (other terms) over the frequency band
    ``[w_lo, w_hi]`` spanned by the nonzero roots of the polynomial without them and of
    ``other`` (the other polynomial of ``G``): a coefficient small against the largest one can
    still dominate at low or high frequency. For an end term the ratio is monotone in ``w``, so
    the test is made at ``w_lo`` for trailing and at ``w_hi`` for leading coefficients.
    ``fallback`` is the frequency used when there is no such root. Only nonzero coefficients
    are returned.
    """
    m = len(coeffs) - 1
    if m < 1:
        return []
    order = list(range(m, -1, -1)) if from_top else list(range(m + 1))
    omags = _root_magnitudes(other)
    for k in range(1, min(kmax, m) + 1):
        if coeffs[order[k]] == 0:
            continue
        ends = [i for i in order[:k] if coeffs[i] != 0]
        if not ends:
            continue
        rest = fmpq_poly([fmpq(0) if i in ends else c for i, c in enumerate(coeffs)])
        mags = _root_magnitudes(rest) + omags
        w = (max(mags) if from_top else min(mags)) if mags else fallback
        if 0 < w < math.inf and _terms_negligible(coeffs, ends, w, tol):
            return ends
    return []


def _log_max_term(p: fmpq_poly, lx: float) -> float:
    """``log max_j |p_j| x^j`` at ``x = e^lx`` (``-inf`` for the zero polynomial)."""
    return max((_log_abs(c) + j * lx for j, c in enumerate(p.coeffs()) if c != 0), default=-math.inf)


def _q_insensitive(
    num: fmpq_poly, dnum: fmpq_poly, den: fmpq_poly, band: tuple[float, float], tol: float
) -> bool:
    """Whether removing the numerator terms ``dnum`` leaves ``Im G`` unchanged up to rounding on
    ``band`` (17 log-spaced samples): at every sample ``q`` (``Im N(jw) D(-jw) = -w q(w^2)``, whose
    sign decides the frequency conditions) changes by at most ``tol`` times its magnitude
    ``max_j |q_j| x^j``, or else ``Im G`` is itself at rounding level against ``|G|`` on the whole
    band (``w |q| <= tol |N| |D|``, a lossless model up to rounding). A numerator coefficient that is
    tiny against ``N`` but carries ``q`` (``Im G`` small against ``|G|``) is genuine."""
    q = -even_odd_fmpq(num * reflect(den))[1]
    dq = -even_odd_fmpq(dnum * reflect(den))[1]
    lo, hi = math.log(band[0]), math.log(band[1])
    lt = math.log(tol)
    small_change = lossless = True
    for i in range(17):
        lw = lo + (hi - lo) * i / 16
        lq = _log_max_term(q, 2 * lw)
        small_change = small_change and _log_max_term(dq, 2 * lw) <= lt + lq
        lossless = lossless and lw + lq <= lt + _log_max_term(num, lw) + _log_max_term(den, lw)
    return small_change or lossless


def _markov_negligible(ncf: list[fmpq], den: fmpq_poly, norms: dict, tol: float) -> list[int]:
    """Leading coefficients of ``N - G(inf) D`` whose Markov parameters are at rounding level:
    ``|CB| <= tol ||C|| ||B||`` and then ``|CAB| <= tol ||C|| ||A|| ||B||`` (``CB = nu_{n-1}/d_n``,
    ``CAB = (nu_{n-2} - d_{n-1} CB)/d_n`` for ``N - G(inf) D = sum nu_i s^i``, ``D = sum d_i s^i``)."""
    n = den.degree()
    dc = den.coeffs()
    lc = dc[n]
    cb = ncf[n - 1] / lc
    scale = norms["C"] * norms["B"]
    if cb == 0 or _flt(abs(cb)) > tol * scale:
        return []
    out = [n - 1]
    if n >= 2:
        cab = (ncf[n - 2] - dc[n - 1] * cb) / lc
        if cab != 0 and _flt(abs(cab)) <= tol * scale * max(norms["A"], _EPS):
            out.append(n - 2)
    return out


def _rounding_alternative(tf: _TF, sys: LTISystem) -> tuple[_TF, str] | None:
    """For float-derived data: the transfer function with rounding-level coefficients set to
    zero (leading coefficients of the strictly proper numerator, e.g. a ``CB ~ 1e-17`` left by
    a similarity transform of a relative-degree-two model, and trailing coefficients of the
    denominator, e.g. ``det A ~ 1e-17`` for a free-body model), judged scale-aware against the
    polynomial's magnitude at the edge of the band of pole and zero frequencies
    (:func:`_negligible`; the fallback frequency is ``max |pole|``, and ``||A||_2`` for state-space
    data, whose numerator coefficients must also have rounding-level Markov parameters,
    :func:`_markov_negligible`). ``None`` if there are none."""
    if tf.source == "exact" or tf.den.degree() < 1:
        return None
    n = tf.den.degree()
    dcf = [_flt(c) for c in tf.den.coeffs()]
    if not all(math.isfinite(v) for v in dcf):
        return None
    rts = _float_roots(dcf[::-1])
    rho = float(np.max(np.abs(rts))) if rts.size else 0.0
    norms = sys.norms()
    if tf.source == "state-space":
        rho = max(rho, norms["A"])
    rho = rho if rho > 0 and math.isfinite(rho) else 1.0
    tol = ROUNDING_RTOL * n
    dfeed = tf.num.coeffs()[n] / tf.den.leading_coefficient() if tf.num.degree() == n else fmpq(0)
    nsp = tf.num - tf.den * dfeed
    ncf = nsp.coeffs() + [fmpq(0)] * (n - len(nsp.coeffs()))
    dco = tf.den.coeffs()
    zn = _negligible(ncf, tf.den, tol, True, rho)
    if tf.source == "state-space" and zn:  # both scale-aware and rounding-level Markov parameters
        zm = _markov_negligible(ncf, tf.den, norms, tol)
        zn = [i for i in zn if i in zm]
    if zn:
        dnum = fmpq_poly([c if i in zn else fmpq(0) for i, c in enumerate(ncf)])
        mags = _root_magnitudes(nsp - dnum) + _root_magnitudes(tf.den)
        band = (min(mags), max(mags)) if mags else (rho, rho)
        if not _q_insensitive(tf.num, dnum, tf.den, band, Q_ROUNDING_FACTOR * tol):
            zn = []
    for i in zn:
        ncf[i] = fmpq(0)
    # a feedthrough at rounding level against the strictly proper part over the pole band (e.g.
    # 1e-123 left by float arithmetic on a strictly proper model) is noise too
    feed_noise = False
    if dfeed != 0 and tf.source != "state-space":
        pm = _root_magnitudes(tf.den) or [rho]
        sp = fmpq_poly(ncf)
        if not sp.is_zero():
            lg = min(
                _log_max_term(sp, math.log(w)) - _log_max_term(tf.den, math.log(w))
                for w in (min(pm), max(pm))
            )
            feed_noise = _log_abs(dfeed) <= math.log(tol) + lg
    if feed_noise:
        dfeed = fmpq(0)
    # the band for the denominator's trailing coefficients comes from the numerator *without* its
    # rounding-level terms: a noise term of a few ulps puts a spurious root near 1e139 that would
    # make every genuine low-order denominator coefficient look negligible
    zd = _negligible(dco, fmpq_poly(ncf) + tf.den * dfeed, tol, False, rho)
    if not zn and not zd and not feed_noise:
        return None
    for i in zd:
        dco[i] = fmpq(0)
    den2 = fmpq_poly(dco)
    num2, den2, g = _cancel(fmpq_poly(ncf) + den2 * dfeed, den2)
    what = "rounding-level coefficient(s) " + ", ".join(
        [f"s^{i} of N - G(inf) D: {_num(nsp.coeffs()[i], 3)}" for i in zn]
        + [f"s^{i} of D: {_num(tf.den.coeffs()[i], 3)}" for i in zd]
        + (["the feedthrough G(inf)"] if feed_noise else [])
    )
    return _TF(num2, den2, tf.cancelled, tf.source, tf.note, tf.exact_hidden), what


# ================================================================== the analysis
@dataclass
class _Analysis:
    tf: _TF
    q: fmpq_poly
    r: fmpq_poly
    d: fmpq_poly
    k: int
    qt: fmpq_poly
    chain: list[fmpq_poly]
    v0: int | None
    vinf: int | None
    sqf: list[tuple[fmpq_poly, int, int]]  # (factor, multiplicity, roots in (0, inf))
    poles: _Poles
    routh: _Routh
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
        return complex(_flt(fraction(self.r(x)) / dv), _flt(-wf * fraction(self.q(x)) / dv))


def _analyse(tf: _TF) -> _Analysis:
    num, den = tf.num, tf.den
    q, d, r = frequency_polys_fmpq(num, den)
    poles = _pole_structure(den)
    if q.is_zero():
        return _Analysis(tf, q, r, d, 0, q, [], None, None, [], poles, _routh(den))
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
    an = _Analysis(tf, q, r, d, k, qt, chain, v0, vinf, sqf, poles, _routh(den))
    an.extra["chains"] = chains
    return an


# ------------------------------------------------------------------ residues
@dataclass(frozen=True)
class _Residue:
    root: _Root
    real: bool
    sign: int  # sign of K0 when real
    approx: complex


def _axis_residues(an: _Analysis) -> list[_Residue]:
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
        approx = complex(-_flt(sigma(xm) / m) * rr.omega(), _flt(rho(xm) / m)) if m != 0 else complex(0)
        out.append(_Residue(root, real, sg, approx))
    return out


# ------------------------------------------------------------------ witnesses
def _rational_sqrt_inside(lo: fmpq, hi: fmpq | None) -> Fraction:
    """A dyadic rational ``w > 0`` with ``lo < w^2 < hi`` (``hi = None``: no upper bound), found
    in integer arithmetic (no float conversion, any magnitude)."""
    L = fraction(lo)
    H = 2 * L + 1 if hi is None else fraction(hi)
    gap = H - L
    k = max(0, (gap.denominator.bit_length() - gap.numerator.bit_length()) // 2)
    while True:
        top = H * 4**k  # w = a / 2^k with L 4^k < a^2 < H 4^k
        a = math.isqrt(top.numerator // top.denominator)
        while a > 0 and a * a >= top:
            a -= 1
        if a > 0 and Fraction(a * a, 4**k) > L:
            return Fraction(a, 2**k)
        k += 1


def _points_inside(lo: fmpq, hi: fmpq | None, count: int) -> list[Fraction]:
    """``count`` distinct rational frequencies ``w`` with ``w^2`` spread over ``(lo, hi)``."""
    L = fraction(lo)
    H = 2 * L + 1 if hi is None else fraction(hi)
    out = []
    for i in range(count):
        a = L + (H - L) * i / count
        b = L + (H - L) * (i + 1) / count
        out.append(_rational_sqrt_inside(to_fmpq(a), to_fmpq(b)))
    return out


def _float_roots(c: list[float]) -> np.ndarray:
    """Float roots of a polynomial (highest power first) for scaling heuristics only; empty when
    the coefficients' range defeats float64 (e.g. a subnormal leading coefficient)."""
    try:
        with np.errstate(all="ignore"):
            r = np.roots(c)
    except np.linalg.LinAlgError:
        return np.zeros(0, complex)
    return r[np.isfinite(r)]


def _scale(an: _Analysis) -> float:
    """Characteristic frequency: geometric mean of the nonzero pole and zero magnitudes."""
    mags = []
    for p in (an.tf.den, an.tf.num):
        if p.degree() > 0:
            c = [_flt(v) for v in p.coeffs()]
            if all(math.isfinite(v) for v in c):
                rts = _float_roots(c[::-1])
                mags += [abs(z) for z in rts if np.isfinite(z) and abs(z) > 0]
    if not mags:
        return 1.0
    s = float(np.exp(np.mean(np.log(mags))))
    return s if math.isfinite(s) and s > 0 else 1.0


def _find_violation(an: _Analysis, scale: float, sys: LTISystem) -> dict:
    """Rational ``w*`` with ``Im G(jw*) > 0`` near the largest violation: the float64
    objective ``Im G(jw)`` (freqresp of the realization) is maximised on each interval where
    ``q < 0``, the maximiser rationalised, and the value re-computed exactly."""
    from scipy.optimize import minimize_scalar

    roots: list[_Root] = []
    for (f, m, c), ch in zip(an.sqf, an.extra["chains"]):
        if m % 2 == 1 and c:
            roots += [r.refine(1e-10) for r in _isolate_positive(f, m, ch)]
    roots.sort(key=lambda r: r.lo)
    changed = True
    while changed:  # make the isolating intervals disjoint
        changed = False
        for i in range(len(roots) - 1):
            if roots[i].hi >= roots[i + 1].lo:
                roots[i], roots[i + 1] = roots[i].halve(), roots[i + 1].halve()
                changed = True
    pole_w = [w for w in (r.omega() for r in an.poles.axis) if math.isfinite(w)]

    def img_many(ws: Any) -> np.ndarray:
        try:
            with np.errstate(all="ignore"):
                v = freqresp(sys, ws)[:, 0, 0].imag
        except Exception:  # noqa: BLE001 - a grid point on a pole: no float value there
            v = np.full(len(ws), -np.inf)
        return np.where(np.isfinite(v), v, -np.inf)

    def img(w: float) -> float:
        return float(img_many([w])[0])

    sgn = _sign(an.qt0)
    bounds = [fmpq(0)] + [b for r in roots for b in (r.lo, r.hi)] + [None]
    cands = []
    for i in range(len(roots) + 1):
        lo, hi = bounds[2 * i], bounds[2 * i + 1]
        if sgn < 0:
            wl = _sqrt_flt(lo)
            if not math.isfinite(wl):  # the violating interval lies beyond float64 frequencies
                cands.append((0.0, None, lo, hi))
                sgn = -sgn
                continue
            wh = _sqrt_flt(hi) if hi is not None else max(1e3 * scale, 1e2 * wl, 1.0)
            wh = min(wh, 1e150)
            a = wl * (1 + 1e-9) if wl > 0 else min(1e-3 * scale, wh * 1e-3)
            b = wh * (1 - 1e-9)
            grid = np.geomspace(a, b, 257) if (0 < a < b and math.isfinite(b)) else np.array([])
            grid = [w for w in grid if all(abs(w - p) > 1e-3 * p for p in pole_w)]
            vals = img_many(grid) if grid else np.array([])
            if vals.size:
                j = int(np.argmax(vals))
                w_best, f_best = grid[j], float(vals[j])
                lo_b, hi_b = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]
                if hi_b > lo_b:
                    res = minimize_scalar(
                        lambda w: -img(w),
                        bounds=(lo_b, hi_b),
                        method="bounded",
                        options={"xatol": 1e-12 * hi_b},
                    )
                    if -res.fun > f_best:
                        w_best, f_best = float(res.x), float(-res.fun)
                cands.append((f_best, w_best, lo, hi))
            else:
                cands.append((0.0, None, lo, hi))
        sgn = -sgn
    cands.sort(key=lambda c: -c[0] if math.isfinite(c[0]) else math.inf)
    for f_best, w_best, lo, hi in cands:
        best: tuple[Fraction, Fraction] | None = None
        if w_best is not None:
            for kd in range(0, 17):
                wq = Fraction(w_best).limit_denominator(10**kd) if kd < 16 else Fraction(w_best)
                if wq <= 0:
                    continue
                v = an.im_g(wq)
                if v is None or v <= 0:
                    continue
                if best is None or v > best[1]:
                    best = (wq, v)
                if f_best > 0 and v >= (1 - 1e-3) * Fraction(f_best):
                    break
        count = 1
        while best is None:
            # q < 0 on (lo, hi) except at finitely many points (even-multiplicity roots, poles):
            # exact sampling finds a violating rational frequency
            for wq in _points_inside(lo, hi, count):
                v = an.im_g(wq)
                if v is not None and v > 0:
                    best = (wq, v)
                    break
            count *= 2
        wq, v = best
        return _violation(wq, v)
    raise AssertionError("no interval with q < 0 although the frequency condition fails")  # pragma: no cover


def _violation(w: Fraction, v: Fraction) -> dict:
    """Witness entry for an exact ``Im G(jw) = v`` (floats overflow-safe)."""
    return {"omega": _flt(w), "omega_exact": w, "im_G": _flt(v), "im_G_exact": v, "H": -2 * _flt(v)}


def _touch_witness(an: _Analysis) -> dict | None:
    """The smallest root of ``qt`` in ``(0, inf)`` that is not a pole frequency (all such roots
    have even multiplicity here): ``Im G(jw0) = 0`` exactly there. ``None`` when every such root
    is a pole frequency (an imaginary-axis pole is then the witness)."""
    best: _Root | None = None
    for f, m, c in an.sqf:
        if not c:
            continue
        _, irr = f.factor()
        for g, _mm in irr:
            if g.gcd(an.d).degree() > 0:  # g divides d: its roots are pole frequencies
                continue
            for r in _isolate_positive(g, m):
                if best is None or r.hi <= best.lo:
                    best = r
    if best is None:
        return None
    r = best.refine(1e-15)
    out = {
        "touch": True,
        "x_poly": _fmt(r.poly, "x"),
        "x_interval": r.interval(),
        "multiplicity": r.mult,
        "omega_interval": [_sqrt_flt(r.lo), _sqrt_flt(r.hi)],
        "omega": r.omega(),
        "omega_text": r.omega_text(),
        "im_G_exact": Fraction(0),
        "im_G": 0.0,
    }
    if r.exact:
        x0 = fraction(r.lo)
        a, b = math.isqrt(x0.numerator), math.isqrt(x0.denominator)
        if a * a == x0.numerator and b * b == x0.denominator:
            out["omega_exact"] = Fraction(a, b)
    return out


_PROBES = (
    Fraction(1),
    Fraction(3, 2),
    Fraction(7, 3),
    Fraction(1, 3),
    Fraction(11, 2),
    Fraction(1, 7),
    Fraction(13, 3),
    Fraction(2, 9),
)


def _probe_points(scale: float, pole_w: list[float]) -> Iterator[Fraction]:
    """Rational probe frequencies around ``scale``, at least 5% away from the pole frequencies
    listed (the probes go on, further apart, when the first ones are excluded)."""
    sc = Fraction(scale).limit_denominator(1000) if 0 < scale < 1e300 else Fraction(1)
    sc = sc or Fraction(1)
    pole_w = [p for p in pole_w if math.isfinite(p)]  # beyond float64: far from every probe
    k = 0
    while True:
        for p in _PROBES:
            w = p * sc * Fraction(101, 100) ** k
            wf = _flt(w)
            if all(abs(wf - pw) > 0.05 * pw for pw in pole_w):
                yield w
        k += 1


def _regular_point(an: _Analysis, scale: float) -> Fraction:
    """A rational frequency at least 5% away from every imaginary-axis pole frequency."""
    for w in _probe_points(scale, [r.omega() for r in an.poles.axis]):
        if an.im_g(w) is not None:
            return w
    raise AssertionError("no regular probe frequency")  # pragma: no cover


def _nonzero_im_witness(an: _Analysis, scale: float) -> dict:
    """A rational frequency where ``Im G(jw) != 0`` (refutes losslessness; ``q`` has finitely
    many roots, so the probes find one)."""
    for w in _probe_points(scale, []):
        v = an.im_g(w)
        if v is not None and v != 0:
            return _violation(w, v)
    raise AssertionError("q is not zero but vanishes at every probe")  # pragma: no cover


# ------------------------------------------------------------------ float64 checks
def _safe_freqresp(sys: LTISystem, ws: list[float]) -> np.ndarray:
    """``G(jw)`` of a float64 realization, ``nan`` where it cannot be evaluated (a pole of the
    realization, an overflowing frequency)."""
    out = np.full(len(ws), complex(math.nan, math.nan))
    for i, w in enumerate(ws):
        if not math.isfinite(w):
            continue
        try:
            with np.errstate(all="ignore"):
                out[i] = complex(freqresp(sys, [w])[0, 0, 0])
        except (ModelError, np.linalg.LinAlgError):
            pass
    return out


def _cabs(z: complex) -> float:
    """``|z|`` without OverflowError (``inf`` beyond the float64 range)."""
    with np.errstate(all="ignore"):
        return float(np.hypot(z.real, z.imag))


def _float_tol(sys: LTISystem, w: float, g: complex, rtol: float | None) -> float:
    with np.errstate(all="ignore"):
        cond = float(np.linalg.cond(1j * w * np.eye(sys.n) - sys.A)) if sys.n else 1.0
    return (1e3 * rel_tol(sys, rtol) + 1e3 * _EPS * cond) * max(1.0, _cabs(g))


def _float_system(tf: _TF, prep: Prepared) -> LTISystem:
    """The float64 realization the exact data were computed from: the one given."""
    return prep.original


def _cross_check(an: _Analysis, prep: Prepared, scale: float, rtol: float | None) -> tuple[Check, dict]:
    """The exact transfer function, re-evaluated exactly from the data as given (given
    polynomials, or an exact complex solve ``(jwI - A) x = B``) at rational test frequencies,
    must agree exactly. The float64 frequency response of the realization is compared for
    information only (it cannot overrule exact arithmetic)."""
    pole_w = [r.omega() for r in an.poles.axis]
    ws: list[Fraction] = []
    vals: list[tuple[Fraction, Fraction]] = []
    for tries, w in enumerate(_probe_points(scale, pole_w)):
        if len(ws) == 3 or tries > 300:
            break
        gi = an.im_g(w)
        go = _g_original(prep, an.tf, w)
        if gi is None or go is None:
            continue
        x = to_fmpq(w * w)
        ws.append(w)
        vals.append(go)
        if go != (fraction(an.r(x)) / fraction(an.d(x)), gi):
            return (
                Check(
                    "exact transfer function re-evaluated from the data",
                    None,
                    _num(w, 10),
                    None,
                    f"G(j w) at w = {w} from the data as given differs from the reduced exact "
                    "transfer function: the reduction cannot be confirmed",
                ),
                {},
            )
    det = (
        "G(j w) computed exactly from the data as given equals the reduced exact transfer function "
        f"at w = {', '.join(str(w) for w in ws)}"
    )
    check = Check(
        "exact transfer function re-evaluated from the data",
        True if ws else None,
        ", ".join(str(w) for w in ws),
        None,
        det if ws else "no regular test frequency found",
    )
    sys = prep.original
    wf = [_flt(w) for w in ws]
    gf = _safe_freqresp(sys, wf)
    worst = 0.0
    for w, g, (re, im) in zip(wf, gf, vals):
        ge = complex(_flt(re), _flt(im))
        err = _cabs(complex(g) - ge)
        tol = _float_tol(sys, w, ge, rtol)
        worst = max(worst, err / tol if (tol > 0 and math.isfinite(err)) else math.inf)
    info = {
        "omega": wf,
        "worst_error_over_tol": worst,
        "agrees": bool(worst <= 1.0),
        "note": "float64 freqresp of the given realization against the exact values (information only)",
    }
    return check, info


def _recheck_violation(viol: dict, sys: LTISystem, rtol: float | None) -> Check:
    w = viol["omega"]
    g = complex(_safe_freqresp(sys, [w])[0])
    wt = viol.get("omega_text") or _num(viol.get("omega_exact", w), 10)
    if not math.isfinite(_cabs(g)):
        name = (
            "float64 re-evaluation: Im G(j w0) = 0"
            if viol.get("touch")
            else "float64 re-evaluation: Im G(j w*) > 0"
        )
        return Check(
            name,
            None,
            None,
            None,
            f"freqresp cannot evaluate the realization at w = {wt}; the exact value decides",
        )
    tol = _float_tol(sys, w, g, rtol)
    if viol.get("touch"):
        ok = abs(g.imag) <= max(tol, 1e3 * _EPS * max(1.0, _cabs(g)))
        return Check(
            "float64 re-evaluation: Im G(j w0) = 0",
            True if ok else None,
            g.imag,
            tol,
            f"freqresp gives Im G(j {wt}) = {g.imag:.3g} (exact value 0)",
        )
    ok = g.imag > tol
    det = f"freqresp gives Im G(j {wt}) = {g.imag:.6g} (exact {_num(viol['im_G_exact'], 6)})"
    if not ok:
        det += "; float64 cannot resolve this violation, the exact value decides"
    return Check("float64 re-evaluation: Im G(j w*) > 0", True if ok else None, g.imag, tol, det)


def _recheck_exact(viol: dict, prep: Prepared, tf: _TF, strict_sign: bool) -> Check | None:
    """Re-evaluate a frequency witness exactly from the data as given (no reduction in between).
    ``strict_sign``: the witness claims ``Im G > 0``; otherwise ``Im G != 0``."""
    w = viol.get("omega_exact")
    if w is None:
        return None
    go = _g_original(prep, tf, w)
    want = viol["im_G_exact"]
    if viol.get("touch"):
        ok = go is not None and go[1] == 0
    else:
        ok = go is not None and go[1] == want and (go[1] > 0 if strict_sign else go[1] != 0)
    val = None if go is None else _num(go[1], 10)
    det = (
        f"Im G(j {w}) computed exactly from the data as given = {val}"
        if go is not None
        else f"the data as given have a pole at j {w}"
    )
    return Check("exact re-evaluation of the witness from the data", True if ok else None, val, None, det)


# ================================================================= checks per property
def _strict_checks(an: _Analysis, prop: str) -> tuple[list[Check], dict]:
    checks: list[Check] = []
    wit: dict = {}
    n = an.tf.den.degree()
    rt = an.routh
    checks.append(
        Check(
            "denominator Hurwitz",
            rt.hurwitz,
            rt.text(),
            None,
            "D(s) = " + _brief(an.tf.den, "s") + ("" if rt.hurwitz else ": not Hurwitz"),
        )
    )
    if not rt.hurwitz:
        wit["pole"] = _pole_witness(an)
    if an.q_zero:
        checks.append(
            Check(
                "q has no root in (0,inf)",
                False,
                "q = 0 identically",
                None,
                "Im G(jw) = 0 for every w: not strictly NI",
            )
        )
    else:
        cnt = an.n_pos_roots
        checks.append(
            Check(
                "q has no root in (0,inf)",
                cnt == 0,
                f"V(0) - V(inf) = {an.v0} - {an.vinf} = {cnt}",
                None,
                f"Sturm count of qt = {_brief(an.qt)} on (0, inf)",
            )
        )
        qt0 = an.qt0
        checks.append(
            Check("q(0+) > 0", qt0 > 0, str(qt0), None, f"qt(0) = {_brief_num(qt0)} with q = x^{an.k} qt")
        )
    if prop == "ssni":
        q0 = an.q(fmpq(0)) if not an.q_zero else fmpq(0)
        checks.append(
            Check(
                "q(0) > 0",
                q0 > 0,
                str(q0),
                None,
                "lim_{w->0+} H(w)/w = 2 q(0)/d(0) = "
                f"{2 * q0 / an.d(fmpq(0)) if an.d(fmpq(0)) != 0 else 'undefined'}",
            )
        )
        dq = an.q.degree()
        lim = (2 * an.q.leading_coefficient() / an.d.leading_coefficient()) if dq == n - 1 else 0
        checks.append(
            Check(
                "deg q = deg D - 1",
                dq == n - 1,
                f"deg q = {dq}, deg D = {n}",
                None,
                f"lim_{{w->inf}} w H(w) = {lim}",
            )
        )
    return checks, wit


def _pole_witness(an: _Analysis) -> dict:
    return _poles_witness(an.poles)


def _poles_witness(po: _Poles) -> dict:
    """The first pole of ``po`` with ``Re s >= 0`` (right half plane, origin, imaginary axis)."""
    if po.rhp:
        return {"kind": "right-half-plane pole", **_rhp_witness(po)}
    if po.k0 > 0:
        return {"kind": "pole at s = 0", "factor": f"s^{po.k0}" if po.k0 > 1 else "s", "multiplicity": po.k0}
    r = po.axis[0].refine(1e-15)
    return {
        "kind": "imaginary-axis pole",
        "factor": _fmt(from_x_to_s2(r.poly), "s"),
        "x_interval": r.interval(),
        "omega": r.omega(),
        "omega_text": r.omega_text(),
        "multiplicity": r.mult,
    }


def _ni_checks(an: _Analysis, prop: str) -> tuple[list[Check], dict]:
    checks: list[Check] = []
    wit: dict = {}
    po = an.poles
    det = f"D = s^{po.k0} S R with S = gcd(Dp(s), Dp(-s)) = {_brief(po.sym, 's')}; R: {po.rest_routh.text()}"
    if po.sym.degree() > 0:
        det += (
            "; S has all its roots on the imaginary axis"
            if not po.off_axis
            else "; S has roots off the imaginary axis (pairs +-r, one in Re s > 0)"
        )
    val = (
        "no pole in Re s > 0"
        if not po.rhp
        else f"pole(s) in Re s > 0: {'R fails the Routh test' if not po.rest_routh.hurwitz else ''}"
        f"{'; ' if (not po.rest_routh.hurwitz and po.off_axis) else ''}"
        f"{'S has roots off the axis' if po.off_axis else ''}"
    )
    checks.append(Check("no pole in Re s > 0", not po.rhp, val, None, det))
    if po.rhp:
        wit["pole"] = {"kind": "right-half-plane pole", **_rhp_witness(po)}
    multi = [r for r in po.axis if r.mult > 1]
    axis_txt = [
        f"w0 = {r.refine(1e-12).omega_text()} (x0 root of {_brief(r.poly)} in "
        f"[{_brief_num(r.lo)}, {_brief_num(r.hi)}]), multiplicity {r.mult}"
        for r in po.axis
    ]
    checks.append(
        Check(
            "imaginary-axis poles simple",
            not multi,
            axis_txt or "none",
            None,
            f"{len(po.axis)} pole pair(s) +-j w0 with w0 > 0",
        )
    )
    if multi and "pole" not in wit:
        r = multi[0].refine(1e-15)
        wit["pole"] = {
            "kind": "repeated imaginary-axis pole",
            "factor": _fmt(from_x_to_s2(r.poly), "s"),
            "multiplicity": r.mult,
            "omega": r.omega(),
            "x_interval": r.interval(),
        }
    checks.append(
        Check(
            "pole at s = 0 at most double",
            po.k0 <= 2,
            po.k0,
            None,
            f"pole at the origin of multiplicity {po.k0}",
        )
    )
    if po.k0 > 2 and "pole" not in wit:
        wit["pole"] = {
            "kind": "pole at s = 0 of multiplicity > 2",
            "factor": f"s^{po.k0}",
            "multiplicity": po.k0,
        }
    if po.k0 in (1, 2):
        dp = an.tf.den.right_shift(po.k0)
        lim = an.tf.num(fmpq(0)) / dp(fmpq(0))
        name = "lim s^2 G(s) >= 0" if po.k0 == 2 else "lim s G(s) >= 0"
        why = (
            "Mabrok et al. (2014) condition 4"
            if po.k0 == 2
            else "implied by H(w) >= 0 as w -> 0+ (H ~ 2 lim sG / w)"
        )
        checks.append(Check(name, lim >= 0, str(lim), None, f"exact limit {lim}; {why}"))
        if lim < 0 and "pole" not in wit:
            wit["pole"] = {"kind": "negative origin residue", "limit": fraction(lim), "multiplicity": po.k0}
    for res in _axis_residues(an):
        rr = res.root.refine(1e-12)
        w0 = rr.omega()
        ok = res.real and res.sign > 0
        val = (
            f"K0 = {res.approx.real:.10g}"
            if res.real
            else f"K0 = {res.approx.real:.6g} + {res.approx.imag:.6g}j (not real)"
        )
        checks.append(
            Check(
                f"residue at j{rr.omega_text(6)} real and >= 0",
                ok,
                val,
                None,
                "K0 = lim (s - j w0) j G(s); realness and sign decided exactly on an "
                f"isolating interval [{_brief_num(res.root.lo)}, {_brief_num(res.root.hi)}] "
                "of x0 = w0^2",
            )
        )
        if not ok and "pole" not in wit:
            wit["pole"] = {
                "kind": "imaginary-axis residue not real >= 0",
                "omega": w0,
                "K0": res.approx,
                "factor": _fmt(from_x_to_s2(res.root.poly), "s"),
            }
    if an.q_zero:
        checks.append(
            Check(
                "q identically zero (H(w) = 0 for w > 0)",
                True,
                "q = 0",
                None,
                "Im G(jw) = 0 wherever defined",
            )
        )
    else:
        facs = [f"({_brief(f)})^{m}: {c} root(s) in (0,inf)" for f, m, c in an.sqf]
        checks.append(
            Check(
                "odd-multiplicity factors of q have no root in (0,inf)",
                an.odd_roots == 0,
                facs or "qt constant",
                None,
                "square-free factorisation of qt with Sturm counts of each factor",
            )
        )
        qt0 = an.qt0
        checks.append(
            Check("q(0+) > 0", qt0 > 0, str(qt0), None, f"qt(0) = {_brief_num(qt0)} with q = x^{an.k} qt")
        )
        if prop == "lossless":
            checks.append(
                Check(
                    "q identically zero (H(w) = 0 for w > 0)",
                    False,
                    _brief(an.q),
                    None,
                    "Im G(jw) is not identically zero: not lossless",
                )
            )
    return checks, wit


# ==================================================================== entry point
def _inconclusive(
    prep: Prepared, checks: list[Check], reasons: list[str], witness: dict | None = None
) -> Certificate:
    return Certificate(
        prep.prop,
        "inconclusive",
        "exact",
        witness=witness or {},
        checks=tuple(checks),
        reasons=tuple(reasons),
        system=prep.info,
    )


def _hidden_check(tf: _TF, prop: str, realization: str) -> tuple[Check | None, dict | None]:
    """Judge the hidden modes exactly: the roots of the cancelled factor ``det(sI - A) / den``
    (state-space data) or ``gcd(num, den)`` (transfer-function data). ``realization="internal"``:
    SNI/SSNI need them in ``Re s < 0``, NI/lossless need none in ``Re s > 0``."""
    g = tf.cancelled
    k = g.degree()
    if k <= 0:
        return None, None
    txt = _brief(g, "s")
    if realization == "transfer":
        return Check(
            "hidden modes (not judged)",
            True,
            txt,
            None,
            f"{k} hidden mode(s), exact common factor {txt}; realization='transfer' judges "
            "the transfer function only",
        ), None
    po = _pole_structure(g)
    strict = prop in ("sni", "ssni")
    bad = po.rhp or (strict and (po.k0 > 0 or bool(po.axis)))
    need = "Re s < 0" if strict else "Re s <= 0"
    det = (
        f"{k} hidden mode(s) (roots of the exact common factor {txt}); realization internally "
        f"requires {need}: " + ("holds" if not bad else "violated")
    )
    check = Check("hidden modes stable", not bad, txt, None, det)
    if not bad:
        return check, None
    return check, {"hidden": True, **_poles_witness(po)}


def _exact_info(prep: Prepared, tf: _TF) -> dict:
    """``Certificate.system`` with the exact reduction's facts."""
    info = dict(prep.info)
    ex_hidden = []
    if tf.cancelled.degree() > 0:
        for z, m in tf.cancelled.complex_roots():
            ex_hidden += [complex(z)] * int(m)
    info.update(
        {
            "n_minimal": tf.den.degree(),
            "hidden_modes": ex_hidden,
            "hidden_factor": _fmt(tf.cancelled, "s"),
            "reduction": "exact (polynomial gcd)",
            "minreal_tol": None,
        }
    )
    return info


def certify_exact(system: LTISystem, prop: str, **options: Any) -> Certificate:
    """Certify NI / SNI / SSNI / lossless NI of a SISO model exactly (Sturm sequences).

    Parameters
    ----------
    system : model
        Anything :func:`nisynth.lti.as_system` accepts; must be SISO.
    prop : {"ni", "sni", "ssni", "lossless"}
    **options
        ``realization`` ("internal" or "transfer"), ``rtol``, ``minreal_tol`` (see
        :func:`nisynth.certify.common.prepare`) and ``max_denominator_bits``.

    Returns
    -------
    Certificate
        ``method = "exact"``. ``witness`` holds ``num``, ``den`` (after exact cancellation),
        ``q``, ``sturm_chain``, ``sign_variations`` and, on failure, ``violation``
        (``omega``, ``omega_exact``, ``im_G``, ``im_G_exact``) or ``pole``.

    Raises
    ------
    ArgumentError
        Not SISO, unknown option, or a bad option value.
    """
    opts = check_options("exact", options)
    sys0 = as_system(system)
    if not sys0.is_siso:
        raise ArgumentError(f"method='exact' needs a SISO system; got {sys0.m} inputs, {sys0.p} outputs")
    max_bits = opts.get("max_denominator_bits", DEFAULT_MAX_BITS)
    if max_bits is None:
        max_bits = DEFAULT_MAX_BITS
    if isinstance(max_bits, bool) or not isinstance(max_bits, (int, np.integer)) or max_bits < 1:
        raise ArgumentError(f"max_denominator_bits must be a positive integer, got {max_bits!r}")
    rtol = opts.get("rtol")
    prep = prepare(
        sys0,
        prop,
        realization=opts.get("realization", "internal"),
        minreal_tol=opts.get("minreal_tol"),
        rtol=rtol,
        judge_hidden=False,
    )
    prop = prep.prop
    if prep.failed is not None:
        return fail_certificate(prep, "exact")
    tf = _exact_tf(prep)
    prep = replace(prep, info=_exact_info(prep, tf))
    checks = list(prep.checks)
    bits = max(_bits(tf.num), _bits(tf.den), _bits(tf.cancelled))
    if bits > max_bits:
        return _inconclusive(
            prep,
            checks,
            [
                f"exact coefficients need {bits} bits > max_denominator_bits "
                f"= {max_bits}; raise the option to decide exactly"
            ],
        )
    hcheck, hwit = _hidden_check(tf, prop, prep.realization)
    if hcheck is not None:
        checks.append(hcheck)
    verdict, checks, witness, reasons = _certify_tf(tf, prep, prop, rtol, checks)
    if hwit is not None:
        witness["hidden_mode"] = hwit
        witness.setdefault("pole", hwit)
    exact_data = prep.original.rational_abcd is not None  # exact rationals: never second-guessed
    alt = None if exact_data else _rounding_alternative(tf, _float_system(tf, prep))
    if alt is not None:
        alt_tf, what = alt
        v2, _, _, r2 = _certify_tf(
            alt_tf, prep, prop, rtol, [c for c in checks if c is hcheck], original=False
        )
        same = v2 == verdict
        det = (
            f"{what}; with them set to zero the verdict is also '{v2}'"
            if same
            else f"{what}; the exact data give '{verdict}' but with them set to zero the verdict is "
            f"'{v2}' ({r2[0]}): the verdict depends on rounding; give exact rational data"
        )
        checks.append(
            Check(
                "verdict insensitive to rounding-level coefficients",
                True if same else None,
                _fmt(alt_tf.num, "s") + " / " + _fmt(alt_tf.den, "s"),
                ROUNDING_RTOL,
                det,
            )
        )
        witness["rounding_alternative"] = {
            "num": _fmt(alt_tf.num, "s"),
            "den": _fmt(alt_tf.den, "s"),
            "verdict": v2,
        }
        if not same:
            reasons = [
                f"inconclusive: exact verdict '{verdict}' for the binary64 data, '{v2}' once "
                "rounding-level coefficients are removed"
            ] + reasons
            verdict = "inconclusive"
    return Certificate(
        prop,
        verdict,
        "exact",
        witness=witness,
        checks=tuple(checks),
        reasons=tuple(reasons),
        system=prep.info,
    )


def _certify_tf(
    tf: _TF, prep: Prepared, prop: str, rtol: float | None, checks: list[Check], original: bool = True
) -> tuple[str, list[Check], dict, list[str]]:
    """Checks, witness, verdict and reasons for one exact transfer function (``original``: the
    transfer function of the data as given, whose witnesses are re-evaluated from those data)."""
    checks = list(checks)
    an = _analyse(tf)
    scale = _scale(an)
    witness: dict[str, Any] = {
        "num": _fmt(tf.num, "s"),
        "den": _fmt(tf.den, "s"),
        "num_coeffs": fractions_hi(tf.num),
        "den_coeffs": fractions_hi(tf.den),
        "coefficients": "exact" if tf.source == "exact" else "float converted exactly",
        "cancelled": {"factor": _fmt(tf.cancelled, "s"), "degree": tf.cancelled.degree()},
        "q": _fmt(an.q),
        "q_coeffs": fractions_hi(an.q),
        "k": an.k,
        "qt": _fmt(an.qt),
        "d": _fmt(an.d),
        "r": _fmt(an.r),
        "sturm_chain": [_fmt(p) for p in an.chain],
        "sturm_chain_rule": "p0 = qt, p1 = qt', p_{i+1} = positive multiple of -rem(p_{i-1}, p_i)",
        "sign_variations": (
            None if an.v0 is None else {"at_0": an.v0, "at_inf": an.vinf, "roots_in_(0,inf)": an.n_pos_roots}
        ),
        "squarefree_factors": [
            {"factor": _fmt(f), "multiplicity": m, "roots_in_(0,inf)": c} for f, m, c in an.sqf
        ],
        "routh_first_column": [str(c) for c in an.routh.column],
    }
    checks.append(
        Check(
            "exact transfer function",
            True,
            f"({witness['num']}) / ({witness['den']})",
            None,
            tf.note
            + (
                f"; cancelled common factor {witness['cancelled']['factor']}" if tf.cancelled.degree() else ""
            ),
        )
    )
    checks.append(
        Check(
            "proper (deg N <= deg D)",
            tf.num.degree() <= tf.den.degree(),
            f"deg N = {max(tf.num.degree(), 0)}, deg D = {tf.den.degree()}",
            None,
            "",
        )
    )
    if original:
        xc, xinfo = _cross_check(an, prep, scale, rtol)
        checks.append(xc)
        witness["float64_crosscheck"] = xinfo
    if prop in ("sni", "ssni"):
        pc, pw = _strict_checks(an, prop)
    else:
        pc, pw = _ni_checks(an, prop)
    checks += pc
    witness.update(pw)

    freq_fail = (prop in ("sni", "ssni") and (an.q_zero or an.n_pos_roots or an.qt0 <= 0)) or (
        prop in ("ni", "lossless") and not an.ni_frequency_ok
    )
    fsys = _float_system(tf, prep)
    if freq_fail:
        if an.q_zero:
            w = _regular_point(an, scale)
            viol = {"omega": _flt(w), "omega_exact": w, "im_G": 0.0, "im_G_exact": Fraction(0), "touch": True}
        elif an.ni_frequency_ok:
            viol = _touch_witness(an)
        else:
            viol = _find_violation(an, scale, fsys)
        if viol is not None:
            witness["violation"] = viol
            if original:
                checks.append(_recheck_violation(viol, fsys, rtol))
                rx = _recheck_exact(viol, prep, tf, True)
                if rx is not None:
                    checks.append(rx)
    elif prop == "lossless" and not an.q_zero:
        viol = _nonzero_im_witness(an, scale)
        witness["violation"] = viol
        if original:
            fim = float(_safe_freqresp(fsys, [viol["omega"]])[0].imag)
            agree = math.isfinite(fim) and fim != 0 and (fim > 0) == (viol["im_G_exact"] > 0)
            checks.append(
                Check(
                    "float64 re-evaluation: Im G(j w*) != 0",
                    True if agree else None,
                    fim,
                    None,
                    f"exact Im G(j {viol['omega_exact']}) = {_brief_num(to_fmpq(viol['im_G_exact']))}",
                )
            )
            rx = _recheck_exact(viol, prep, tf, False)
            if rx is not None:
                checks.append(rx)

    failed = [c for c in checks if c.passed is False]
    marginal = [c for c in checks if c.passed is None]
    name = prop.upper() if prop != "lossless" else "lossless NI"
    reasons: list[str] = []
    if failed:
        verdict = "fails"
        reasons.append(f"not {name}: {failed[0].name} fails ({_reason_value(failed[0])})")
        reasons += [f"also fails: {c.name}" for c in failed[1:]]
        if "violation" in witness and not witness["violation"].get("touch"):
            v = witness["violation"]
            rel = "> 0" if v["im_G_exact"] > 0 else "!= 0"
            val, at = _qstr(v["im_G_exact"]), _qstr(v["omega_exact"])
            if len(val) + len(at) > 80:
                val = f"{_num(v['im_G_exact'], 6)} (exact rational in the witness)"
                at = _num(v["omega_exact"], 10)
            reasons.append(f"Im G(j w*) = {val} {rel} exactly at w* = {at}")
        elif "violation" in witness:
            v = witness["violation"]
            at = v.get("omega_text") or _num(v["omega_exact"], 10)
            reasons.append(f"Im G(jw) = 0 exactly at w = {at}")
    elif marginal:
        verdict = "inconclusive"
        reasons.append(
            f"exact conditions hold but {marginal[0].name} could not be confirmed: {marginal[0].detail}"
        )
    else:
        verdict = "holds"
        reasons.append(f"G is {name}: every exact condition holds")
    reasons.append(tf.note)
    if tf.cancelled.degree():
        reasons.append(f"cancelled {tf.cancelled.degree()} common root(s): {witness['cancelled']['factor']}")
    return verdict, checks, witness, reasons


def _reason_value(c: Check) -> str:
    v = c.value
    if isinstance(v, (list, tuple)):
        v = "; ".join(map(str, v))
    return f"{v}" if v is not None else c.detail
