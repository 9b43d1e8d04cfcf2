"""Exact and symbolic checks of the reference paper's claims (Lemmas 1-4, Theorems 2-3, Remark 1).

``prove(claim, **data)`` returns a :class:`Proof`: a sequence of :class:`Step` objects, each
checked by exact simplification, exact rational arithmetic, rigorous interval arithmetic at a
stated precision, a Sturm sequence or an exact LDL^T factorisation, with an overall verdict
and, for a refuted claim, a counterexample. ``prove_problem(problem)`` runs the paper's chain
on a loaded problem. See :data:`CLAIMS` for the claims and their data.
"""

from .algebraic import AlgebraicReal
from .chain import prove_problem
from .contour import kstar_of
from .proof import METHODS, Proof, Step
from .registry import CLAIMS, prove

__all__ = ["prove", "Proof", "Step", "CLAIMS", "METHODS", "prove_problem", "AlgebraicReal", "kstar_of"]
