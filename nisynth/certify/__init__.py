"""NI / SNI / SSNI / lossless certification with re-verified witnesses.

Methods
-------
``"exact"``
    SISO, rational arithmetic: Sturm sequences on the imaginary-part polynomial, exact
    Hurwitz test, imaginary-axis pole and residue conditions (``nisynth.certify.exact``).
``"lmi"``
    The NI lemma (Xiong, Petersen, Lanzon 2010), the generalized free-body lemma
    (Mabrok, Kallapur, Petersen, Lanzon 2014) and the SNI rank condition, solved with
    cvxpy + Clarabel after facial reduction, the witness re-verified in float64 (``nisynth.certify.lmi``).
``"spectral"``
    Grid-free: every frequency where ``lambda_min(j[G(jw) - G(jw)^*])`` can change sign,
    from the imaginary-axis zeros of a Rosenbrock pencil (``nisynth.certify.spectral``).
``"auto"``
    ``"exact"`` for SISO models, otherwise ``"lmi"`` and ``"spectral"`` combined; when they
    disagree the verdict is ``"inconclusive"`` with both reasons.
"""

from __future__ import annotations

from typing import Any

from ..errors import ArgumentError
from .certificate import Certificate, Check
from .common import PROPERTIES, check_property
from .dispatch import AUTO_EXACT_MAX_ORDER, METHODS, certify_system  # noqa: F401 (AUTO_EXACT_MAX_ORDER: kept here)

__all__ = ["certify", "Certificate", "Check", "PROPERTIES", "METHODS"]


def certify(system: Any, property: str = "sni", method: str = "auto", **options: Any) -> Certificate:
    """Certify a negative-imaginary property of a square LTI system.

    Parameters
    ----------
    system : model
        Anything :func:`nisynth.lti.as_system` accepts, or a networked system from
        :func:`nisynth.networked` (certified through Lemma 1 of the reference paper).
    property : {"ni", "sni", "ssni", "lossless"}
        Negative imaginary (Mabrok et al. 2014 definition, free-body poles allowed),
        strictly NI (Lanzon and Petersen 2008), strongly strictly NI, lossless NI.
    method : {"auto", "exact", "lmi", "spectral"}
    **options
        ``realization`` ("internal" judges hidden modes, "transfer" only the transfer
        function), ``rtol`` (relative re-check tolerance), ``minreal_tol``, and method
        specific options documented in each method module.

    Returns
    -------
    Certificate
        ``.verdict`` in {"holds", "fails", "inconclusive"} with witness and checks.
    """
    prop = check_property(property)
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {METHODS}, got {method!r}")
    from ..network import NetworkedSystem

    if isinstance(system, NetworkedSystem):  # L_M (x) G: Lemma 1, or its dense realization
        from .networked import certify_networked

        return certify_networked(system, prop, method=method, **options)
    return certify_system(system, prop, method=method, **options)
