"""Property-based tests of ``certify(..., method="auto")``.

Systems NI by construction must certify ("holds" at least 99 %, never "fails"); systems broken
on purpose must never "hold". Ground truth for the broken ones is a frequency at which the
violation is evaluated directly with numpy (an explicit witness), not nisynth's answer.
"""

import numpy as np
import pytest
from catalogue import modes
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import nisynth as ni

pos = st.floats(0.05, 20.0)


@st.composite
def siso_sni(draw):
    """sum d_i/(s + a_i) + sum b_i/(s^2 + c_i s + w_i^2): every term has Im < 0 on w > 0."""
    n1, n2 = draw(st.integers(0, 2)), draw(st.integers(0, 2))
    assume(n1 + n2 > 0)
    num, den = np.array([0.0]), np.array([1.0])
    terms = []
    for _ in range(n1):
        d, a = draw(pos), draw(pos)
        terms.append((np.array([d]), np.array([1.0, a])))
    for _ in range(n2):
        b, c, w = draw(pos), draw(st.floats(1e-3, 5.0)), draw(st.floats(0.1, 10.0))
        terms.append((np.array([b]), np.array([1.0, c, w * w])))
    for tn, td in terms:
        num = np.polyadd(np.polymul(num, td), np.polymul(tn, den))
        den = np.polymul(den, td)
    dc = draw(st.floats(-2.0, 2.0))
    num = np.polyadd(num, dc * den)
    return num, den, terms


def _im(num, den, w):
    s = 1j * w
    return (np.polyval(num, s) / np.polyval(den, s)).imag


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(siso_sni())
def test_generated_siso_sni_systems_certify(sys):
    num, den, _ = sys
    for prop in ("ni", "sni"):
        cert = ni.certify((list(num), list(den)), prop)
        assert cert.verdict != "fails", cert.explain()


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(siso_sni(), st.integers(0, 3), st.floats(1.0, 50.0))
def test_negated_residue_never_holds(sys, which, boost):
    num, den, terms = sys
    k = which % len(terms)
    tn, td = terms[k]
    # subtract (1 + boost) times term k: its contribution flips sign and dominates somewhere
    bad_num = np.polysub(num, (1 + boost) * np.polymul(tn, np.polydiv(den, td)[0]))
    w = np.logspace(-3, 3, 4000)
    worst = np.max(_im(bad_num, den, w))
    assume(worst > 1e-6 * max(1.0, np.max(np.abs(_im(num, den, w)))))
    assert ni.certify((list(bad_num), list(den)), "ni").verdict != "holds"


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(siso_sni(), st.floats(0.01, 10.0))
def test_relative_degree_three_term_never_holds(sys, eps):
    num, den, _ = sys
    tn, td = np.array([eps]), np.array([1.0, 3.0, 3.0, 1.0])
    n2 = np.polyadd(np.polymul(num, td), np.polymul(tn, den))
    d2 = np.polymul(den, td)
    w = np.logspace(-3, 4, 6000)
    assume(np.max(_im(n2, d2, w)) > 1e-9)  # a witness frequency exists on the grid
    assert ni.certify((list(n2), list(d2)), "ni").verdict != "holds"


@st.composite
def mimo_sni(draw):
    m = draw(st.integers(2, 3))
    nm = draw(st.integers(1, 3))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    psis = [rng.standard_normal(m) for _ in range(nm)]
    zetas = [draw(st.floats(1e-3, 0.3)) for _ in range(nm)]
    wns = [draw(st.floats(0.2, 10.0)) for _ in range(nm)]
    K = rng.standard_normal((m, m))
    return modes(psis, zetas, wns, extra=(draw(pos), K @ K.T + 0.1 * np.eye(m))), rng


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mimo_sni())
def test_generated_mimo_sni_systems_certify(arg):
    sysm, _ = arg
    cert = ni.certify(sysm, "sni")
    assert cert.verdict != "fails", cert.explain()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mimo_sni(), st.floats(0.05, 1.0))
def test_asymmetric_feedthrough_never_holds(arg, skew):
    (A, B, C, D), _ = arg
    D = np.array(D, float).copy()
    D[0, 1] += skew
    assert ni.certify((A, B, C, D), "ni").verdict != "holds"


def _rate(systems, prop):
    verdicts = [ni.certify(s, prop).verdict for s in systems]
    return verdicts.count("holds") / len(verdicts), verdicts.count("fails")


def test_holds_rate_on_generated_ni_systems():
    """Seeded sample: >= 99 % "holds", zero "fails" (the rate is printed for the record)."""
    rng = np.random.default_rng(2026)
    siso = []
    for _ in range(200):
        terms = [
            (np.array([rng.uniform(0.05, 20)]), np.array([1.0, rng.uniform(0.05, 20)]))
            for _ in range(rng.integers(0, 3))
        ]
        terms += [
            (
                np.array([rng.uniform(0.05, 20)]),
                np.array([1.0, 10 ** rng.uniform(-3, 0.7), rng.uniform(0.1, 10) ** 2]),
            )
            for _ in range(rng.integers(1, 3))
        ]
        num, den = np.array([0.0]), np.array([1.0])
        for tn, td in terms:
            num = np.polyadd(np.polymul(num, td), np.polymul(tn, den))
            den = np.polymul(den, td)
        siso.append((list(num), list(den)))
    mimo = []
    for _ in range(20):
        m = int(rng.integers(2, 4))
        nm = int(rng.integers(1, 4))
        K = rng.standard_normal((m, m))
        mimo.append(
            modes(
                [rng.standard_normal(m) for _ in range(nm)],
                10 ** rng.uniform(-3, -0.5, nm),
                rng.uniform(0.2, 10, nm),
                extra=(rng.uniform(0.1, 5), K @ K.T + 0.1 * np.eye(m)),
            )
        )
    r_siso, f_siso = _rate(siso, "sni")
    r_mimo, f_mimo = _rate(mimo, "sni")
    print(f"holds rate: SISO {r_siso:.3f} (200 systems), MIMO {r_mimo:.3f} (20 systems)")
    assert f_siso == 0 and f_mimo == 0
    assert r_siso >= 0.99 and r_mimo >= 0.99


@pytest.mark.parametrize("prop", ["ni", "sni"])
def test_reference_controller_holds_by_all_three_methods(prop):
    C = ni.tf([1, 1, 1], [2, 7, 17, 17, 5])
    for method in ("exact", "lmi", "spectral", "auto"):
        cert = ni.certify(C, prop, method)
        assert cert.holds, cert.explain()


def test_relative_degree_three_fails_with_a_witness_that_reevaluates():
    cert = ni.certify(([1], [1, 3, 3, 1]), "ni")
    assert cert.verdict == "fails"
    w = float(cert.witness["violation"]["omega"])
    assert w > 3**0.5
    g = ni.freqresp(([1], [1, 3, 3, 1]), [w])[0, 0, 0]
    assert g.imag > 0
