"""Regression tests of the exact SISO certifier and of model input against exact truth.

Ground truth is computed here with sympy / Fraction arithmetic (and, where noted, the
independent exact decision procedure in ``tests/truth.py``), never with the code under test.
"""

from __future__ import annotations

import json
from fractions import Fraction as F

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as ssig
import sympy as sp
from truth import truth, truth_ss

import nisynth as ni
from nisynth.certify.exact import certify_exact
from nisynth.errors import ModelError, NonFiniteError
from nisynth.lti import as_system, exact_siso
from nisynth.results import to_jsonable

PROPS = ("ni", "sni", "ssni", "lossless")
S = sp.Symbol("s")
W = sp.Symbol("w", positive=True)


def sym_g(A, B, C, D):
    """Exact sympy transfer function of (A, B, C, D), entries taken as exact rationals."""

    def m(x):
        return sp.Matrix([[sp.Rational(F(v)) for v in row] for row in np.atleast_2d(np.asarray(x, float))])

    Am, Bm, Cm, Dm = m(A), m(B), m(C), m(D)
    n = Am.shape[0]
    si = S * sp.eye(n) - Am
    return sp.cancel((Cm * si.adjugate() * Bm)[0, 0] / si.det() + Dm[0, 0])


def im_g_ss(A, B, C, D, w: F) -> F:
    """Exact Im G(jw) of (A, B, C, D) by a complex rational solve (sympy)."""

    def m(x):
        return sp.Matrix([[sp.Rational(F(v)) for v in row] for row in np.atleast_2d(np.asarray(x, float))])

    Am, Bm, Cm, Dm = m(A), m(B), m(C), m(D)
    n = Am.shape[0]
    x = (sp.I * sp.Rational(w) * sp.eye(n) - Am).LUsolve(Bm)
    g = sp.expand((Cm * x)[0, 0] + Dm[0, 0])
    im = sp.im(g)
    return F(int(sp.fraction(im)[0]), int(sp.fraction(im)[1]))


# ------------------------------------------------------------------ 1. axis poles: verdicts
@pytest.mark.parametrize("model", [lambda: ni.tf([1, 1, 2], [1, 1, 1, 1]), lambda: ([1, 1, 2], [1, 1, 1, 1])])
def test_axis_pole_gives_fails_with_pole_witness(model):
    g = model()  # (s^2 + s + 2) / ((s + 1)(s^2 + 1))
    for prop in ("sni", "ssni"):
        for method in ("exact", "auto"):
            c = ni.certify(g, prop, method=method)
            assert c.verdict == "fails"
            pole = c.witness["pole"]
            assert pole["kind"] == "imaginary-axis pole" and pole["factor"] == "s^2 + 1"
            assert pole["omega"] == pytest.approx(1.0)
    # NI: residue at j is 1/2 > 0 and Im G <= 0 elsewhere (truth.py agrees)
    assert ni.certify(g, "ni", method="exact").holds == truth([1, 1, 2], [1, 1, 1, 1], "ni") is True
    assert ni.certify(g, "lossless", method="exact").verdict == "fails"


def test_touching_only_at_the_pole_frequency_has_no_false_witness():
    # 1/(s^2 + 1) + 1/(s + 1): q vanishes at the pole frequency only
    c = certify_exact(as_system(([1, 1, 2], [1, 1, 1, 1])), "sni")
    assert "violation" not in c.witness or c.witness["violation"]["omega"] != pytest.approx(1.0)


# ------------------------------------------------------------------ 1./2. huge values: no exception
@pytest.mark.parametrize(
    "num, den",
    [
        ([1.0, -1e308], [0.5, 1e-308]),
        ([1e308, 3.0, 3.0, 0.5], [1e300, 1e-300, 3.0, 5e-324, -1e308]),
        ([1e308], [1.0, 1e-300, 1e-300]),
        ([-1e-308, 1e308], [1.0, 1e308, 1e300]),
    ],
)
def test_extreme_float_coefficients_are_decided(num, den):
    for prop in PROPS:
        c = ni.certify((num, den), prop, method="exact")
        assert c.verdict != "holds" or truth(num, den, prop)
        assert c.verdict != "fails" or not truth(num, den, prop)
        c.explain()


