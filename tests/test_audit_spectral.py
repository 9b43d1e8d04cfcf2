"""Spectral certification against an independent exact truth: badly scaled data, poles near
(but not on) the axis, repeated axis poles of MIMO systems, rounding-level asymmetries."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla
import sympy as sp

import nisynth as ni
from nisynth.certify.spectral import certify_spectral
from nisynth.lti import LTISystem, as_system

F = Fraction
S, X = sp.symbols("s x")

RD3 = ([17106641709590118400], [1, 74999808, 2069100494848, 5474125347068837888])
NEGRES = (
    [
        87621320704,
        0,
        9294562561795475636224,
        0,
        225218148557698692985359628763136,
        0,
        185094575273003320108595626922373782962176,
    ],
    [
        1,
        0,
        159619481600,
        0,
        7855687200895651545088,
        0,
        113551548163537731667808904806400,
        0,
        119657099166385984716667880030625475854336,
    ],
)
DAMPED = (
    [
        F(2261, 32),
        F(588870665, 4096),
        F(443997474089, 8192),
        F(15377318074311, 4096),
        F(4336162518237, 8),
        17908819568640,
    ],
    [1, F(50917, 128), F(10351207, 256), F(2443957723, 256), F(3936292121, 8), 55748235456, 1716136181760],
)


def cert(model, prop, **kw):
    return certify_spectral(as_system(model, square=True), prop, **kw)


# ----------------------------------------------------------------- exact truth (sympy)
def _poly(c):
    return sp.Poly([sp.Rational(F(v).numerator, F(v).denominator) for v in c], S)


def _pos_roots(f):
    return f.count_roots(0, None) - (1 if f.eval(0) == 0 else 0)


def truth(num, den):
    """NI / SNI / SSNI / lossless of ``num/den`` exactly: poles by gcd(D(s), D(-s)) and root
    counting in the right half plane, ``H = 2 w q(w^2)/|D(jw)|^2`` by Sturm counts, residues at
    the axis poles ``+-j sqrt(x0)`` exactly (remainders modulo ``s^2 + x0``)."""
    N, D = _poly(num), _poly(den)
    g = sp.gcd(N, D)
    N, D = sp.quo(N, g), sp.quo(D, g)
    cs = D.all_coeffs()[::-1]
    k0 = next(i for i, c in enumerate(cs) if c != 0)
    Dp = sp.Poly(sp.expand(D.as_expr() / S**k0), S)
    sym = sp.gcd(Dp, sp.Poly(Dp.as_expr().subs(S, -S), S))
    rest = sp.quo(Dp, sym)
    rhp = False
    if rest.degree() > 0:
        rc = rest.all_coeffs()
        M = sp.Integer(int(1 + max(abs(c / rc[0]) for c in rc[1:])) + 1)
        rhp = rest.count_roots(-M * sp.I, M + M * sp.I) > 0
    axis = []
    if sym.degree() > 0:
        c = sym.all_coeffs()[::-1]
        beta = sp.Poly(sum(c[2 * i] * (-X) ** i for i in range(len(c) // 2 + 1) if 2 * i < len(c)), X)
        for f, mu in sp.sqf_list(beta)[1]:
            if _pos_roots(f) != f.degree():
                rhp = True
            axis += [(r, mu) for r in f.real_roots() if r > 0]
    P = sp.Poly(N.as_expr() * D.as_expr().subs(S, -S), S)
    pc = P.all_coeffs()[::-1]
    q = sp.Poly(-sum(pc[2 * i + 1] * (-X) ** i for i in range(len(pc) // 2)), X)
    if q.is_zero:
        f_ni, f_sni = True, False
    else:
        odd = any(_pos_roots(f) and mu % 2 for f, mu in sp.sqf_list(q)[1])
        some = any(_pos_roots(f) for f, _ in sp.sqf_list(q)[1])
        pos = q.LC() > 0
        f_ni, f_sni = pos and not odd, pos and not some
    res_ok = True
    for x0, mu in axis:
        if mu > 1:
            res_ok = False
            continue
        if not x0.is_Rational:
            sj = sp.I * sp.sqrt(x0)
            K0 = sp.N(sp.I * N.as_expr().subs(S, sj) / D.diff(S).as_expr().subs(S, sj), 80)
            res_ok &= bool(abs(sp.im(K0)) <= 1e-40 * abs(K0) and sp.re(K0) > 0)
            continue
        fac = sp.Poly(S**2 + x0, S)
        a, b = (sp.rem(N, fac).all_coeffs()[::-1] + [0, 0])[:2]
        c, d = (sp.rem(sp.quo(D, fac), fac).all_coeffs()[::-1] + [0, 0])[:2]
        res_ok &= bool(b * c - a * d == 0 and a * c + b * d * x0 >= 0)
    org_ok = k0 < 2 or (k0 == 2 and N.eval(0) / sp.quo(D, sp.Poly(S**2, S)).eval(0) >= 0)
    is_ni = bool((not rhp) and res_ok and org_ok and f_ni)
    sni = bool((not rhp) and k0 == 0 and not axis and f_sni)
    ssni = bool(sni and q.eval(0) > 0 and q.degree() == D.degree() - 1)
    return {"ni": is_ni, "sni": sni, "ssni": ssni, "lossless": bool(is_ni and q.is_zero)}


def im_g(num, den, w):
    """The sign-carrying part ``Im(N(jw) conj(D(jw)))`` of ``Im G(jw)``, exactly (Fractions)."""
    w = F(w)

    def at(c):
        re = im = F(0)
        for k, a in enumerate(reversed(c)):
            t = F(a) * w**k
            re, im = (
                (re + t, im)
                if k % 4 == 0
                else (re, im + t)
                if k % 4 == 1
                else (re - t, im)
                if k % 4 == 2
                else (re, im - t)
            )
        return re, im

    (nr, ni_), (dr, di) = at(num), at(den)
    return ni_ * dr - nr * di


def consistent(verdict, true):
    return verdict == "inconclusive" or (verdict == "holds") == true


# ---------------------------------------------------------------- audit instances
@pytest.mark.parametrize("exact", [True, False])
def test_relative_degree_three_is_not_ni(exact):
    """Poles near 1e6 rad/s; H(2.034e6) < 0 (relative -2.8e-2): never 'H = 0 for every w'."""
    num, den = RD3
    g = as_system(RD3) if exact else as_system(ni.tf(num, den))
    c = certify_spectral(g, "ni")
    assert c.verdict == "fails", c.explain()
    assert im_g(num, den, c.witness["omega"]) > 0  # Im G(jw) > 0 exactly, i.e. H(w) < 0


@pytest.mark.parametrize("exact", [True, False])
@pytest.mark.parametrize("prop", ["ni", "lossless"])
def test_negative_residue_fails(exact, prop):
    """Even N/D: H = 0, but the residue K0 at j33792 is -9240 (not NI, not lossless)."""
    g = as_system(NEGRES) if exact else as_system(ni.tf(*NEGRES))
    c = certify_spectral(g, prop)
    assert c.verdict == "fails", c.explain()
    K0 = np.asarray(c.witness["residue"])
    assert abs(complex(c.witness["pole"]).imag - 33792) < 1e-3 * 33792
    assert np.linalg.eigvalsh((K0 + K0.conj().T) / 2)[0] == pytest.approx(-9240, rel=1e-3)
    assert not truth(*NEGRES)[prop]


@pytest.mark.parametrize("prop", ["ni", "sni", "ssni"])
def test_lightly_damped_pole_is_not_on_the_axis(prop):
    """Pole -0.1445 + 118.1j (zeta ~ 1.2e-3) is stable: SSNI holds (exact input decided; float
    input never 'fails')."""
    assert truth(*DAMPED)[prop]
    assert cert(DAMPED, prop).verdict == "holds"
    c = certify_spectral(as_system(ni.tf([float(v) for v in DAMPED[0]], [float(v) for v in DAMPED[1]])), prop)
    assert c.verdict != "fails", c.explain()


def _lossless_mimo(seed, freqs, negative=None):
    """sum_i L_i L_i^T / (s^2 + w_i^2) + D (rank-one modes, each its own 2-state block), mixed by
    a random orthogonal similarity; ``negative`` flips the sign of one mode's residue."""
    rng = np.random.default_rng(seed)
    m = 3
    blocks, bs, cs = [], [], []
    for i, w in enumerate(freqs):
        v = rng.standard_normal(m)
        sgn = -1.0 if i == negative else 1.0
        blocks.append(np.array([[0.0, 1.0], [-w * w, 0.0]]))
        B = np.zeros((2, m))
        B[1] = v
        C = np.zeros((m, 2))
        C[:, 0] = sgn * v
        bs.append(B)
        cs.append(C)
    A, B, C = sla.block_diag(*blocks), np.vstack(bs), np.hstack(cs)
    Q, _ = np.linalg.qr(rng.standard_normal((A.shape[0],) * 2))
    X = rng.standard_normal((m, m))
    return LTISystem(Q.T @ A @ Q, Q.T @ B, C @ Q, X + X.T)


