"""The claim registry behind :func:`nisynth.proofs.prove`."""

from __future__ import annotations

import inspect
from typing import Any

from ..errors import ArgumentError
from .contour import prove_lemma3, prove_theorem2
from .dic import prove_lemma4
from .findings import prove_findings
from .kronecker import prove_kronecker
from .lemmas import prove_lemma1, prove_lemma2, prove_remark1, prove_sni
from .proof import Proof

__all__ = ["CLAIMS", "prove"]


def _finding(letter: str):
    def run(
        C: Any = None, L_M: Any = None, *, k: Any = 1, K: Any = None, agent: Any = None, tau: Any = None
    ) -> Proof:
        return prove_findings(C, L_M, which=(letter,), k=k, K=K, agent=agent, tau=tau)

    run.__name__ = f"prove_finding_{letter}"
    return run


#: claim name -> (function, one-line description, data keywords)
CLAIMS: dict[str, tuple[Any, str]] = {
    "kronecker-eigenvalues": (
        prove_kronecker,
        "lambda(A ⊗ B) = {lambda_i(A) lambda_j(B)}; exact per-mode "
        "decoupling of L_M ⊗ G (data: A, B, L_M — all optional)",
    ),
    "sni": (prove_sni, "G(s) is SNI, by the exact Sturm certificate (data: G)"),
    "lemma1": (prove_lemma1, "L_M ⊗ G SNI <=> G SNI under Assumption 1 (data: G, L_M)"),
    "lemma2": (prove_lemma2, "eigenvalue loci of L_M ⊗ G(jw) strictly below the real axis (data: G, L_M)"),
    "lemma3": (prove_lemma3, "D-contour argument and the exact k* = GM(C/s)/lambda_max(L_M) (data: C, L_M)"),
    "theorem2": (
        prove_theorem2,
        "Lemma 3 plus error dynamics (8), steady state (9b) and the ramp lag (data: C, L_M, k, error)",
    ),
    "remark1": (
        prove_remark1,
        "C(0) = C Y C^T + D symmetric, positive definite when SNI "
        "(data: C and/or realization=(A, B, C, D), Y)",
    ),
    "lemma4": (
        prove_lemma4,
        "decentralised gains K = diag(k_i): spectrum of K L_M, zero gains, 0 < k_i < k* (data: L_M, K, C)",
    ),
    "findings": (
        prove_findings,
        "consistency findings (a)-(e) on the reference paper (data: C, L_M, which, k, K, agent, tau)",
    ),
}
for _l in "abcde":
    CLAIMS[f"finding-{_l}"] = (_finding(_l), f"finding ({_l}) only")

_ALIASES = {
    "controller": "C",
    "network": "L_M",
    "LM": "L_M",
    "L": "L_M",
    "gains": "K",
    "realization": "realization_",
}
_G_CLAIMS = ("sni", "lemma1", "lemma2")


def prove(claim: str, **data: Any) -> Proof:
    """Check one claim of the reference paper on concrete data.

    Parameters
    ----------
    claim : str
        One of :data:`nisynth.proofs.CLAIMS` (``"kronecker-eigenvalues"``, ``"sni"``, ``"lemma1"``,
        ``"lemma2"``, ``"lemma3"``, ``"theorem2"``, ``"remark1"``, ``"lemma4"``, ``"findings"``,
        ``"finding-a"`` ...).
    **data
        Rational matrices (lists of ints / Fractions / sympy Rationals; floats are converted
        exactly and flagged), transfer functions as ``(num, den)`` coefficient lists, sympy
        expressions in ``s`` or nisynth / python-control models, and a Network or a matrix for
        ``L_M``. Aliases: ``controller`` -> ``C``, ``network``/``LM`` -> ``L_M``, ``gains`` -> ``K``;
        for ``sni``/``lemma1``/``lemma2`` the system may be passed as ``C`` or ``G``.

    Returns
    -------
    Proof
    """
    key = str(claim).lower().strip()
    if key not in CLAIMS:
        raise ArgumentError(f"unknown claim {claim!r}; choose from {sorted(CLAIMS)}")
    fn = CLAIMS[key][0]
    kw = {_ALIASES.get(k, k): v for k, v in data.items()}
    if key in _G_CLAIMS and "C" in kw and "G" not in kw:
        kw["G"] = kw.pop("C")
    if key not in _G_CLAIMS and "G" in kw and "C" not in kw:
        kw["C"] = kw.pop("G")
    params = inspect.signature(fn).parameters
    bad = sorted(set(kw) - set(params))
    if bad:
        accepted = [p.rstrip("_") for p in params]
        raise ArgumentError(f"claim {key!r}: unknown data {bad}; accepted: {accepted}")
    missing = [
        n
        for n, p in params.items()
        if p.default is inspect.Parameter.empty
        and n not in kw
        and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]
    if missing:
        raise ArgumentError(f"claim {key!r} needs data {missing}")
    return fn(**kw)