_EXTREME_SS = [
    (
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1e-300, 1e300], [0.0, 0.0, 2.0, 0.0], [1e-300, 0.0, 0.0, -1.0]],
        [[1.7e308], [1.7e308], [2.0], [3.0]],
        [[2.0, 1e-300, 5e-324, 1.0]],
        [[1.0]],
    ),
    (
        [
            [-1.0, 1e308, 5e-324, 0.0],
            [1e300, 0.0, 0.0, 1e-300],
            [1e308, 0.0, 0.0, 1e300],
            [0.0, 0.0, -1.0, -1.0],
        ],
        [[0.5], [3.0], [5e-324], [1e308]],
        [[0.0, 5e-324, 1.0, 0.0]],
        [[-1.0]],
    ),
]


@pytest.mark.parametrize("A, B, C, D", _EXTREME_SS)
def test_extreme_state_space_entries_are_decided(A, B, C, D):
    for prop in PROPS:
        c = ni.certify((A, B, C, D), prop, method="exact")
        assert c.verdict != "holds" or truth_ss(A, B, C, D, prop)
        assert c.verdict != "fails" or not truth_ss(A, B, C, D, prop)
        c.explain()
        json.dumps(to_jsonable(c.witness))


def test_coefficient_beyond_float64_is_a_typed_error():
    with pytest.raises(NonFiniteError, match="coefficient"):
        ni.certify(([1], [1, F(10**400)]), "ni", method="exact")
    with pytest.raises(NonFiniteError, match="denominator coefficient 1"):
        ni.certify(([1.0], [5e-324, 1.0]), "ni", method="exact")


def test_order_38_with_wide_spread_is_decided_exactly():
    num, den = [F(0)], [F(1)]
    for i in range(19):
        w2, c = F(2) ** (4 * i - 36), F(2) ** (2 * i - 18) / 3
        g = -w2 if i == 7 else w2
        d = sp.Poly([1, c, w2], S)
        num = sp.Poly(num, S) * d + sp.Poly(den, S) * g
        den = sp.Poly(den, S) * d
        num, den = [F(str(x)) for x in num.all_coeffs()], [F(str(x)) for x in den.all_coeffs()]
    for prop in ("ni", "sni"):
        c = ni.certify((num, den), prop, method="exact")
        assert c.verdict == "fails" and not truth(num, den, prop)
        v = c.witness["violation"]
        assert v["im_G_exact"] > 0
        c.explain()


# ------------------------------------------------------------------ 3. exact reduction of state space
def _ss3():
    A = np.zeros((4, 4))
    A[0, 0], A[1, 1], A[2, 3] = -15 / 2**24, -41 / 2**23, 1.0
    B = np.array([[1.0], [1.0], [0.0], [1.0]])
    C = np.array([[885 / 2**32, 2419 / 2**27, 1089 / 2**44, 0.0]])
    D = np.array([[9 / 32]])
    return A, B, C, D


def test_minimal_realization_with_tiny_entries_is_ni():
    A, B, C, D = _ss3()
    g = sym_g(A, B, C, D)
    num, den = sp.fraction(sp.together(g))
    assert sp.degree(den, S) == 4  # minimal: nothing cancels exactly
    # independent NI truth: poles -15/2^24, -41/2^23, 0 (double); lim s^2 G = 1089/2^44 > 0;
    # Im G(jw) <= 0: the numerator of Im G(jw) has no sign change on w > 0
    assert sp.limit(S**2 * g, S, 0) == sp.Rational(1089, 2**44)
    img = sp.fraction(sp.together(sp.im(sp.expand_complex(g.subs(S, sp.I * W)))))[0]
    pim = sp.Poly(sp.expand(img), W)
    assert pim.count_roots(sp.Rational(1, 10**40), sp.oo) == 0
    assert pim.eval(1) < 0
    expected = {"ni": True, "sni": False, "ssni": False, "lossless": False}
    for prop, want in expected.items():
        assert truth_ss(A, B, C, D, prop) is want
        for method in ("exact", "auto"):
            c = ni.certify((A, B, C, D), prop, method=method)
            assert c.verdict == ("holds" if want else "fails"), (prop, method, c.reasons)
    c = ni.certify((A, B, C, D), "ni", method="exact")
    assert c.system["n_minimal"] == 4 and c.system["hidden_modes"] == []