@pytest.mark.parametrize("seed", range(6))
def test_mimo_lossless_repeated_axis_pole(seed):
    """3x3, n = 10, two modes at 9/64 from different state blocks: the residue there is the sum
    of two PSD rank-one matrices, Hermitian and PSD; it must be computed from the whole
    eigenspace."""
    g = _lossless_mimo(seed, [9 / 64, 9 / 64, 1.0, 2.5, 0.3])
    for prop in ("ni", "lossless"):
        c = certify_spectral(g, prop)
        assert c.verdict == "holds", c.explain()
    assert certify_spectral(g, "sni").verdict == "fails"
    bad = _lossless_mimo(seed, [9 / 64, 9 / 64, 1.0, 2.5, 0.3], negative=1)
    c = certify_spectral(bad, "ni")
    assert c.verdict == "fails", c.explain()
    assert abs(complex(c.witness["pole"]).imag - 9 / 64) < 1e-9


@pytest.mark.parametrize("skew", [1e-12, 1e-10, 1e-9])
def test_rounding_level_skew_of_D_is_never_holds(skew):
    A = -np.diag([1.0, 2.0])
    B = np.eye(2)
    D = np.array([[1.0, skew], [0.0, 1.0]])
    c = certify_spectral(LTISystem(A, B, np.eye(2), D), "ni")
    assert c.verdict != "holds", c.explain()


