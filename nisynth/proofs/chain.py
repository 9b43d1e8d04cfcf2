"""Run the reference paper's chain of claims on a loaded problem."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from .contour import loop_facts
from .inputs import as_lm, as_rational_tf
from .proof import Proof
from .registry import prove

__all__ = ["prove_problem"]


def prove_problem(problem: Any) -> list[Proof]:
    """All claims that apply to ``problem`` (``.controller``, ``.network``; optional ``.analysis.k``).

    Order: ``sni``, ``remark1``; with a network also ``kronecker-eigenvalues`` (decoupling of
    ``L_M``), ``lemma1``, ``lemma2``, ``lemma3``, ``theorem2``, ``lemma4`` (homogeneous gains
    ``k_i = k``, with ``k`` the problem's operating gain or ``k*/2``) and ``findings`` (a)-(e);
    without one only ``findings`` (c).

    Parameters
    ----------
    problem : Problem or object
        A loaded problem (:func:`nisynth.load_problem`), or any object with a ``controller``
        and optional ``network`` and ``analysis`` (whose ``k`` or ``k_fraction`` sets the
        operating gain) attributes.

    Returns
    -------
    list of Proof
        One proof per claim, in the order above.
    """
    C = problem.controller
    net = getattr(problem, "network", None)
    tf = as_rational_tf(C, "C")
    out = [prove("sni", G=tf), prove("remark1", C=tf)]
    if net is None:
        out.append(prove("findings", which=("c",)))
        return out
    L, _ = as_lm(net)
    out.append(prove("kronecker-eigenvalues", L_M=L))
    out += [prove("lemma1", G=tf, L_M=L), prove("lemma2", G=tf, L_M=L), prove("lemma3", C=tf, L_M=L)]
    k = _operating_gain(problem, tf, L)
    out.append(prove("theorem2", C=tf, L_M=L, k=k))
    if (L - L.T).is_zero_matrix:
        out.append(prove("lemma4", L_M=L, K=[k] * L.rows, C=tf))
        out.append(prove("findings", C=tf, L_M=L, k=k))
    return out


def _operating_gain(problem: Any, tf, L) -> Fraction:
    an = getattr(problem, "analysis", None)
    k = getattr(an, "k", None) if an is not None else None
    if k is not None and k > 0:
        return Fraction(k)
    frac = getattr(an, "k_fraction", None) if an is not None else None
    if (L - L.T).is_zero_matrix:
        ks = loop_facts(tf, L).kstar
        if ks is not None:
            f = Fraction(frac).limit_denominator(10**6) if frac else Fraction(1, 2)
            return (Fraction(float(ks)).limit_denominator(10**6) * f).limit_denominator(10**6)
    return Fraction(1)