def _ten_modes():
    blocks, B, C = [], [], []
    for k, c, g in ((3, 5, 7), (11, 2, 5), (17, 9, 3), (29, 4, 9)):
        blocks.append(np.array([[0.0, 1.0], [-k * 2.0**-40, -c * 2.0**-20]]))
        B += [0.0, 1.0]
        C += [g * 2.0**-40, 0.0]
    blocks.append(np.array([[0.0, 1.0], [0.0, 0.0]]))
    B += [0.0, 1.0]
    C += [3 * 2.0**-40, 0.0]
    return sla.block_diag(*blocks), np.array(B)[:, None], np.array(C)[None, :], np.zeros((1, 1))


def test_damped_modes_plus_double_integrator_keeps_every_mode():
    A, B, C, D = _ten_modes()  # a sum of NI terms g/(s^2 + c s + k) and 3e-12/s^2
    ex = exact_siso((A, B, C, D))
    assert ex.order == 10 and ex.n_hidden == 0
    assert sp.degree(sp.fraction(sp.together(sym_g(A, B, C, D)))[1], S) == 10
    c = ni.certify((A, B, C, D), "ni", method="exact")
    assert c.holds and truth_ss(A, B, C, D, "ni")
    assert c.system["n_minimal"] == 10
    assert ni.certify((A, B, C, D), "sni", method="exact").verdict == "fails"


def test_exact_siso_reduction():
    # uncontrollable mode at -2, unobservable mode at -3: G = 1/(s + 1)
    A = np.diag([-1.0, -2.0, -3.0])
    B = np.array([[1.0], [0.0], [1.0]])
    C = np.array([[1.0, 1.0, 0.0]])
    ex = exact_siso((A, B, C, [[0.0]]))
    assert ex.num == (F(1),) and ex.den == (F(1), F(1))
    assert ex.hidden == (F(1), F(5), F(6)) and ex.n_hidden == 2
    assert sorted(ex.hidden_modes().real) == pytest.approx([-3, -2])
    m = ex.system()
    assert m.n == 1 and m.rational == ((F(1),), (F(1), F(1)))
    tf = exact_siso(([1, 1], [1, 3, 2]))
    assert tf.den == (F(1), F(2)) and tf.hidden == (F(1), F(1)) and tf.source == "exact"


# ------------------------------------------------------------------ 4. hidden modes judged exactly
def test_uncontrollable_mode_just_right_of_the_axis_fails_internally():
    eps = 205 / 2**41
    A = np.diag([-1.0, eps])
    B = np.array([[1.0], [0.0]])
    C = np.array([[1.0, 1.0]])
    D = np.array([[0.0]])
    for prop in PROPS:
        assert truth_ss(A, B, C, D, prop) is False
        c = ni.certify((A, B, C, D), prop, method="exact")
        assert c.verdict == "fails", (prop, c.reasons)
        assert c.witness["hidden_mode"]["kind"] == "right-half-plane pole"
        assert sp.solve(sp.sympify(c.witness["hidden_mode"]["factor"]), S) == [sp.Rational(F(eps))]
    assert ni.certify((A, B, C, D), "ssni", method="exact", realization="transfer").holds


def test_unobservable_axis_pair_fails_strict_properties():
    A = sla.block_diag([[-1.0]], [[0.0, 1.0], [-(2.3125**2), 0.0]])
    B = np.array([[1.0], [0.0], [1.0]])
    C = np.array([[1.0, 0.0, 0.0]])
    D = np.array([[0.0]])
    c = ni.certify((A, B, C, D), "ssni", method="exact")
    assert c.verdict == "fails" and truth_ss(A, B, C, D, "ssni") is False
    assert c.witness["hidden_mode"]["kind"] == "imaginary-axis pole"
    assert c.witness["hidden_mode"]["omega"] == pytest.approx(2.3125)
    assert ni.certify((A, B, C, D), "sni", method="exact").verdict == "fails"
    assert ni.certify((A, B, C, D), "ni", method="exact").holds and truth_ss(A, B, C, D, "ni")
    assert ni.certify((A, B, C, D), "ssni", method="exact", realization="transfer").holds


