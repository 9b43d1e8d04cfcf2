"""Claim ``"lemma4"``: decentralised integral gains ``K = diag(k_i)`` (paper Lemma 4, Remark 4;
docs/theory.md §7.5).

For homogeneous SISO C the loop ``K L_M ⊗ C(s)/s`` has closed-loop polynomial
``det(s D_C I + N_C K L_M)``. Checked exactly:

* ``det(x I - K L_M) = det(x I - T L_M T)`` with ``K = T^2``, identically in symbolic ``t_i``
  (Sylvester's determinant identity), so ``eig(K L_M) = eig(K^{1/2} L_M K^{1/2})``: real (Sturm),
  ``>= 0``, ``<= max_i k_i lambda_max(L_M)`` (exact comparison of algebraic numbers);
* a zero gain ``k_i = 0`` gives ``K L_M x = 0`` for ``x = L_M^{-1} e_i`` and a closed-loop root at
  ``s = 0`` (bounded, not asymptotically stable — the paper's ``k_i ∈ [0, k*]`` is too wide);
* ``0 < k_i < k*`` suffices: every ``mu_j = lambda_j(K L_M) ∈ (0, GM)``; the closed loop is decided
  exactly by the Routh array of ``det(s D_C I + N_C K L_M)``.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import sympy as sp

from ..poly import fraction
from .algebraic import compare, compare_q, from_rational, real_roots, rhp_count, root_balls
from .common import fmt_alg
from .contour import loop_facts
from .inputs import S, as_lm, as_rational_matrix, as_rational_tf, mat_str, to_q
from .matrices import charpoly, pd_step, symmetric_step
from .proof import Proof, Step, make_proof

__all__ = ["prove_lemma4", "gains_matrix"]


def gains_matrix(K: Any, M: int) -> tuple[list[sp.Rational], bool]:
    """Per-agent gains from a list or a diagonal matrix."""
    try:
        import numpy as np

        arr = np.asarray(K, dtype=object)
    except (TypeError, ValueError) as exc:  # pragma: no cover
        from ..errors import ShapeError

        raise ShapeError(f"K: not a list of gains ({exc})") from exc
    if arr.ndim == 2:
        Km, fl = as_rational_matrix(K, "K")
        if not (Km - sp.diag(*[Km[i, i] for i in range(Km.rows)])).is_zero_matrix:
            from ..errors import ShapeError

            raise ShapeError("K must be diagonal (decentralised gains K = diag(k_i))")
        ks = [Km[i, i] for i in range(Km.rows)]
    else:
        ks, fl = [], False
        for i, c in enumerate(arr.ravel().tolist()):
            q, f = to_q(c, f"K[{i}]")
            ks.append(q)
            fl |= f
    if len(ks) != M:
        from ..errors import ShapeError

        raise ShapeError(f"K has {len(ks)} gains but L_M is {M} x {M}")
    return ks, fl


def prove_lemma4(L_M: Any, K: Any, C: Any = None) -> Proof:
    """Claim ``"lemma4"`` (see module docstring)."""
    L, fl = as_lm(L_M)
    M = L.rows
    ks, fk = gains_matrix(K, M)
    data: dict = {
        "L_M": mat_str(L),
        "K": [str(k) for k in ks],
        "float_inputs": (["L_M"] if fl else []) + (["K"] if fk else []),
    }
    tf = None
    if C is not None:
        tf = as_rational_tf(C, "C")
        data["C"] = tf.to_dict()
        if tf.flagged:
            data["float_inputs"].append("C")
    steps = [symmetric_step(L), pd_step(L)]
    neg = [i for i, k in enumerate(ks) if k < 0]
    steps.append(
        Step(
            "k_i >= 0 for every agent",
            f"K = diag({', '.join(map(str, ks))})",
            "exact rational arithmetic",
            "fails" if neg else "holds",
            f"negative gain(s) at agent(s) {neg}" if neg else "",
        )
    )
    if not steps[0].holds or neg:
        return make_proof("lemma4", _STMT4, steps, data, _NOTES4)
    Kd = sp.diag(*ks)
    x = sp.Symbol("x")
    ts = sp.symbols(f"t1:{M + 1}")
    T = sp.diag(*ts)
    lhs = (x * sp.eye(M) - T**2 * L).det(method="berkowitz")
    rhs = (x * sp.eye(M) - T * L * T).det(method="berkowitz")
    ok = sp.expand(lhs - rhs) == 0
    steps.append(
        Step(
            "det(xI - K L_M) = det(xI - K^{1/2} L_M K^{1/2}) (K = T^2, identically in t_1..t_M)",
            "det(xI - T^2 L_M) - det(xI - T L_M T) = 0",
            "exact simplification",
            "holds" if ok else "fails",
            "Sylvester's determinant identity det(xI - AB) = det(xI - BA) "
            "with A = T, B = T L_M; K^{1/2} L_M K^{1/2} is symmetric",
            latex=r"\det(xI - K\mathcal{L}_M) = \det(xI - K^{1/2}\mathcal{L}_M K^{1/2})",
            obj=sp.Eq(lhs, rhs),
        )
    )
    KL = Kd * L
    p = charpoly(KL, x)
    roots = real_roots(p)
    n_real = sum(m for _, m in roots)
    nonneg = all(compare_q(a, Fraction(0)) >= 0 for a, _ in roots)
    steps.append(
        Step(
            "eig(K L_M) is real and >= 0 (it is the spectrum of the PSD matrix K^{1/2} L_M K^{1/2})",
            f"det(xI - K L_M) = {p.as_expr()}: {n_real} of {M} roots real (with multiplicity)",
            "Sturm sequence",
            "holds" if n_real == M and nonneg else "fails",
            "eigenvalues: " + ", ".join(fmt_alg(a) + (f" (x{m})" if m > 1 else "") for a, m in roots),
            evidence={
                "charpoly": str(p.as_expr()),
                "eigenvalues": [{**a.to_dict("x"), "multiplicity": m} for a, m in roots],
            },
        )
    )
    lam_roots = real_roots(charpoly(L))
    lam_max = lam_roots[-1][0]
    kmax = max(ks)
    mu_max = roots[-1][0] if roots else from_rational(0)
    bound_poly = (
        sp.Poly(
            sp.expand(
                lam_max.poly.as_expr().subs(lam_max.poly.gen, x / kmax) * kmax ** lam_max.poly.degree()
            ),
            x,
        )
        if kmax > 0
        else None
    )
    if bound_poly is not None:
        from .algebraic import AlgebraicReal, primitive_zz

        bp = primitive_zz(bound_poly)
        bound = AlgebraicReal(bp, fraction(kmax) * lam_max.lo, fraction(kmax) * lam_max.hi)
        cmp = compare(mu_max, bound)
    else:
        bound, cmp = from_rational(0), compare(mu_max, from_rational(0))
    steps.append(
        Step(
            "mu_max = lambda_max(K L_M) <= max_i k_i · lambda_max(L_M)",
            f"mu_max = {fmt_alg(mu_max)}; max_i k_i lambda_max = {fmt_alg(bound)}",
            "exact rational arithmetic",
            "holds" if cmp <= 0 else "fails",
            "K^{1/2} L_M K^{1/2} <= lambda_max(L_M) K <= lambda_max(L_M) max_i k_i I"
            + (" (equality: homogeneous gains)" if cmp == 0 else ""),
        )
    )
    zeros = [i for i, k in enumerate(ks) if k == 0]
    if zeros:
        i = zeros[0]
        e = sp.zeros(M, 1)
        e[i] = 1
        xv = L.inv() * e
        scale = sp.ilcm(*[sp.Rational(c).q for c in xv])
        xv = xv * scale
        steps.append(
            Step(
                "no agent is lost: k_i > 0 for all i (otherwise a zero closed-loop eigenvalue)",
                f"k_{i} = 0: K L_M x = 0 for x = L_M^(-1) e_{i} ∝ {list(xv)}",
                "exact rational arithmetic",
                "fails",
                f"agent(s) {zeros} have k_i = 0: det(K L_M) = 0, the mode mu = 0 has closed-loop "
                "polynomial s D_C(s), a root at s = 0 — bounded but not asymptotically stable "
                "(docs/theory.md §7.5); Lemma 4's k_i ∈ [0, k*] must read (0, k*)",
                evidence={
                    "zero_gains": zeros,
                    "null_vector": [str(c) for c in xv],
                    "K_LM_x": [str(c) for c in (KL * xv)],
                },
            )
        )
    else:
        steps.append(
            Step(
                "no agent is lost: k_i > 0 for all i",
                f"min k_i = {min(ks)} > 0",
                "exact rational arithmetic",
                "holds",
                "K L_M is nonsingular, every mu_j > 0",
            )
        )
    if tf is None:
        return make_proof(
            "lemma4", _STMT4, steps, data, _NOTES4 + ("no controller given: stability not decided",)
        )
    lf = loop_facts(tf, L)
    if lf.kstar is None:
        steps.append(
            Step(
                "0 < k_i < k* (k* = inf: no crossing)",
                "k* = inf",
                "exact rational arithmetic",
                "holds" if not zeros else "fails",
                "",
                required=False,
            )
        )
    else:
        in_box = all(k > 0 for k in ks) and compare_q(lf.kstar, fraction(kmax)) > 0
        steps.append(
            Step(
                "sufficient condition of Lemma 4: 0 < k_i < k* for all i",
                f"max k_i = {kmax} vs k* = {fmt_alg(lf.kstar, 'k')}",
                "exact rational arithmetic",
                "holds" if in_box else "fails",
                "then mu_max <= max k_i lambda_max < GM",
                required=False,
            )
        )
        region = compare(mu_max, lf.gm) < 0 and not zeros
        steps.append(
            Step(
                "exact region: 0 < mu_j < GM(C/s) for every eigenvalue of K L_M",
                f"mu_max = {mu_max.digits(10)} vs GM = {lf.gm.digits(10)}",
                "exact rational arithmetic",
                "holds" if region else "fails",
                "larger than the box 0 < k_i < k*",
                required=False,
            )
        )
    Pcl = sp.Poly(
        sp.expand((S * tf.den.as_expr() * sp.eye(M) + tf.num.as_expr() * KL).det(method="berkowitz")), S
    )
    n_rhp, _ = rhp_count(Pcl)
    at_zero = Pcl.eval(0) == 0
    if n_rhp is None:
        balls = root_balls(Pcl)
        n_rhp = sum(m for _, _, sg, m in balls if sg > 0)
        undecided = sum(m for _, _, sg, m in balls if sg == 0)
    else:
        undecided = 0
    ok = n_rhp == 0 and not at_zero and undecided == 0
    verdict = "holds" if ok else ("inconclusive" if undecided and not at_zero and n_rhp == 0 else "fails")
    steps.append(
        Step(
            "conclusion: the networked loop with gains K is asymptotically stable",
            f"det(s D_C I + N_C K L_M), degree {Pcl.degree()}: {n_rhp} root(s) in Re s > 0"
            + ("; a root at s = 0" if at_zero else ""),
            "exact rational arithmetic",
            verdict,
            "Routh array in exact rationals"
            + ("; root enclosures (Arb) for a singular array" if undecided else ""),
            evidence={"rhp_roots": n_rhp, "root_at_zero": bool(at_zero)},
        )
    )
    return make_proof("lemma4", _STMT4, steps, data, _NOTES4)


_STMT4 = (
    "Lemma 4: with decentralised gains K = diag(k_i), eig(K L_M) = eig(K^{1/2} L_M K^{1/2}) are real, "
    ">= 0 and <= max_i k_i lambda_max(L_M); 0 < k_i < k* keeps the formation loop asymptotically stable"
)
_NOTES4 = ("the paper allows k_i ∈ [0, k*]; a zero gain leaves a closed-loop eigenvalue at 0 (finding (d))",)
