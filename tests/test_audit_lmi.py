"""Adversarial regression tests of the LMI certifier (nisynth.certify.lmi).

Ground truth comes from the construction of each system, never from the code under test:
sums of NI modes (``R_i >= 0`` over lightly damped or lossless second-order terms,
first-order terms ``R/(s+a)``, free-body terms ``R/s`` and ``R_0/s^2``, ``D = D^T``) are NI;
they are broken on purpose (a negated residue, an asymmetric ``D``, a relative-degree-three
term, a right-half-plane pole) and a broken system is only used when its violation is
confirmed by direct evaluation of ``H(w) = j[G(jw) - G(jw)^*]`` with a clear margin, or is
exact (a nonzero ``D - D^T``, an eigenvalue of ``A`` in the open right half plane by
construction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg as sla

from nisynth.certify.lmi import certify_lmi
from nisynth.lti import as_system, freqresp

# ------------------------------------------------------------------ the instance
LOSSLESS_HURWITZ = (
    [61550605852232.31, 125513632739.578, 63637867.49470007],
    [1, 0.002039194107055664, 3.174227458657697e-06, 4.3645200786812666e-09, 2.16426876420428e-12],
)


def test_hurwitz_system_is_never_lossless():
    sys = as_system(LOSSLESS_HURWITZ)
    assert np.max(np.roots(LOSSLESS_HURWITZ[1]).real) < 0  # every pole in the open LHP
    cert = certify_lmi(sys, "lossless")
    assert cert.verdict == "fails", cert.explain()
    # the witness is a pole off the imaginary axis
    assert "pole" in cert.witness
    p = complex(cert.witness["pole"])
    assert np.min(np.abs(np.roots(LOSSLESS_HURWITZ[1]) - p)) < 1e-6 * abs(p)
    assert p.real < 0


def test_hurwitz_instance_ni_and_sni_are_decided():
    # G = sum of modes with poles near 1e-3 rad/s and a gain of 1e13: the scale-free
    # formulation decides it (H(w) >= 0 is checked on a grid below, independently)
    sys = as_system(LOSSLESS_HURWITZ)
    w = np.logspace(-6, 0, 2000)
    G = freqresp(sys, w)
    h = -2 * G[:, 0, 0].imag
    truth_ni = bool(np.min(h) > 0)
    for prop in ("ni", "sni"):
        cert = certify_lmi(sys, prop)
        assert cert.verdict != ("fails" if truth_ni else "holds"), cert.explain()


def _scaled_ref(a: float, g: float):
    # g C(s/a), C the reference controller (NI and SNI, not SSNI, not lossless)
    num = g * np.array([1.0, 1.0, 1.0]) * a ** -np.arange(2, -1, -1.0)
    den = np.array([2.0, 7.0, 17.0, 17.0, 5.0]) * a ** -np.arange(4, -1, -1.0)
    return num, den


@pytest.mark.parametrize("a,g", [(1e-3, 1e13), (1e6, 1e-5), (1e5, 1e8), (3e-3, 1e-6)])
def test_frequency_and_gain_scaling_do_not_change_the_verdict(a, g):
    # NI, SNI and lossless are invariant under s -> s/a and G -> g G (H(w) -> g H(w/a))
    sys = as_system(_scaled_ref(a, g))
    assert certify_lmi(sys, "ni").verdict == "holds"
    assert certify_lmi(sys, "sni").verdict == "holds"
    assert certify_lmi(sys, "ssni").verdict == "fails"
    loss = certify_lmi(sys, "lossless")
    assert loss.verdict == "fails"
    assert np.min(np.abs(np.roots(_scaled_ref(a, g)[1]) - complex(loss.witness["pole"]))) < 1e-6 * a


def _two_by_two():
    """G = R1/(s+1) + R2/(s+3) with R1, R2 >= 0 (NI, SNI), D = D^T."""
    A = np.diag([-1.0, -1.0, -3.0])
    B = np.array([[1.0, 0.5], [0.0, 1.0], [1.0, -1.0]])
    return A, B, B.T.copy(), np.array([[0.5, 0.2], [0.2, 1.0]])


def test_two_by_two_base_case_holds():
    sys = as_system(_two_by_two())
    assert certify_lmi(sys, "ni").verdict == "holds"
    assert certify_lmi(sys, "sni").verdict == "holds"


@pytest.mark.parametrize("rel", [1e-12, 1e-10, 1e-9])
def test_asymmetric_feedthrough_below_tolerance_never_holds(rel):
    A, B, C, D = _two_by_two()
    D = D + rel * np.linalg.norm(D, 2) * np.array([[0.0, 1.0], [-1.0, 0.0]])
    assert np.max(np.abs(D - D.T)) > 0  # not NI: H(w) -> j(D - D^T) as w -> inf
    for prop in ("ni", "sni", "lossless"):
        assert certify_lmi(as_system((A, B, C, D)), prop).verdict != "holds"


def _lossless_pair(zeta2: float, rotate: bool):
    """psi psi^T/(s^2 + 1) + phi phi^T/(s^2 + 2 zeta2 w s + w^2), w = 3 (2 x 2)."""
    parts = [_mode2(np.array([1.0, 0.5]), 0.0, 1.0), _mode2(np.array([-0.3, 1.0]) * 3, zeta2, 3.0)]
    A, B, C, D = _stack(parts, np.zeros((2, 2)))
    if rotate:
        Q = np.linalg.qr(np.random.default_rng(7).standard_normal((4, 4)))[0]
        A, B, C = Q.T @ A @ Q, Q.T @ B, C @ Q
    return A, B, C, D


def test_lossless_modes_hold():
    sys = as_system(_lossless_pair(0.0, rotate=False))
    assert certify_lmi(sys, "ni").verdict == "holds"
    assert certify_lmi(sys, "lossless").verdict == "holds"
    assert certify_lmi(sys, "sni").verdict == "fails"


@pytest.mark.parametrize("rotate", [False, True])
def test_right_half_plane_pole_at_1e12_relative_never_holds(rotate):
    sys = as_system(_lossless_pair(-1e-12, rotate))  # poles 3 (1e-12 +- j): open RHP
    for prop in ("ni", "sni", "lossless"):
        cert = certify_lmi(sys, prop)
        assert cert.verdict != "holds", cert.explain()
        if cert.verdict == "fails" and "pole" in cert.witness:
            assert complex(cert.witness["pole"]).real >= 0


def test_non_semisimple_axis_pole_fails_with_the_pole():
    # 1/(s^2 + 1)^2: a double pole at +-j (a Jordan block): not NI
    sys = as_system(([1.0], [1.0, 0.0, 2.0, 0.0, 1.0]))
    for prop in ("ni", "lossless", "sni"):
        cert = certify_lmi(sys, prop)
        assert cert.verdict == "fails", cert.explain()
        assert abs(complex(cert.witness["pole"]) - 1j) < 1e-6


def test_triple_pole_at_the_origin_fails_with_the_pole():
    cert = certify_lmi(as_system(([1.0], [1.0, 0.0, 0.0, 0.0])), "ni")
    assert cert.verdict == "fails"
    assert complex(cert.witness["pole"]) == 0


def test_slow_pole_ni_uses_the_nonsingular_lemma():
    # poles 1e-7, 1 and 2: sum of R_i/(s + a_i) with R_i >= 0 (NI and SNI)
    A = np.diag([-1e-7, -1.0, -2.0])
    B = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    sys = as_system((A, B, B.T.copy(), np.zeros((2, 2))))
    assert certify_lmi(sys, "ni").verdict == "holds"
    assert certify_lmi(sys, "sni").verdict == "holds"


# ------------------------------------------------------------------ generated systems
def _mode2(psi: np.ndarray, zeta: float, wn: float):
    """psi psi^T / (s^2 + 2 zeta wn s + wn^2)."""
    m = psi.size
    A = np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]])
    B = np.vstack([np.zeros(m), psi])
    C = np.column_stack([psi, np.zeros(m)])
    return A, B, C


def _mode1(L: np.ndarray, a: float):
    """L L^T / (s + a), L of shape (m, k)."""
    k = L.shape[1]
    return -a * np.eye(k), L.T.copy(), L.copy()


def _cube(psi: np.ndarray, a: float):
    """psi psi^T / (s + a)^3 (relative degree three)."""
    m = psi.size
    A = np.array([[-a, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, -a]])
    B = np.vstack([np.zeros(m), np.zeros(m), psi])
    C = np.column_stack([psi, np.zeros(m), np.zeros(m)])
    return A, B, C


def _stack(parts, D):
    A = sla.block_diag(*[p[0] for p in parts])
    B = np.vstack([p[1] for p in parts])
    C = np.hstack([p[2] for p in parts])
    return A, B, C, D


@dataclass
class Case:
    """A generated system with its truth (None: not asserted)."""

    name: str
    sys: tuple
    ni: bool | None
    sni: bool | None
    lossless: bool | None


def _h_min_rel(sys, w):
    G = freqresp(as_system(sys), w)
    H = 1j * (G - np.conj(np.swapaxes(G, 1, 2)))
    lam = np.array([np.linalg.eigvalsh(0.5 * (h + h.conj().T))[0] for h in H])
    ref = np.array([np.linalg.norm(g, 2) for g in G])
    return lam / np.maximum(ref, 1e-300)


def make_case(seed: int) -> Case | None:
    """A random NI system (sum of modes), possibly broken on purpose.

    Returns None when a broken system's violation cannot be confirmed with a clear margin.
    """
    rng = np.random.default_rng(seed)
    m = int(rng.choice([2, 3]))
    kind = ["light", "lossless", "first", "free", "mixed"][seed % 5]
    center = 10 ** rng.uniform(-3, 6)
    spread = 10 ** rng.uniform(0, 3 if seed % 3 else 0.5)
    lo, hi = max(1e-3, center / spread), min(1e6, center * spread)
    wn = lambda: float(np.exp(rng.uniform(np.log(lo), np.log(hi))))  # noqa: E731
    gain = 10 ** rng.uniform(-3, 3)
    parts, stable, lossless, ranks = [], True, True, []
    n_terms = int(rng.integers(2, 5))
    for i in range(n_terms):
        t = kind if kind != "mixed" else ["light", "lossless", "first", "free"][int(rng.integers(4))]
        if t == "first" or (t == "free" and i > 0 and rng.random() < 0.5):
            k = int(rng.integers(1, m + 1))
            L = gain * rng.standard_normal((m, k))
            a = wn()
            parts.append(_mode1(L, a) if t == "first" else _mode1(L, 0.0))
            lossless = False
            stable = stable and t == "first"
            ranks.append(L)
        elif t == "free":
            psi = gain * rng.standard_normal(m)
            A = np.array([[0.0, 1.0], [0.0, 0.0]])
            parts.append((A, np.vstack([np.zeros(m), psi]), np.column_stack([psi, np.zeros(m)])))
            lossless, stable = False, False
            ranks.append(psi[:, None])
        else:
            w0 = wn()
            zeta = 0.0 if t == "lossless" else float(10 ** rng.uniform(-3, -0.5))
            psi = gain * w0 * rng.standard_normal(m)
            parts.append(_mode2(psi, zeta, w0))
            if zeta > 0:
                lossless = False
            else:
                stable = False
            ranks.append(psi[:, None])
    if rng.random() < 0.4:
        S = gain * rng.standard_normal((m, m))
        D = S + S.T
    else:
        D = np.zeros((m, m))
    spans = np.linalg.matrix_rank(np.hstack(ranks)) == m
    sni = stable and spans
    breaker = ["none", "none", "negate", "asym", "cube", "rhp"][(seed // 5) % 6]
    ni = True
    if breaker == "negate":
        j = int(rng.integers(len(parts)))
        Aj, Bj, Cj = parts[j]
        parts[j] = (Aj, Bj, -Cj)
        ni = None  # confirmed below
    elif breaker == "asym":
        E = rng.standard_normal((m, m))
        D = D + 1e-9 * max(1.0, float(np.linalg.norm(D, 2)), gain) * (E - E.T)
        ni = False
    elif breaker == "cube":
        psi = gain * rng.standard_normal(m)
        parts.append(_cube(psi * wn() ** 1.5, wn()))
        ni = None
    elif breaker == "rhp":
        w0 = wn()
        psi = gain * w0 * rng.standard_normal(m)
        A, B, C = _mode2(psi, -1e-12, w0)  # poles w0 (1e-12 +- j): open RHP by construction
        parts.append((A, B, C))
        ni = False
    sysm = _stack(parts, D)
    if rng.random() < 0.5:
        Q = np.linalg.qr(rng.standard_normal(sysm[0].shape))[0]
        A, B, C, D = sysm
        sysm = (Q.T @ A @ Q, Q.T @ B, C @ Q, D)
    if ni is None:
        # confirm the violation by direct evaluation with a clear margin
        w = np.logspace(-4, 7, 3000)
        poles = np.abs(np.linalg.eigvals(sysm[0]))
        w = w[np.min(np.abs(w[:, None] - poles[None]) / w[:, None], axis=1) > 1e-6]
        if np.min(_h_min_rel(sysm, w)) < -1e-6:
            ni = False
        else:
            return None
    if not ni:
        return Case(f"{kind}-{breaker}-{seed}", sysm, False, False, False)
    return Case(f"{kind}-{breaker}-{seed}", sysm, True, sni, lossless)


def cases(count: int, start: int = 0, maker=make_case) -> list[Case]:
    out = []
    seed = start
    while len(out) < count:
        c = maker(seed)
        seed += 1
        if c is not None:
            out.append(c)
    return out


def make_tf_case(seed: int) -> Case | None:
    """A SISO transfer function (companion-form realization), sum of NI modes, possibly broken."""
    rng = np.random.default_rng(seed)
    center = 10 ** rng.uniform(-3, 6)
    spread = 10 ** rng.uniform(0, 1.5)
    gain = 10 ** rng.uniform(-6, 13)
    terms = []
    lossless, stable = True, True
    for _ in range(int(rng.integers(1, 4))):
        w0 = center * spread ** rng.uniform(-1, 1)
        t = ["light", "lossless", "first"][int(rng.integers(3))]
        r = gain * rng.uniform(0.2, 2.0)
        if t == "first":
            terms.append(([r * w0], [1.0, w0]))
            lossless = False
        else:
            zeta = 0.0 if t == "lossless" else float(10 ** rng.uniform(-3, -0.5))
            terms.append(([r * w0 * w0], [1.0, 2 * zeta * w0, w0 * w0]))
            lossless = lossless and zeta == 0
            stable = stable and zeta > 0
    breaker = ["none", "none", "negate", "cube", "rhp"][(seed // 3) % 5]
    if breaker == "negate":
        k = int(rng.integers(len(terms)))
        terms[k] = ([-c for c in terms[k][0]], terms[k][1])
    elif breaker == "cube":
        a = center * spread ** rng.uniform(-1, 1)
        terms.append(([gain * a**3 * rng.uniform(0.5, 2)], np.poly([-a, -a, -a]).tolist()))
    elif breaker == "rhp":
        w0 = center
        terms.append(([gain * w0 * w0], [1.0, -2e-12 * w0, w0 * w0]))
    num, den = np.zeros(1), np.ones(1)
    for nu, de in terms:
        num = np.polyadd(np.polymul(num, de), np.polymul(nu, den))
        den = np.polymul(den, de)
    sysm = (num, den)
    if breaker in ("negate", "cube"):
        w = np.logspace(np.log10(center) - 5, np.log10(center) + 5, 3000)
        poles = np.abs(np.roots(den))
        w = w[np.min(np.abs(w[:, None] - poles[None]) / w[:, None], axis=1) > 1e-6]
        if not np.min(_h_min_rel(sysm, w)) < -1e-6:
            return None
    if breaker != "none":
        return Case(f"tf-{breaker}-{seed}", sysm, False, False, False)
    return Case(f"tf-{breaker}-{seed}", sysm, True, stable, lossless)


def _judge(case: Case, prop: str, verdict: str) -> str | None:
    truth = getattr(case, prop)
    if truth is None or verdict == "inconclusive":
        return None
    if truth is True and verdict == "fails":
        return "false fails"
    if truth is False and verdict == "holds":
        return "false holds"
    return None


def _misclassified(generated) -> list:
    """Every (case, property) on which the LMI verdict contradicts the construction."""
    bad = []
    for case in generated:
        for prop in ("ni", "sni", "lossless"):
            cert = certify_lmi(as_system(case.sys), prop)
            err = _judge(case, prop, cert.verdict)
            if err:
                bad.append((case.name, prop, err, cert.reasons[-1] if cert.reasons else ""))
    return bad


@pytest.mark.slow
@pytest.mark.parametrize("block", range(4))
def test_generated_systems_never_misclassified(block):
    bad = _misclassified(cases(40, start=1000 * block))
    assert not bad, bad


@pytest.mark.parametrize("seed", [9, 129])
def test_free_body_with_lossless_mode_holds(seed):
    # R/s, 1/s^2 and lossless terms: the axis eigenvectors give the face of the lemma
    case = make_case(seed)
    assert case.ni is True
    assert certify_lmi(as_system(case.sys), "ni").verdict == "holds"


@pytest.mark.parametrize("seed", [40, 70, 112])
def test_violation_is_found_at_resonance_or_high_frequency(seed):
    case = make_case(seed)
    assert case.ni is False
    cert = certify_lmi(as_system(case.sys), "ni")
    assert cert.verdict == "fails", cert.explain()
    if "omega" in cert.witness:
        w = cert.witness["omega"]
        assert np.min(_h_min_rel(case.sys, np.array([w]))) < 0


@pytest.mark.slow
def test_generated_transfer_functions_never_misclassified():
    bad = _misclassified(cases(60, maker=make_tf_case))
    assert not bad, bad


def test_spurious_hidden_mode_is_not_a_witness():
    # stiff lossless modes: the minimal-realization staircase reports a hidden mode in the
    # right half plane that is not an eigenvalue of A (every eigenvalue is on the axis)
    case = make_case(3001)
    assert case.ni is True
    A = np.asarray(case.sys[0])
    assert np.max(np.abs(np.linalg.eigvals(A).real)) < 1e-6 * np.linalg.norm(A, 2)
    assert certify_lmi(as_system(case.sys), "ni").verdict != "fails"


def test_hidden_stable_mode_rounding_in_cb_is_not_a_violation():
    # relative degree two (CB = 0 exactly in the model) plus an unobservable stable mode: the
    # reduced realization carries CB ~ 1e-15 of rounding, which is not a negative eigenvalue
    A, B, C, D = _lossless_pair(0.05, rotate=False)
    A = sla.block_diag(A, -np.eye(1))
    B = np.vstack([B, np.array([[1.0, 2.0]])])
    C = np.hstack([C, np.zeros((2, 1))])
    Q = np.linalg.qr(np.random.default_rng(11).standard_normal((5, 5)))[0]
    A, B, C = Q.T @ A @ Q, Q.T @ B, C @ Q
    for prop in ("ni", "sni"):
        cert = certify_lmi(as_system((A, B, C, D)), prop)
        assert cert.verdict != "fails", cert.explain()


#: H(w) touches zero near w = 0.013 and dips below it by ~1e-22 (relative) for these binary64
#: coefficients (exact rational truth: not NI)
TOUCH_DIP = (
    [5.47362358453546, 1.7522944175351205, 6.7928200521619715],
    [1.0, 14.458235010504723, 3.3879037411453545, 13.1333068700187],
)


def test_siso_touch_below_rounding_is_not_claimed():
    from nisynth.certify.exact import certify_exact

    sys = as_system(TOUCH_DIP)
    truth = certify_exact(sys, "ni").verdict  # rational arithmetic on the given floats
    cert = certify_lmi(sys, "ni")
    assert truth == "fails"
    assert cert.verdict != "holds", cert.explain()


# ------------------------------------------------- regressions from the truth audit
def _truth_case(seed, cls, prop, max_order):
    """A seeded case of the independent truth harness (``tests/generators.py``)."""
    from generators import random_case

    return random_case(seed, cls, prop, max_order=max_order)


@pytest.mark.parametrize("seed, cls", [(13, "freq_pos"), (1, "wide")])
def test_ill_conditioned_realization_is_certified_in_balanced_coordinates(seed, cls):
    # NI with a clear margin, but the witness of the companion realization is huge in a few
    # directions (Hankel singular values over 6 decades): the LMI solved in a balanced
    # realization and re-verified gives the certificate
    for prop in ("ni", "sni"):
        case = _truth_case(seed, cls, prop, 8)
        assert case.truth is True and case.margin > 1e-4
        cert = certify_lmi(case.system(), prop)
        assert cert.verdict == "holds", cert.explain()
        assert any("balanced realization" in r for r in cert.reasons)


def test_balanced_verification_bounds_the_similarity_error():
    from nisynth.certify.lmi_similarity import similarity_error

    rng = np.random.default_rng(5)
    A = rng.standard_normal((4, 4)) - 4 * np.eye(4)
    B, C = rng.standard_normal((4, 1)), rng.standard_normal((1, 4))
    T = rng.standard_normal((4, 4)) @ np.diag([1.0, 10.0, 100.0, 1e3])
    Ab, Bb, Cb = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
    eta = similarity_error(A, B, C, T, Ab, Bb, Cb)
    # exact similarity transform in rational arithmetic
    from flint import fmpq, fmpq_mat

    def q(M):
        return fmpq_mat(M.shape[0], M.shape[1], [fmpq(*float(x).as_integer_ratio()) for x in M.ravel()])

    Ti = q(T).inv()
    exact = [Ti * q(A) * q(T), Ti * q(B), q(C) * q(T)]
    for E, F in zip(exact, (Ab, Bb, Cb)):
        D = np.array([[float(E[i, j]) for j in range(E.ncols())] for i in range(E.nrows())]) - F
        assert np.linalg.norm(D, 2) <= eta
    assert eta < 1e-9


def test_face_inconsistent_only_at_the_rank_threshold_is_not_a_refutation():
    # wide modal sum (NI, margin 1e-3): the face equalities look inconsistent with the
    # relative rank threshold 1e-10, not with near-dependent equalities kept
    case = _truth_case(450, "wide", None, 12)
    assert case.truth is True and case.margin > 1e-4
    assert certify_lmi(case.system(), case.prop).verdict != "fails"


def test_sni_rank_drop_to_working_precision_is_not_a_refutation():
    # H(w) nearly touches zero (relative sigma_min 1e-9) but the exact truth is SNI
    case = _truth_case(97, "freq_gap", None, 12)
    assert case.prop == "sni" and case.truth is True
    assert certify_lmi(case.system(), "sni").verdict != "fails"


def test_ssni_cb_zero_only_in_the_floating_point_realization_is_not_a_refutation():
    # transfer-function data with a leading numerator coefficient 1e-15 relative: the
    # realization has CB = 0 exactly, the model does not (exact truth: SSNI)
    case = _truth_case(1343, "freq_gap", None, 12)
    assert case.prop == "ssni" and case.truth is True
    assert certify_lmi(case.system(), "ssni").verdict != "fails"


def test_near_non_minimal_relative_degree_two_is_certified_exactly():
    # relative degree two (CB = 0 exactly) with a nearly unobservable slow mode (Hankel
    # singular values 0.47 ... 2.5e-7): the reduced margin is ~1e-9 of ||Y||; the balanced
    # witness is moved to an exact face point and checked in rational arithmetic
    for prop in ("ni", "sni"):
        case = _truth_case(0, "freq_ssni_edge", prop, 8)
        assert case.truth is True and case.margin > 0.1
        cert = certify_lmi(case.system(), prop)
        assert cert.verdict == "holds", cert.explain()


def test_exact_witness_check_rejects_a_non_ni_system():
    from flint import fmpq_mat

    from nisynth.certify.lmi import balanced_witness, y_face
    from nisynth.certify.lmi_balanced import exact_psd, exact_y_witness

    assert exact_psd(fmpq_mat(2, 2, [1, 1, 1, 1]), False) is True
    assert exact_psd(fmpq_mat(2, 2, [1, 1, 1, 1]), True) is False
    assert exact_psd(fmpq_mat(2, 2, [0, 1, 1, 0]), False) is False
    # 1/(s+1) + 1/(s^2 + 0.2 s + 4): NI; with the residue of the mode negated: not NI
    A = sla.block_diag(np.array([[-1.0]]), np.array([[0.0, 1.0], [-4.0, -0.2]]))
    B = np.array([[1.0], [0.0], [1.0]])
    C = np.array([[1.0, 1.0, 0.0]])
    tol = 1e-9 * 4
    Y, V, info = balanced_witness(A, B, C, tol, U0=y_face(A, B, C, tol).U0)
    assert Y is not None
    bd = info["balanced"]
    assert exact_y_witness(A, B, C, bd["T"], bd["Y"], np.zeros((1, 0))) is True
    Cn = np.array([[1.0, -1.0, 0.0]])
    assert exact_y_witness(A, B, Cn, bd["T"], bd["Y"], np.zeros((1, 0))) is False


def test_hidden_mode_right_of_the_axis_is_not_certified():
    # MIMO modal system with a hidden mode at Re = +4e-7 (truth: not NI, margin 6e-9): the
    # minimal realization's witness is not a certificate for the model
    case = _truth_case(373, "mimo", None, 12)
    assert case.prop == "ni" and case.truth is False
    assert certify_lmi(case.system(), "ni").verdict == "fails"
    case = _truth_case(80562, "hidden", "ni", 8)  # SISO, hidden pole at +5e-7
    assert case.truth is False
    cert = certify_lmi(case.system(), "ni")
    assert cert.verdict == "fails" and cert.witness["pole"].real > 0


def test_low_frequency_face_of_a_zero_of_h_over_w_at_the_origin():
    # m(x) has the factor x: lim H(w)/w = C A^-2 B + (.)^T = 0, a face the CB + B^T C^T
    # argument does not see (Q A^-T C^T = 0); imposed, the LMI is decided
    case = _truth_case(28, "freq_ssni_edge", None, 12)
    assert case.prop == "ni" and case.truth is True and case.note.startswith("freq:x")
    cert = certify_lmi(case.system(), "ni")
    assert cert.verdict == "holds", cert.explain()
    assert cert.solver["reduction"].get("low_frequency_face") == 1


def test_shallow_dip_is_refuted_against_the_rounding_of_h():
    # H(w) dips below zero by ~1e-7 relative near w = 1.13: well above the rounding error of
    # evaluating H there, below the relative tolerance 1e-9 x ROOM used before
    case = _truth_case(21256, "freq_dip", "ni", 8)
    assert case.truth is False and case.margin > 1e-8
    cert = certify_lmi(case.system(), "ni")
    assert cert.verdict == "fails", cert.explain()
    assert cert.witness["lambda_min_H"] < 0


# ------------------------------------------------------------------ audit findings (seed 11)
# Three wrong LMI verdicts of `python benchmarks/certify_audit.py --n 1500 --seed 11 --methods lmi`;
# the truth is decided by the generator in exact rational arithmetic (tests/generators.py).
AUDIT_CASES = [
    # a hidden (uncontrollable) mode at +9.76e-14, within rounding of the axis, was dropped
    # by minreal and the minimal part certified: exact says not NI (hidden RHP pole)
    (11000984, "hidden"),
    # poles on the imaginary axis whose residues are real only to rounding (float input):
    # the witness met the axis equalities to a tolerance only
    (11000563, "axis"),
    # rational SSNI input whose float minreal dropped 3 of 12 modes: the failure was the
    # reduced system's, not the model's
    (11000529, "freq_gap"),
]


@pytest.mark.parametrize("seed, cls", AUDIT_CASES)
def test_audit_lmi_findings_are_no_longer_wrong(seed, cls):
    from generators import judge, random_case

    case = random_case(seed, cls, None, max_order=12)
    cert = certify_lmi(as_system(case.system()), case.prop)
    assert judge(case, cert.verdict, "lmi") in ("correct", "inconclusive_ok"), cert.explain()
