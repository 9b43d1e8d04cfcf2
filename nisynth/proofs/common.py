"""Steps shared by several claims (hypotheses of the paper's lemmas, exact spectra)."""

from __future__ import annotations

import sympy as sp

from ..poly import count_positive_roots
from .algebraic import AlgebraicReal
from .inputs import RationalTF, S
from .loop import K_SYM
from .matrices import Y_SYM, charpoly, spectrum
from .proof import Step

__all__ = [
    "dc_positive_step",
    "eig_scalar_step",
    "eigs_positive_step",
    "lam_max_step",
    "decouple_step",
    "fmt_alg",
    "closed_loop_poly",
]


def fmt_alg(a: AlgebraicReal, var: str = "x") -> str:
    if a.is_rational:
        return str(a.rational())
    return f"the root of {a.poly_str(var)} in [{a.lo}, {a.hi}] (≈ {a.digits(10)})"


def dc_positive_step(tf: RationalTF, name: str = "C") -> Step:
    """``C(0) > 0`` exactly (hypothesis of Lemma 3 / Theorem 2)."""
    c0 = tf.dc
    if c0 is None:
        return Step(
            f"{name}(0) > 0",
            f"{name}(s) has a pole at s = 0",
            "exact rational arithmetic",
            "fails",
            f"D(0) = 0: {name}(0) is undefined",
            evidence={"C0": None},
        )
    return Step(
        f"{name}(0) > 0",
        f"{name}(0) = N(0)/D(0) = {c0}",
        "exact rational arithmetic",
        "holds" if c0 > 0 else "fails",
        f"{name}(0) = {c0}" + ("" if c0 > 0 else f" <= 0 violates the hypothesis {name}(0) > 0"),
        evidence={"C0": str(c0)},
        latex=rf"{name}(0) = {sp.latex(c0)}",
        obj=c0,
    )


def eig_scalar_step(L: sp.Matrix, what: str = "G(jw)") -> Step:
    """``det(xI - g L) = g^M p_L(x/g)``: the eigenvalues of ``L ⊗ g`` (scalar g) are ``lambda_i g``."""
    g, x = sp.Symbol("g"), sp.Symbol("x")
    M = L.rows
    lhs = (x * sp.eye(M) - g * L).det(method="berkowitz")
    p = charpoly(L)
    rhs = g**M * p.as_expr().subs(Y_SYM, x / g)
    diff = sp.expand(lhs - sp.expand(rhs))
    return Step(
        f"the eigenvalues of L_M ⊗ {what} are lambda_i(L_M) · {what} (Kronecker spectrum, SISO)",
        "det(x I - g L_M) - g^M p_L(x/g) = 0 identically in x, g",
        "exact simplification",
        "holds" if diff == 0 else "fails",
        f"p_L(y) = {p.as_expr()}",
        latex=r"\det(xI - g\,\mathcal{L}_M) = g^M p_{\mathcal{L}_M}(x/g)",
        obj=sp.Eq(lhs, rhs),
    )


def eigs_positive_step(L: sp.Matrix) -> tuple[Step, list]:
    """All eigenvalues of the symmetric L_M are positive: Sturm count of p_L on (0, inf)."""
    p, roots = spectrum(L)
    n_real = p.count_roots()
    n_pos = count_positive_roots(p)
    mult = sum(m for _, m in roots)
    ok = n_pos == n_real and mult == L.rows and p.eval(0) != 0
    txt = ", ".join(f"{fmt_alg(a, 'y')}" + (f" (x{m})" if m > 1 else "") for a, m in roots)
    return Step(
        "all eigenvalues lambda_i(L_M) are real and positive",
        f"p_L(y) = {p.as_expr()}: {n_pos} of {n_real} distinct real roots in (0, inf)",
        "Sturm sequence",
        "holds" if ok else "fails",
        f"eigenvalues: {txt}",
        evidence={
            "charpoly": str(p.as_expr()),
            "eigenvalues": [{**a.to_dict("y"), "multiplicity": m} for a, m in roots],
        },
        latex=sp.latex(p.as_expr()) + r" = 0",
        obj=p,
    ), roots


def lam_max_step(roots: list) -> tuple[Step, AlgebraicReal]:
    lam = roots[-1][0]
    return Step(
        "lambda_max(L_M) as an exact algebraic number",
        fmt_alg(lam, "y"),
        "Sturm sequence",
        "holds",
        "largest root of the characteristic polynomial; the interval isolates it (Sturm count 1)",
        evidence={"lambda_max": lam.to_dict("y")},
        latex=lam.latex("y"),
        obj=lam,
    ), lam


def closed_loop_poly(tf: RationalTF, L: sp.Matrix, k, sign: int = 1) -> sp.Poly:
    """``det(s D(s) I + sign k N(s) L_M)`` — the networked closed loop (eq. (8) for sign=+1)."""
    M = L.rows
    Mat = S * tf.den.as_expr() * sp.eye(M) + sign * k * tf.num.as_expr() * L
    return sp.Poly(sp.expand(Mat.det(method="berkowitz")), S)


def decouple_step(tf: RationalTF, L: sp.Matrix, sign: int = 1) -> Step:
    """``det(s D I ± k N L_M) = Res_y(p_L(y), s D(s) ± k y N(s))``: the closed loop is the product
    of the per-mode loops ``s D + k lambda_i N`` (decoupling, docs/theory.md §7.2)."""
    p = charpoly(L)
    lhs = closed_loop_poly(tf, L, K_SYM, sign)
    phi = S * tf.den.as_expr() + sign * K_SYM * Y_SYM * tf.num.as_expr()
    rhs = sp.Poly(sp.resultant(p.as_expr(), phi, Y_SYM), S)
    M = L.rows
    ok = sp.expand(lhs.as_expr() - rhs.as_expr()) == 0
    sg = "+" if sign > 0 else "-"
    return Step(
        f"decoupling: det(s D_C I {sg} k N_C L_M) = prod_i (s D_C(s) {sg} k lambda_i N_C(s))",
        f"det(s D_C I {sg} k N_C L_M) - Res_y(p_L(y), s D_C(s) {sg} k y N_C(s)) = 0 in QQ[s, k]",
        "exact simplification",
        "holds" if ok else "fails",
        f"degree {lhs.degree()} in s = M (deg D_C + 1) with M = {M}; Res_y(p_L, phi) = prod_i phi(lambda_i)"
        " because p_L is monic",
        latex=(
            r"\det(sD_C I + k N_C\mathcal{L}_M) = \prod_i (sD_C + k\lambda_i N_C)"
            if sign > 0
            else r"\det(sD_C I - k N_C\mathcal{L}_M) = \prod_i (sD_C - k\lambda_i N_C)"
        ),
        obj=(lhs, rhs),
    )