def test_cancelled_factor_of_a_rational_transfer_function_is_judged_exactly():
    eps = F(1, 10**12)
    num, den = [1, -eps], [1, 1 - eps, -eps]  # (s - eps) / ((s - eps)(s + 1))
    for prop in PROPS:
        assert certify_exact(as_system((num, den)), prop).verdict == "fails"
        assert truth(num, den, prop) is False
    assert certify_exact(as_system((num, den)), "ssni", realization="transfer").holds


# ------------------------------------------------------------------ 5. witnesses re-evaluated from the data
def test_violation_witness_is_true_for_the_data_as_given():
    A, B, C, D = _ss3()
    C = C.copy()
    C[0, 1] = -C[0, 1]  # -2419/2^27 / (s + 41/2^23) dominates near w = 5e-6: not NI
    assert truth_ss(A, B, C, D, "ni") is False
    c = ni.certify((A, B, C, D), "ni", method="exact")
    assert c.verdict == "fails"
    v = c.witness["violation"]
    assert v["im_G_exact"] > 0 and im_g_ss(A, B, C, D, v["omega_exact"]) == v["im_G_exact"]
    rx = [x for x in c.checks if x.name == "exact re-evaluation of the witness from the data"]
    assert rx and rx[0].passed is True
    xc = [x for x in c.checks if x.name == "exact transfer function re-evaluated from the data"]
    assert xc and xc[0].passed is True


# ------------------------------------------------------------------ 6. symbols other than s
def test_sympy_expression_in_another_symbol_is_refused():
    z = sp.Symbol("z")
    with pytest.raises(ModelError, match="z"):
        ni.certify(1 / (z + 1), "ni")
    with pytest.raises(ModelError, match="Laplace variable s"):
        as_system(sp.Matrix([[1 / (z + 1)]]))
    assert ni.certify(1 / (S + 1), "ni").holds


# ------------------------------------------------------------------ 7. exact below 1e-6
@pytest.mark.parametrize("k", [9, 12, 16])
def test_exact_rational_margins_far_below_tolerances(k):
    eps = F(1, 10**k)
    # right-half-plane pole at +eps
    assert certify_exact(as_system(([1], [1, 1 - eps, -eps])), "ni").verdict == "fails"
    assert certify_exact(as_system(([1], [1, 1 + eps, eps])), "sni").holds
    # an uncontrollable state-space mode at +eps (dyadic, exact in binary64)
    e2 = 2.0 ** -round(3.33 * k)
    hid = (np.diag([-1.0, e2]), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]])
    assert truth_ss(*hid, "ni") is False
    assert certify_exact(as_system(hid), "ni").verdict == "fails"
    # dips of Im G of size eps: E10 -+ eps/(s + 1), q(1) = -+4 eps
    n10, d10 = sp.Poly([2, 1, 1], S), sp.Poly([1, 3, 3, 1], S)
    den = coeffs(d10 * sp.Poly([1, 1], S))
    minus = (coeffs(n10 * sp.Poly([1, 1], S) - sp.Rational(eps) * d10), den)
    plus = (coeffs(n10 * sp.Poly([1, 1], S) + sp.Rational(eps) * d10), den)
    assert truth(*minus, "ni") is False and truth(*plus, "sni") is True
    c = certify_exact(as_system(minus), "ni")
    assert c.verdict == "fails" and c.witness["violation"]["im_G_exact"] > 0
    assert certify_exact(as_system(plus), "sni").holds


def coeffs(p: sp.Poly) -> list[F]:
    return [F(str(x)) for x in sp.Poly(p, S).all_coeffs()]


def test_rational_state_space_entries_are_kept_exact():
    # companion form of (s - 1/3) / ((s - 1/3)(s + 1)): the cancellation is exact only in Q
    A = [[F(-2, 3), F(1, 3)], [1, 0]]
    B = [[1], [0]]
    C = [[1, F(-1, 3)]]
    D = [[0]]
    sys = as_system((A, B, C, D))
    assert sys.rational_abcd is not None and sys.rational_abcd[0][0][0] == F(-2, 3)
    ex = exact_siso(sys)
    assert ex.den == (F(1), F(1)) and ex.hidden == (F(1), F(-1, 3))
    assert truth_ss(A, B, C, D, "ssni", "transfer") is True
    assert ni.certify((A, B, C, D), "ssni", method="exact", realization="transfer").holds
    assert truth_ss(A, B, C, D, "ni") is False
    c = ni.certify((A, B, C, D), "ni", method="exact")
    assert c.verdict == "fails" and c.witness["hidden_mode"]["factor"] == "3*s - 1"
    assert as_system((np.eye(2), np.ones((2, 1)), np.ones((1, 2)), 0.0)).rational_abcd is None


