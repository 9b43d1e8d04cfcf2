"""Float and text renderings of exact rationals and rational polynomials.

The exact SISO certifier (:mod:`nisynth.certify.exact`) computes over Q (python-flint ``fmpq``
and ``fmpq_poly``, :class:`fractions.Fraction`); its checks, witnesses and messages need float
values and readable text of those numbers at any magnitude. The conversions go through 80-bit
:mod:`mpmath` numbers, so a rational beyond the float64 range becomes ``+-inf`` (never an
exception) and its decimal text stays finite. A polynomial is printed as an exact,
sympy-parsable string (``5*x^2 - 7*x + 12``) or, when that is long, as a float rendering
marked ``~`` (the exact polynomial is kept in the certificate's witness).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import mpmath
from flint import fmpq, fmpq_poly

__all__: list[str] = []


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


def to_float(c: Any) -> float:
    """Nearest float of a rational; ``+-inf`` beyond the float64 range, never an exception."""
    return float(_mpf(c))


def num_text(c: Any, digits: int = 10) -> str:
    """Decimal text of a rational of any magnitude (safe formatter for messages)."""
    return mpmath.nstr(_mpf(c), digits)


def sqrt_float(c: Any) -> float:
    """``sqrt`` of a nonnegative rational as a float (``inf`` beyond the float64 range)."""
    with mpmath.workprec(80):
        return float(mpmath.sqrt(_mpf(c)))


def sqrt_text(c: Any, digits: int = 10) -> str:
    """Decimal text of ``sqrt`` of a nonnegative rational of any magnitude."""
    with mpmath.workprec(80):
        return mpmath.nstr(mpmath.sqrt(_mpf(c)), digits)


def sign(v: Any) -> int:
    """The sign (-1, 0 or 1) of a number."""
    return (v > 0) - (v < 0)


def poly_text(p: fmpq_poly, var: str = "x") -> str:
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


def poly_brief(p: fmpq_poly, var: str = "x", limit: int = 160) -> str:
    """Exact string when short, else a float rendering marked ``~`` (the exact polynomial
    is kept in the witness)."""
    txt = poly_text(p, var)
    if len(txt) <= limit:
        return txt
    cs = p.coeffs()
    terms = [
        f"{'+' if c > 0 else ''}{num_text(c, 6)}*{var}^{i}"
        for i, c in reversed(list(enumerate(cs)))
        if c != 0
    ]
    return "~ " + " ".join(terms) + " (exact in the witness)"


def rational_text(c: Any, limit: int = 200) -> str:
    """Exact text of a rational when it is at most about ``limit`` digits, else ``~decimal``."""
    p, q = (int(c.p), int(c.q)) if isinstance(c, fmpq) else (Fraction(c).numerator, Fraction(c).denominator)
    if max(abs(p).bit_length(), q.bit_length()) > 3.33 * limit:
        return f"~{num_text(c, 10)}"
    return str(Fraction(p, q))


def rational_brief(c: fmpq, limit: int = 60) -> str:
    """Exact text of a rational when it has at most ``limit`` characters, else ``~decimal``."""
    txt = rational_text(c, limit)
    return txt if len(txt) <= limit else f"~{num_text(c, 10)}"


def coeff_bits(p: fmpq_poly) -> int:
    """Largest bit length of a numerator or denominator of the coefficients of ``p``."""
    return max([max(int(c.p).bit_length(), int(c.q).bit_length()) for c in p.coeffs()] + [0])
