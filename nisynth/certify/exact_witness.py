"""Frequency witnesses of the exact SISO certifier: rational frequencies a user can re-evaluate.

Used by the exact SISO certifier (:mod:`nisynth.certify.exact`); pole witnesses are built in
:mod:`nisynth.certify.exact_poles`. A frequency witness is a rational frequency ``w*`` with
the exact value of ``Im G(jw*)`` (a :class:`fractions.Fraction`):

* a violation ``Im G(jw*) > 0`` (:func:`find_violation`): on each interval of ``x = w^2``
  where ``q < 0`` (bounded by the isolated roots of the odd-multiplicity factors of ``qt``)
  the float64 objective ``Im G(jw)`` of the realization is maximised, the maximiser is
  rationalised and the value recomputed exactly; when float64 cannot resolve the interval,
  exact sampling at rational frequencies inside it finds one;
* for an SNI failure that only touches zero, the exact root ``x0`` of ``qt`` as a
  polynomial with a rational isolating interval, where ``Im G(jw0) = 0``
  (:func:`touch_witness`);
* a rational frequency with ``Im G(jw*) != 0`` against losslessness
  (:func:`nonzero_im_witness`), or, when ``Im G`` vanishes identically (not strictly NI), a
  rational frequency away from the imaginary-axis poles (:func:`regular_point`).

Probe frequencies are rationals around the characteristic frequency of the model
(:func:`frequency_scale`, the geometric mean of the nonzero pole and zero magnitudes), kept
at least 5% away from the imaginary-axis pole frequencies (:func:`probe_points`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from fractions import Fraction
from typing import Any

import numpy as np
from flint import fmpq

from ..lti import LTISystem, freqresp
from ..poly import fraction, to_fmpq
from .exact_frequency import FrequencyAnalysis
from .exact_numbers import poly_text, sign, sqrt_float, to_float
from .exact_poles import IsolatedRoot, isolate_positive_roots
from .exact_rounding import float_roots

__all__: list[str] = []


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


def frequency_scale(an: FrequencyAnalysis) -> float:
    """Characteristic frequency: geometric mean of the nonzero pole and zero magnitudes."""
    mags = []
    for p in (an.tf.den, an.tf.num):
        if p.degree() > 0:
            c = [to_float(v) for v in p.coeffs()]
            if all(math.isfinite(v) for v in c):
                rts = float_roots(c[::-1])
                mags += [abs(z) for z in rts if np.isfinite(z) and abs(z) > 0]
    if not mags:
        return 1.0
    s = float(np.exp(np.mean(np.log(mags))))
    return s if math.isfinite(s) and s > 0 else 1.0


def find_violation(an: FrequencyAnalysis, scale: float, sys: LTISystem) -> dict:
    """Rational ``w*`` with ``Im G(jw*) > 0`` near the largest violation: the float64
    objective ``Im G(jw)`` (freqresp of the realization) is maximised on each interval where
    ``q < 0``, the maximiser rationalised, and the value re-computed exactly."""
    from scipy.optimize import minimize_scalar

    roots: list[IsolatedRoot] = []
    for (f, m, c), ch in zip(an.sqf, an.extra["chains"]):
        if m % 2 == 1 and c:
            roots += [r.refine(1e-10) for r in isolate_positive_roots(f, m, ch)]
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

    sgn = sign(an.qt0)
    bounds = [fmpq(0)] + [b for r in roots for b in (r.lo, r.hi)] + [None]
    cands = []
    for i in range(len(roots) + 1):
        lo, hi = bounds[2 * i], bounds[2 * i + 1]
        if sgn < 0:
            wl = sqrt_float(lo)
            if not math.isfinite(wl):  # the violating interval lies beyond float64 frequencies
                cands.append((0.0, None, lo, hi))
                sgn = -sgn
                continue
            wh = sqrt_float(hi) if hi is not None else max(1e3 * scale, 1e2 * wl, 1.0)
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
    return {
        "omega": to_float(w),
        "omega_exact": w,
        "im_G": to_float(v),
        "im_G_exact": v,
        "H": -2 * to_float(v),
    }


def touch_witness(an: FrequencyAnalysis) -> dict | None:
    """The smallest root of ``qt`` in ``(0, inf)`` that is not a pole frequency (all such roots
    have even multiplicity here): ``Im G(jw0) = 0`` exactly there. ``None`` when every such root
    is a pole frequency (an imaginary-axis pole is then the witness)."""
    best: IsolatedRoot | None = None
    for f, m, c in an.sqf:
        if not c:
            continue
        _, irr = f.factor()
        for g, _mm in irr:
            if g.gcd(an.d).degree() > 0:  # g divides d: its roots are pole frequencies
                continue
            for r in isolate_positive_roots(g, m):
                if best is None or r.hi <= best.lo:
                    best = r
    if best is None:
        return None
    r = best.refine(1e-15)
    out = {
        "touch": True,
        "x_poly": poly_text(r.poly, "x"),
        "x_interval": r.interval(),
        "multiplicity": r.mult,
        "omega_interval": [sqrt_float(r.lo), sqrt_float(r.hi)],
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


def probe_points(scale: float, pole_w: list[float]) -> Iterator[Fraction]:
    """Rational probe frequencies around ``scale``, at least 5% away from the pole frequencies
    listed (the probes go on, further apart, when the first ones are excluded)."""
    sc = Fraction(scale).limit_denominator(1000) if 0 < scale < 1e300 else Fraction(1)
    sc = sc or Fraction(1)
    pole_w = [p for p in pole_w if math.isfinite(p)]  # beyond float64: far from every probe
    k = 0
    while True:
        for p in _PROBES:
            w = p * sc * Fraction(101, 100) ** k
            wf = to_float(w)
            if all(abs(wf - pw) > 0.05 * pw for pw in pole_w):
                yield w
        k += 1


def regular_point(an: FrequencyAnalysis, scale: float) -> Fraction:
    """A rational frequency at least 5% away from every imaginary-axis pole frequency."""
    for w in probe_points(scale, [r.omega() for r in an.poles.axis]):
        if an.im_g(w) is not None:
            return w
    raise AssertionError("no regular probe frequency")  # pragma: no cover


def nonzero_im_witness(an: FrequencyAnalysis, scale: float) -> dict:
    """A rational frequency where ``Im G(jw) != 0`` (refutes losslessness; ``q`` has finitely
    many roots, so the probes find one)."""
    for w in probe_points(scale, []):
        v = an.im_g(w)
        if v is not None and v != 0:
            return _violation(w, v)
    raise AssertionError("q is not zero but vanishes at every probe")  # pragma: no cover