# ------------------------------------------------------------------ 8. overflow-safe residues (order 32)
def _lossless_32():
    """``sum_i c_i / (s^2 + w_i^2)`` with ``c_i = (i + 1) w_i`` (residue ``K0 = (i + 1)/2 > 0`` at
    ``j w_i``) and 16 rational ``w_i`` spread over ``1e-3 .. 1e6`` rad/s: lossless NI by
    construction; ``|D'(j w0)|^2`` is far beyond the float64 range at the top frequency."""
    ws = [F(round(10 ** (-3 + 0.6 * i) * 10**6), 10**6) for i in range(16)]
    den = sp.Integer(1)
    for w in ws:
        den *= S**2 + sp.Rational(w) ** 2
    num = sum(
        (i + 1) * sp.Rational(w) * sp.cancel(den / (S**2 + sp.Rational(w) ** 2)) for i, w in enumerate(ws)
    )
    return coeffs(sp.Poly(num, S)), coeffs(sp.Poly(den, S)), ws


@pytest.mark.slow
def test_order_32_lossless_with_wide_spread_is_decided_without_overflow():
    num, den, ws = _lossless_32()
    assert len(den) == 33 and ws[0] == F(1, 1000) and ws[-1] == 10**6
    ddn = sp.Poly(coeffs_to_expr(den), S).diff(S)
    assert abs(ddn.eval(sp.I * 10**6)) ** 2 > sp.Float(1e308)  # float(|D'(j w0)|^2) overflows
    for prop, want in (("ni", "holds"), ("lossless", "holds"), ("sni", "fails"), ("ssni", "fails")):
        c = ni.certify((num, den), prop, method="exact")
        assert c.verdict == want, (prop, c.reasons)
        c.explain()
        json.dumps(to_jsonable(c.witness))
    c = ni.certify((num, den), "lossless", method="exact")
    res = [x for x in c.checks if x.name.startswith("residue at j")]
    assert len(res) == 16 and all(x.passed for x in res)
    assert not any(x.name == "verdict insensitive to rounding-level coefficients" for x in c.checks)


def coeffs_to_expr(cs: list[F]) -> sp.Expr:
    return sum(sp.Rational(c) * S ** (len(cs) - 1 - i) for i, c in enumerate(cs))


# ------------------------------------------------------------------ 9. scale-aware rounding heuristic
def _wide_companion():
    """A float state-space SNI system (``tests/generators.random_case(7000049, 'wide')``, margin
    0.022): companion form, poles spread over a wide range; ``D(0) ~ 2.5e16`` is small against the
    largest coefficient times ``max |pole|`` but dominates ``D`` at the lowest pole frequency."""
    A = np.diag(np.ones(4), 1)
    A[4] = [
        -24936723471831560,
        -8791295643440803 / 4,
        -3255936604896845 / 64,
        -380256605570453 / 1048576,
        -167756773507 / 262144,
    ]
    B = np.zeros((5, 1))
    B[4, 0] = 1.0
    C = np.array(
        [
            [
                103861417379821152,
                2696301652748807 / 8,
                124588506719253 / 16,
                3978421362045795 / 134217728,
                58919499807893 / 1073741824,
            ]
        ]
    )
    return A, B, C, np.zeros((1, 1))


def test_genuine_small_coefficients_of_a_wide_system_are_not_rounding():
    A, B, C, D = _wide_companion()
    assert truth_ss(A, B, C, D, "sni") is True and truth_ss(A, B, C, D, "ni") is True
    for prop in ("ni", "sni"):
        c = ni.certify((A, B, C, D), prop, method="exact")
        assert c.verdict == "holds", (prop, c.reasons)
        assert "rounding_alternative" not in c.witness
    for prop in ("ssni", "lossless"):
        c = ni.certify((A, B, C, D), prop, method="exact")
        assert c.verdict == ("holds" if truth_ss(A, B, C, D, prop) else "fails"), (prop, c.reasons)