@pytest.mark.parametrize("rel", [1e-12, 1e-10])
def test_right_half_plane_pole_near_axis_is_never_holds(rel):
    """Poles rel * w0 to the right of the axis (w0 = 100): float data may not say 'holds'; the
    exact rational data 'fails'."""
    w0 = 100.0
    a = rel * w0
    A = np.array([[a, w0], [-w0, a]])
    g = LTISystem(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    for prop in ("ni", "lossless"):
        assert certify_spectral(g, prop).verdict != "holds"
    r = F(rel).limit_denominator(10**15)
    num, den = [w0], [1, -2 * r * 100, 100 * 100 * (1 + r * r)]
    assert not truth(num, den)["ni"]
    assert cert((num, den), "ni").verdict == "fails"


@pytest.mark.parametrize("eps", [F(1, 10**14), F(1, 10**16), F(-1, 10**14)])
def test_rounding_level_dip_decided_exactly_and_never_holds_in_float(eps):
    """q(x) = 2((x - 1)^2 - eps): a dip of depth eps/2 around w = 1 (below any float tolerance)."""
    num, den = [2, 1 - eps / 4, 1 - 3 * eps / 4], [1, 3, 3, 1]
    want = truth(num, den)
    assert want["ni"] == (eps < 0)
    for prop in ("ni", "sni"):
        assert cert((num, den), prop).verdict == ("holds" if want[prop] else "fails")
    c = certify_spectral(as_system(ni.tf([float(v) for v in num], [float(v) for v in den])), "ni")
    assert consistent(c.verdict, truth([F(float(v)) for v in num], [F(float(v)) for v in den])["ni"])


def test_order_38_wide_frequency_range_does_not_raise():
    """Order 38 (free body + 18 modes from 2^-6 to 2^11 rad/s): coefficients up to 1e70."""
    num, den = [F(1)], [F(1), F(0), F(0)]
    for k in range(-6, 12):
        w = F(2) ** k
        n_, d_ = [w * w], [F(1), w / 50, w * w]
        num = _padd(_pmul(num, d_), _pmul(n_, den))
        den = _pmul(den, d_)
    assert len(den) - 1 == 38
    for prop in ("ni", "sni", "lossless"):
        want = {"ni": True, "sni": False, "lossless": False}[prop]
        assert cert((num, den), prop).verdict == ("holds" if want else "fails")
        c = certify_spectral(as_system(ni.tf([float(v) for v in num], [float(v) for v in den])), prop)
        assert consistent(c.verdict, want)


# ------------------------------------------------------------------ generated sweep
def _pmul(a, b):
    out = [F(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _padd(a, b):
    n = max(len(a), len(b))
    a = [F(0)] * (n - len(a)) + list(a)
    b = [F(0)] * (n - len(b)) + list(b)
    return [x + y for x, y in zip(a, b)]


def _freq(rng):
    v, k = 10 ** rng.uniform(-3, 6), 0
    while v >= 64:
        v, k = v / 2, k + 1
    while v < 1:
        v, k = v * 2, k - 1
    return F(v).limit_denominator(64) * F(2) ** k


def generated(seed):
    """Sums of NI terms (modes zeta in [1e-4, 1], first-order lags, lossless modes), then a small
    perturbation of either sign, a tiny right-half-plane pair, an extra lag or a touching factor."""
    rng = random.Random(seed)
    kind = rng.choice(["ni", "perturb", "perturb", "rhp", "lossless", "rd3", "touch"])
    num, den = [F(0)], [F(1)]
    for _ in range(rng.choice([1, 2, 3, 4, 6])):
        w = _freq(rng)
        r = F(rng.uniform(0.1, 10)).limit_denominator(64) * w * w
        if kind == "lossless":
            n_, d_ = [r], [1, 0, w * w]
        elif rng.random() < 0.7:
            z = F(10 ** rng.uniform(-4, 0)).limit_denominator(4096)
            n_, d_ = [r], [1, 2 * z * w, w * w]
        else:
            n_, d_ = [r / w], [1, w]
        num, den = _padd(_pmul(num, d_), _pmul(n_, den)), _pmul(den, d_)
    w = _freq(rng)
    if kind == "perturb":
        eps = F(10) ** -rng.randint(1, 12) * rng.choice([1, -1])
        sc = max(abs(c) for c in num) / max(abs(c) for c in den)
        pd = [1, 2 * F(10 ** rng.uniform(-3, 0)).limit_denominator(4096) * w, w * w]
        pn = [eps * F(rng.uniform(-1, 1)).limit_denominator(64) * w * sc, eps * w * w * sc]
        num, den = _padd(_pmul(num, pd), _pmul(pn, den)), _pmul(den, pd)
    elif kind == "rhp":
        z = F(10) ** -rng.randint(3, 14)
        num, den = _pmul(num, [1, w]), _pmul(_pmul(den, [1, -2 * z * w, w * w]), [1, w])
    elif kind == "rd3":
        num, den = _pmul(num, [w]), _pmul(den, [1, w])
    elif kind == "touch":
        num, den = _pmul(num, [1, 0, w * w]), _pmul(den, [1, w, w * w])
    return num, den


def _sweep(seeds):
    wrong = []
    for seed in seeds:
        num, den = generated(seed)
        fnum, fden = [F(float(c)) for c in num], [F(float(c)) for c in den]
        cases = [
            (as_system((num, den)), truth(num, den)),
            (as_system(ni.tf([float(c) for c in num], [float(c) for c in den])), truth(fnum, fden)),
        ]
        for g, want in cases:
            for prop in ("ni", "sni", "ssni", "lossless"):
                v = certify_spectral(g, prop).verdict
                if not consistent(v, want[prop]):
                    wrong.append((seed, g.rational_source, prop, v))
    return wrong


def test_generated_systems_agree_with_exact_truth_quick():
    assert _sweep(range(5)) == []


@pytest.mark.slow
def test_generated_systems_agree_with_exact_truth():
    assert _sweep(range(12, 80)) == []


# ------------------------------------------------------------ MIMO, truth by construction
def mimo_modal(seed):
    """2x2 / 3x3 sums of rank-one terms, poles from 1e-3 to 1e6 rad/s, mixed by a random
    orthogonal similarity. Kinds: "A" modes zeta in [1e-4, 1] and positive lags (NI; SNI iff the
    terms span; SSNI iff the lags alone span), "B" lossless modes with a repeated frequency
    (lossless), "C" one negative lag (not NI: w H -> 2 K < 0), "D" lossless with one negative
    residue (not NI)."""
    rng = np.random.default_rng(seed)
    m = int(rng.choice([2, 3]))
    kind = str(rng.choice(["A", "A", "B", "C", "D"]))
    nmode = int(rng.integers(1, 7))
    freqs = 10 ** rng.uniform(-3, 6, nmode)
    if kind in "BD" and nmode > 1:
        freqs[1] = freqs[0]
    blocks, bs, cs = [], [], []
    span, lags = np.zeros((m, m)), np.zeros((m, m))
    for i, w in enumerate(freqs):
        v = rng.standard_normal(m)
        z = 0.0 if kind in "BD" else 10 ** rng.uniform(-4, 0)
        sgn = -1.0 if (kind == "D" and i == nmode - 1) else 1.0
        blocks.append(np.array([[0.0, w], [-w, -2 * z * w]]))
        B = np.zeros((2, m))
        B[1] = v * np.sqrt(w)
        C = np.zeros((m, 2))
        C[:, 0] = sgn * v * np.sqrt(w)
        bs.append(B)
        cs.append(C)
        span += np.outer(v, v)
    nlag = int(rng.integers(0, 3)) if kind == "A" else (1 if kind == "C" else 0)
    for _ in range(nlag):
        a, v = 10 ** rng.uniform(-3, 6), rng.standard_normal(m)
        blocks.append(np.array([[-a]]))
        bs.append(v[None, :] * np.sqrt(a))
        cs.append((-1.0 if kind == "C" else 1.0) * v[:, None] * np.sqrt(a))
        span += np.outer(v, v)
        lags += np.outer(v, v)
    A, B, C = sla.block_diag(*blocks), np.vstack(bs), np.hstack(cs)
    Q, _ = np.linalg.qr(rng.standard_normal((A.shape[0],) * 2))
    X = rng.standard_normal((m, m)) if rng.random() < 0.5 else np.zeros((m, m))
    g = LTISystem(Q.T @ A @ Q, Q.T @ B, C @ Q, X + X.T)
    full = np.linalg.eigvalsh(span)[0] > 1e-6 * np.linalg.norm(span)
    if kind == "A":
        sni = bool(full)
        want = {
            "ni": True,
            "sni": sni,
            "lossless": False,
            "ssni": bool(sni and np.linalg.eigvalsh(lags)[0] > 1e-6 * np.linalg.norm(lags)),
        }
    elif kind == "B":
        want = {"ni": True, "sni": False, "ssni": False, "lossless": True}
    else:
        want = dict.fromkeys(("ni", "sni", "ssni", "lossless"), False)
    return g, want


def _mimo_sweep(seeds):
    wrong = []
    for seed in seeds:
        g, want = mimo_modal(seed)
        for prop in ("ni", "sni", "ssni", "lossless"):
            v = certify_spectral(g, prop).verdict
            if not consistent(v, want[prop]):
                wrong.append((seed, prop, v))
    return wrong


@pytest.mark.parametrize("seed", [19, 45, 49, 59, 127])
def test_mimo_wide_frequency_range_no_false_verdict(seed):
    """Poles decades apart: a whole-realization Krylov reduction takes slow modes for hidden
    ones (then 'unstable hidden mode'); a direction of H that is tiny at the centre frequency is
    not a normal-rank deficiency."""
    assert _mimo_sweep([seed]) == []


@pytest.mark.slow
def test_mimo_generated_systems_agree_with_construction():
    assert _mimo_sweep(range(80)) == []


# ------------------------------------------------------------ hidden modes of exact data
@pytest.mark.parametrize("eps,want", [(F(408, 10**14), "fails"), (F(-408, 10**14), "holds")])
def test_cancelled_factor_of_exact_data_judged_exactly(eps, want):
    """(s - eps) cancels in (s - eps)/((s - eps)(s + 1)): internally a pole at eps; the
    tolerance of a float reduction cannot tell +4e-12 from 0, the exact gcd can."""
    num, den = [1, -eps], [1, 1 - eps, -eps]
    assert cert((num, den), "ni").verdict == want
    assert cert((num, den), "ni", realization="transfer").verdict == "holds"


@pytest.mark.parametrize("seed", [0, 11, 25])
def test_unreduced_hidden_unstable_mode_of_float_realization_fails(seed):
    """A mode at +0.5 that is uncontrollable by design (up to the rounding of the similarity) and
    that the tolerance-based reduction keeps: whether the exact analysis of the binary64 data
    cancels it or not, the realization is not NI."""
    rng = np.random.default_rng(seed)
    ws = 10 ** rng.uniform(-2, 3, 6)
    A = sla.block_diag(*[np.array([[0, w], [-w, -0.02 * w]]) for w in ws], np.array([[0.5]]))
    n = A.shape[0]
    B, C = np.zeros((n, 1)), np.zeros((1, n))
    for i, w in enumerate(ws):
        B[2 * i + 1, 0] = C[0, 2 * i] = np.sqrt(w)
    C[0, -1] = 1.0
    T = rng.standard_normal((n, n))
    g = LTISystem(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, np.zeros((1, 1)))
    assert certify_spectral(g, "ni").verdict == "fails"


def test_hidden_mode_slightly_right_of_the_axis_is_not_stable():
    """2x2 NI plant with an uncontrollable mode at +1e-10 (above the rounding of the eigenvalues,
    below the reduction's tolerance): the internal realization is not NI; never 'holds'."""
    A = np.diag([-1.0, -2.0, 1e-10])
    B = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    C = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    g = LTISystem(A, B, C, np.zeros((2, 2)))
    assert certify_spectral(g, "ni").verdict != "holds"
    assert certify_spectral(g, "ni", realization="transfer").verdict == "holds"


# ------------------------------------------------- regressions against the exact-truth generators
def _generated_case(seed, cls, prop=None):
    from generators import random_case

    return random_case(seed, cls, prop, max_order=20 if prop else 30)


def _verdict(case):
    return certify_spectral(as_system(case.system(), square=True), case.prop).verdict


def _double_axis_pole_mimo(w):
    """2x2 ``psi psi^T / (s^2 + w^2)^2 + D`` (companion block, dyadic data): a double pole on the
    axis, whose float eigenvalues split by ~sqrt(eps) w to both sides of it."""
    psi = np.array([0.71875, 0.75390625])
    A = np.array(
        [[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-(w**4), 0.0, -2 * w * w, 0.0]]
    )
    B = np.zeros((4, 2))
    B[3] = psi
    C = np.zeros((2, 4))
    C[:, 0] = psi
    return LTISystem(A, B, C, np.array([[1.0, 0.0767], [0.0767, -0.625]]))


@pytest.mark.parametrize("w", [0.845215, 15.2383, 0.0657654])
@pytest.mark.parametrize("prop", ["ni", "sni", "ssni", "lossless"])
def test_double_axis_pole_fails_whichever_side_of_the_axis(w, prop):
    """Eigenvalues +-delta + j w0 (delta ~ 1e-8 w0, 'near' the axis): a Jordan block on the axis,
    or a pole in Re s > 0, or nearly defective poles left of it with huge residues of both signs:
    not NI either way, so 'fails' (not 'inconclusive') with the pole as witness."""
    g = _double_axis_pole_mimo(w)
    ev = np.linalg.eigvals(g.A)
    assert np.max(np.abs(ev.real) / np.abs(ev)) > 1e3 * np.finfo(float).eps  # not taken as on the axis
    c = certify_spectral(g, prop)
    assert c.verdict == "fails", c.explain()
    assert abs(complex(c.witness["pole"]).imag - w) < 1e-6 * w


def test_generated_double_axis_pole_case_fails():
    """The case hypothesis found (seed 12167, 2x2 axis2, n = 4)."""
    case = _generated_case(12167, "mimo", "ni")
    assert not case.truth and _verdict(case) == "fails"


@pytest.mark.parametrize("rel", [1e-11, 1e-12])
def test_lightly_damped_psd_mode_near_axis_is_not_refuted(rel):
    """A mode rel * w0 left of the axis with a PSD residue is NI: the near-axis refutation must
    not fire ('holds' or 'inconclusive', never 'fails')."""
    w0 = 2.0
    A = np.array([[-rel * w0, w0], [-w0, -rel * w0]])
    B = np.array([[0.0, 0.0], [1.0, 0.5]])
    C = np.array([[1.0, 0.0], [0.5, 0.0]])
    g = LTISystem(A, B, C, np.zeros((2, 2)))
    for prop in ("ni", "lossless"):
        assert certify_spectral(g, prop).verdict != "fails"


def test_near_axis_pair_with_positive_mean_real_part_fails():
    """Poles 1e-10 w0 right of the axis, spread apart by a nilpotent coupling: the mean real part
    of the cluster (well conditioned) is clearly positive."""
    w0, a = 3.0, 3e-10
    A = sla.block_diag(np.array([[a, w0], [-w0, a]]), np.array([[a, w0], [-w0, a]]))
    A[0:2, 2:4] = np.eye(2)
    B = np.array([[0.0], [0.0], [0.0], [1.0]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    c = certify_spectral(LTISystem(A, B, C, np.zeros((1, 1))), "ni")
    assert c.verdict == "fails", c.explain()


@pytest.mark.parametrize("seed, cls", [(1001450, "hidden"), (943, "hidden")])
def test_hidden_mode_of_companion_realization_judged_on_its_modulus(seed, cls):
    """Order-25 float companion realizations with a hidden mode (+3.17, resp. stable): the
    reduction's tolerance rtol ||A|| (||A|| ~ 1e20) took +3.17 for 'Re <= 0' (a gross false
    'holds'); the eigenvalues of the realization given are now judged relative to their modulus
    and the order-25 realization is analysed exactly."""
    from generators import judge

    case = _generated_case(seed, cls)
    assert case.order > 24
    assert judge(case, _verdict(case), "spectral") == "correct"


@pytest.mark.parametrize("seed, cls", [(1356, "freq_touch"), (1001107, "freq_dip"), (403, "freq_ssni_edge")])
def test_float_siso_realization_above_order_24_never_false_holds(seed, cls):
    """Orders 27-30: a touch or a dip of relative depth ~1e-15 that float evaluation cannot see."""
    case = _generated_case(seed, cls)
    assert not case.truth and case.order > 24
    assert _verdict(case) != "holds"


@pytest.mark.parametrize("seed", [1001164, 1001428, 1000333])
def test_mimo_tiny_unstable_mode_never_holds(seed):
    """A hidden real mode at +1e-13 w (modulus within rounding of the origin) or a pair 1.4e-13
    |z| right of the axis: the characteristic polynomial of the binary64 A locates it exactly."""
    case = _generated_case(seed, "mimo")
    assert not case.truth
    assert _verdict(case) != "holds"


@pytest.mark.parametrize("seed", [861, 1127, 1000752])
def test_lossless_with_hidden_axis_pair_and_damped_poles_fails(seed):
    """Float tf data whose exact binary64 value moves a cancelled axis pair: whatever it does, a
    damped pole is clearly off the axis, so the system is not lossless."""
    case = _generated_case(seed, "hidden")
    assert case.prop == "lossless" and not case.truth
    assert _verdict(case) == "fails"


@pytest.mark.parametrize("seed, cls", [(1158, "freq_pos"), (1001327, "freq_pos"), (768, "freq_ssni_edge")])
def test_float_tf_within_tolerance_decided_on_exact_binary64_values(seed, cls):
    """SSNI limits (or H near w = 0) within the float tolerance of zero but positive on the exact
    binary64 values of the coefficients: decided exactly, not 'inconclusive'."""
    case = _generated_case(seed, cls)
    assert case.truth and case.margin > 1e-8
    assert _verdict(case) == "holds"


@pytest.mark.parametrize("seed", [31000583, 31000670])
def test_near_double_axis_pole_with_cancelling_residues_is_not_certified(seed):
    """Two axis pole pairs 1e-9..1e-8 apart (``k / ((s^2 + w1^2)(s^2 + w2^2))``, float data): the
    cluster's summed residue is small and PSD, the individual residues are huge and of both
    signs. A repeated pole and distinct poles give opposite readings, so never 'holds'."""
    case = _generated_case(seed, "axis")
    assert not case.truth
    cert = certify_spectral(as_system(case.system(), square=True), case.prop)
    assert cert.verdict != "holds", cert.explain()
    assert ni.certify(case.system(), case.prop).verdict == "fails"


def test_auto_decides_a_high_order_siso_model_exactly_when_the_numerical_methods_cannot():
    """Order 25, a pole 1.2e-4 |z| left of the axis whose rounding estimate reaches the axis:
    spectral and LMI are undecided; auto falls back to the exact rational method (NI holds)."""
    case = _generated_case(31001199, "wide")
    assert case.truth and case.order > 20  # above the order auto hands to the exact method first
    assert _verdict(case) == "inconclusive"
    cert = ni.certify(case.system(), case.prop)
    assert cert.verdict == "holds", cert.explain()
    assert "exact rational method did" in cert.reasons[0]
