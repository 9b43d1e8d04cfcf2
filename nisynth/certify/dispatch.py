"""The certifier of one LTI model: the method dispatch of :func:`nisynth.certify` below the package.

:func:`nisynth.certify` sends a networked system to :mod:`nisynth.certify.networked` and every
other model here; :mod:`nisynth.certify.networked` certifies the agent model (or the dense
realization) here too, so the dispatch has no import cycle through the package ``__init__``.
"""

from __future__ import annotations

from typing import Any

from ..errors import ArgumentError
from ..lti import as_system
from .certificate import Certificate, combine_verdicts

__all__ = ["certify_system", "METHODS", "AUTO_EXACT_MAX_ORDER"]

METHODS = ("auto", "exact", "lmi", "spectral")

#: SISO models up to this order go to the exact method under ``method="auto"``
AUTO_EXACT_MAX_ORDER = 20


def certify_system(system: Any, prop: str, method: str = "auto", **options: Any) -> Certificate:
    """Certify property ``prop`` (already checked) of one square LTI model with ``method``.

    Parameters
    ----------
    system : model
        Anything :func:`nisynth.lti.as_system` accepts (square).
    prop : {"ni", "sni", "ssni", "lossless"}
    method : {"auto", "exact", "lmi", "spectral"}
    **options
        Passed to the method (see :func:`nisynth.certify`).

    Returns
    -------
    Certificate
        With the model certified attached (``.model``).
    """
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {METHODS}, got {method!r}")
    sys = as_system(system, square=True)
    if method == "exact":
        from .exact import certify_exact

        cert = certify_exact(sys, prop, **options)
    elif method == "lmi":
        from .lmi import certify_lmi

        cert = certify_lmi(sys, prop, **options)
    elif method == "spectral":
        from .spectral import certify_spectral

        cert = certify_spectral(sys, prop, **options)
    else:
        cert = _auto(sys, prop, **options)
    object.__setattr__(cert, "model", sys)  # the model certified, for Certificate.plot()
    return cert


def _auto(sys, prop: str, **options: Any) -> Certificate:
    if sys.is_siso and sys.n <= AUTO_EXACT_MAX_ORDER:
        from .exact import certify_exact

        cert = certify_exact(sys, prop, **options)
        return Certificate(
            prop,
            cert.verdict,
            "auto",
            witness=cert.witness,
            checks=cert.checks,
            reasons=("SISO model: exact rational method used",) + cert.reasons,
            solver=cert.solver,
            parts=(),
            system=cert.system,
        )
    from .lmi import certify_lmi
    from .spectral import certify_spectral

    parts: tuple[Certificate, ...] = (
        certify_lmi(sys, prop, **options),
        certify_spectral(sys, prop, **options),
    )
    verdict, why = combine_verdicts([p.verdict for p in parts])
    if verdict == "inconclusive" and sys.is_siso and "holds" not in {p.verdict for p in parts}:
        # both numerical methods undecided (e.g. poles within their rounding of the axis): a SISO
        # model of any order is decided exactly from its coefficients, at a higher cost
        from .exact import certify_exact

        ex = certify_exact(sys, prop, **options)
        parts = parts + (ex,)
        if ex.verdict != "inconclusive":
            verdict, why = ex.verdict, "the numerical methods could not decide; the exact rational method did"
            reasons = [why] + [
                f"{p.method}: {p.verdict} — {p.reasons[0] if p.reasons else ''}" for p in parts
            ]
            return Certificate(
                prop,
                verdict,
                "auto",
                witness=ex.witness,
                checks=ex.checks,
                reasons=tuple(reasons),
                solver=ex.solver,
                parts=parts,
                system=ex.system,
            )
    reasons = [why] + [f"{p.method}: {p.verdict} — {p.reasons[0] if p.reasons else ''}" for p in parts]
    return Certificate(
        prop,
        verdict,
        "auto",
        witness={},
        checks=(),
        reasons=tuple(reasons),
        parts=parts,
        system=parts[0].system,
    )