@pytest.mark.parametrize(
    "seed, cls, order",
    [
        (7000049, "wide", 6),  # a genuine D(0) small against the largest coefficient
        (1124, "freq_pos", 30),  # a genuine N coefficient 1e-19 against N that carries Im G (q)
        (5000708, "wide", 30),
        (5001952, "wide", 30),
    ],
)
def test_generated_case_is_not_an_unacceptable_inconclusive(seed, cls, order):
    from generators import judge, random_case

    case = random_case(seed, cls, None, max_order=order)
    c = ni.certify(case.system(), case.prop, method="exact")
    assert judge(case, c.verdict, "exact") == "correct", c.reasons


def _ss2tf_noise(seed: int):
    """``ss2tf`` of a similarity-transformed relative-degree-two modal model: the ``s^5``
    numerator coefficient is binary64 rounding noise (a few 1e-16)."""
    blocks, B, C = [], [], []
    for k, c, g in ((1.0, 0.1, 1.0), (4.0, 0.2, 0.5), (9.0, 0.3, 0.3)):
        blocks.append(np.array([[0.0, 1.0], [-k, -c]]))
        B += [0.0, 1.0]
        C += [g, 0.0]
    A, B, C = sla.block_diag(*blocks), np.array(B)[:, None], np.array(C)[None, :]
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(6, 6)) + 3 * np.eye(6)
    Ti = np.linalg.inv(T)
    num, den = ssig.ss2tf(T @ A @ Ti, T @ B, C @ Ti, np.zeros((1, 1)))
    return (T @ A @ Ti, T @ B, C @ Ti, np.zeros((1, 1))), (num[0], den)


@pytest.mark.parametrize("seed, sign", [(13, 1), (14, -1)])
def test_rounding_noise_from_ss2tf_still_makes_the_verdict_inconclusive(seed, sign):
    _, (num, den) = _ss2tf_noise(seed)
    # the noise ss2tf leaves in s^5 depends on the machine's BLAS kernels (its size and sign
    # differ between CPUs); fix it to two units in the last place of the next coefficient
    assert num[0] == 0 and abs(num[1]) < 1e-13 and num[2] == pytest.approx(1.8)
    num = num.copy()
    num[1] = sign * 2 * np.spacing(num[2])
    # binary64 data: relative degree one with CB = num[1]; SSNI needs CB > 0, NI needs CB >= 0
    bad, good = ("ssni", "sni") if sign > 0 else ("ni", "ssni")
    c = ni.certify((num, den), bad, method="exact")
    assert c.verdict == "inconclusive", c.reasons
    assert "rounding-level coefficients are removed" in c.reasons[0]
    assert sp.degree(sp.sympify(c.witness["rounding_alternative"]["num"].replace("^", "**")), S) == 4
    assert ni.certify((num, den), good, method="exact").verdict == ("holds" if sign > 0 else "fails")


def test_similarity_noise_in_cb_of_state_space_still_fires():
    # the first similarity whose C B is rounding noise rather than an exact zero (which seeds
    # give which depends on the machine's BLAS kernels)
    (A, B, C, D), _ = next(m for m in map(_ss2tf_noise, range(14, 64)) if (m[0][2] @ m[0][1])[0, 0] != 0)
    cb = (C @ B)[0, 0]
    assert 0 < abs(cb) < 1e-14
    c = ni.certify((A, B, C, D), "ni" if cb < 0 else "ssni", method="exact")
    assert c.verdict == "inconclusive", c.reasons
    rc = [x for x in c.checks if x.name == "verdict insensitive to rounding-level coefficients"]
    assert "s^5 of N - G(inf) D" in rc[0].detail


def test_rounding_level_feedthrough_and_numerator_of_a_strictly_proper_model_is_not_a_failure():
    """1/(s^2 + 1.5 s + 1) with float noise of 1e-123 in the leading numerator coefficients (the
    kind float polynomial arithmetic leaves): the binary64 data fail SNI only at w ~ 1e71 by
    Im G ~ 1e-210, far below rounding -- the honest answer is "inconclusive", never "fails"."""
    num = [-5.88084231e-123, -8.82126346e-123, 1.0]
    den = [1.0, 1.5, 1.0]
    for prop in ("ni", "sni"):
        cert = ni.certify((num, den), prop, method="exact")
        assert cert.verdict != "fails", cert.explain()
    assert ni.certify(([1.0], den), "sni", method="exact").holds
