"""nisynth — Negative Imaginary systems theory and NI-based formation control.

Public API (see README for a tour)::

    import nisynth as ni
    C = ni.tf([1, 1, 1], [2, 7, 17, 17, 5])
    cert = ni.certify(C, "sni")
"""

from .certify import Certificate, Check, certify
from .errors import (
    ArgumentError,
    AssumptionError,
    DiscreteTimeError,
    ImproperError,
    ModelError,
    NetworkError,
    NisynthError,
    NonFiniteError,
    NotSquareError,
    ProblemError,
    ShapeError,
    SolverError,
)
from .lti import LTISystem, as_system, freqresp, minreal, ss, tf

__version__ = "0.1.0"

__all__ = [
    "certify", "Certificate", "Check",
    "LTISystem", "as_system", "tf", "ss", "freqresp", "minreal",
    "NisynthError", "ModelError", "NonFiniteError", "ShapeError", "NotSquareError",
    "ImproperError", "DiscreteTimeError", "NetworkError", "AssumptionError", "ProblemError",
    "SolverError", "ArgumentError",
]
