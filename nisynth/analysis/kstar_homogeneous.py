"""The homogeneous k* of the networked loop: exact, from the scalar stable gain set and a
certified ``lambda_max(L_M)`` bracket.

Setting (docs/theory.md §7.2, paper eqs. (7)-(8)): with every agent ``G(s)`` (default ``1/s``), a
SISO controller ``C(s)`` and ``L_M = V diag(lambda_i) V^T``, the loop ``L_M ⊗ k C(s) G(s)``
decouples into the scalar loops ``lambda_i k C(s) G(s)``, whose mode characteristic polynomials
are ``d(s) + k lambda_i n(s)`` (``C G = n/d``). With ``S = {g > 0 : d + g n Hurwitz}``, computed
exactly by :func:`nisynth.analysis.stable_gain_set.scalar_stable_set`, the networked loop is
stable iff ``k lambda_i in S`` for every i; so ``k* = GM / lambda_max(L_M)`` where ``GM`` ends
the stable interval of ``S`` starting at 0, and the stable ``k`` set is the intersection over
the distinct eigenvalues of ``S / lambda_i``.

The ``k*`` bracket combines the Arb enclosure of ``GM`` with the ``lambda_max`` bracket of
:func:`nisynth.analysis.lm_view.as_lm`. Which certificate bounds ``lambda_max`` from above is
named in ``KStar.method`` and ``details["lambda_method"]``: a deterministic Cholesky / LDL^T
proof for small and mid-sized networks, and for large ones the Lanczos bracket of
:func:`nisynth.network.lanczos_lambda_max`, whose upper end rests on a randomized gap guard
(``"rayleigh+lanczos-gap"``, or the looser ``"rayleigh+lanczos-kw"`` when the top eigenvalues
cluster; probability ``>= 1 - delta`` over its random start, ``details["lambda_detail"]``) or,
for clustered spectra, on the deterministic Gershgorin bound; its lower end, hence the upper
end of the k* bracket, is always proven (a Rayleigh quotient).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..lti import LTISystem
from .kstar_result import KStar
from .lm_view import LMView
from .stable_gain_set import ScalarStableSet, loop_polynomials, scalar_stable_set

__all__ = ["kstar_homogeneous"]


def _k_intervals(S: ScalarStableSet, lams: np.ndarray) -> tuple[tuple[float, float], ...]:
    """``{k > 0 : k lambda_i in S for all i}`` as a union of open intervals."""
    cur = [(0.0, math.inf)]
    for lam in np.unique(np.round(lams, 14)):
        if lam <= 0:
            continue
        mine = [(a / lam, b / lam) for a, b in S.intervals]
        nxt = []
        for a, b in cur:
            for c, e in mine:
                lo, hi = max(a, c), min(b, e)
                if hi > lo:
                    nxt.append((lo, hi))
        cur = nxt
        if not cur:
            break
    return tuple(cur)


def kstar_homogeneous(Cs: LTISystem, view: LMView, agent: Any) -> KStar:
    """Exact ``k*`` of the homogeneous SISO loop (module docstring; the path of
    :func:`nisynth.analysis.kstar.kstar` without per-agent models or gains).

    Parameters
    ----------
    Cs : LTISystem
        SISO controller.
    view : LMView
        The network (:func:`nisynth.analysis.lm_view.as_lm`).
    agent : model or None
        The common agent model (``None``: ``1/s``).

    Returns
    -------
    KStar
    """
    num, den, exact = loop_polynomials(Cs, agent)
    S = scalar_stable_set(num, den, exact=exact)
    lam, lam_lo, lam_hi, lam_method = view.lam
    warnings = []
    if not exact:
        warnings.append(
            "coefficients were binary64 values (taken exactly as rationals); the result "
            "is exact for those values"
        )
    if S.fixed_modes:
        warnings.append(S.fixed_modes)
    if S.gm == 0.0:
        warnings.append("the loop is unstable for small gains: k* = 0 (no stable interval starts at 0)")
    value = S.gm / lam if S.gm not in (0.0, math.inf) else S.gm
    if math.isfinite(value) and value > 0:
        bracket = (
            math.nextafter(S.gm_bracket[0] / lam_hi, 0.0),
            math.nextafter(S.gm_bracket[1] / lam_lo, math.inf),
        )
    else:
        bracket = (value, value)
    ev = None
    if not S.intervals:
        intervals: tuple[tuple[float, float], ...] = ()
    elif len(S.intervals) == 1 and S.intervals[0][0] == 0.0:
        intervals = ((0.0, S.intervals[0][1] / lam),)
    elif (ev := view.eigenvalues()) is not None:
        intervals = _k_intervals(S, ev)
    else:
        intervals = ((0.0, value),) if value > 0 else ()
        warnings.append(
            "the scalar stable set has several intervals but the network is too large "
            "for all eigenvalues; only the first k interval is reported"
        )
    agent_txt = "1/s" if agent is None else "given agent"
    details = {
        "lambda_max": lam,
        "lambda_bracket": [lam_lo, lam_hi],
        "lambda_method": lam_method,
        "lambda_detail": view.lam_detail,
        "scalar_intervals": [list(t) for t in S.intervals],
        "critical_gains": [list(t) for t in S.critical],
        "gm_bracket": list(S.gm_bracket),
        "agent": agent_txt,
        "loop_num": [str(c) for c in num],
        "loop_den": [str(c) for c in den],
    }
    return KStar(
        float(value),
        float(S.omega),
        float(lam),
        f"homogeneous-exact (Arb root isolation + exact Routh) / lambda_max bracket: {lam_method}"
        + (
            " (its upper end rests on a randomized gap guard: see details['lambda_detail'])"
            if "lanczos-gap" in lam_method or "lanczos-kw" in lam_method
            else ""
        ),
        (float(bracket[0]), float(bracket[1])),
        intervals,
        tuple(warnings),
        float(S.gm),
        details,
    )
