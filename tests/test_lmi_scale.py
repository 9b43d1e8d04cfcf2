"""The LMI method at large orders: modal witnesses verified blockwise, accurate residual
bounds, the dense-LMI size guard, and agreement with the spectral method."""

from __future__ import annotations

import sys
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nisynth as ni
import nisynth.certify.lmi  # noqa: F401  (the package exports a function of the same name)
from benchmarks.certify import modal_system as _modal
from nisynth.certify.certificate import Check
from nisynth.certify.lmi_similarity import accurate_product, similarity_error
from nisynth.certify.lmi_tolerances import EPS

lmi = sys.modules["nisynth.certify.lmi"]


def modal_system(n: int, seed: int = 0, flip: bool = False, repeat: bool = False):
    """The two-input modal benchmark system (``benchmarks/certify.py``)."""
    return _modal(n, m=2, seed=seed, flip=flip, repeat=repeat)


def _exact_product(X: np.ndarray, Y: np.ndarray) -> list[list[Fraction]]:
    return [
        [
            sum((Fraction(X[i, k]) * Fraction(Y[k, j]) for k in range(X.shape[1])), Fraction(0))
            for j in range(Y.shape[1])
        ]
        for i in range(X.shape[0])
    ]


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 6),
    st.integers(1, 12),
    st.integers(1, 5),
    st.integers(0, 2**32 - 1),
    st.integers(0, 60),
)
def test_accurate_product_bound_holds_exactly(r, k, c, seed, spread):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((r, k)) * np.exp2(rng.integers(-spread, spread + 1, (r, k)))
    Y = rng.standard_normal((k, c)) * np.exp2(rng.integers(-spread, spread + 1, (k, c)))
    P, E, err = accurate_product(X, Y)
    ex = _exact_product(X, Y)
    for i in range(r):
        for j in range(c):
            gap = abs(ex[i][j] - Fraction(P[i, j]) - Fraction(E[i, j]))
            assert gap <= Fraction(err[i, j]), (i, j, float(gap), err[i, j])


def test_accurate_product_is_far_tighter_than_the_standard_bound():
    rng = np.random.default_rng(3)
    X, Y = rng.standard_normal((300, 300)), rng.standard_normal((300, 300))
    _, _, err = accurate_product(X, Y)
    standard = 302 * EPS * (np.abs(X) @ np.abs(Y))
    assert np.max(err / standard) < 1e-4


def test_similarity_error_bounds_the_exact_distance():
    rng = np.random.default_rng(4)
    n = 6
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 2))
    C = rng.standard_normal((2, n))
    T = rng.standard_normal((n, n))
    Ab, Bb, Cb = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
    eta = similarity_error(A, B, C, T, Ab, Bb, Cb)
    # exact T^-1 A T - Ab via the residual T Ab - A T (Frobenius) bounded below by its
    # 2-norm over ||T||: eta must be at least that
    R = np.array(_exact_product(T, Ab), dtype=object) - np.array(_exact_product(A, T), dtype=object)
    rnorm = float(np.sqrt(sum(float(x) ** 2 for x in R.ravel())))
    assert eta >= rnorm / np.linalg.norm(T, 2) * 0.999
    assert eta < 1e-10


def test_check_stores_python_bools():
    c = Check("x", np.float64(1.0) <= np.float64(2.0), 1.0, 2.0)
    assert c.passed is True
    c = Check("x", np.bool_(False))
    assert c.passed is False
    assert Check("x", None).passed is None


@pytest.mark.parametrize("n", [80, 140])
def test_large_modal_system_holds_with_a_blockwise_verified_witness(n):
    A, B, C, D = modal_system(n)
    cert = ni.certify((A, B, C, D), "ni", "lmi")
    assert cert.verdict == "holds"
    names = {c.name: c for c in cert.checks}
    assert names["every modal block NI (re-verified)"].passed is True
    assert names["modal blocks within tolerance"].passed is True
    # the witness satisfies the Y-lemma on the given data
    Y = cert.witness["Y"]
    assert np.linalg.eigvalsh(Y)[0] > 0
    assert np.linalg.norm(B + A @ Y @ C.T) <= 1e-8 * np.linalg.norm(B)
    assert np.linalg.eigvalsh(A @ Y + Y @ A.T)[-1] <= 1e-8 * np.linalg.norm(A @ Y)


def test_large_system_with_a_negative_residue_fails_with_a_verified_frequency():
    A, B, C, D = modal_system(140, flip=True)
    cert = ni.certify((A, B, C, D), "ni", "lmi")
    assert cert.verdict == "fails"
    w = cert.witness_frequency()
    G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D
    assert np.linalg.eigvalsh(1j * (G - G.conj().T))[0] < 0


@pytest.mark.slow
@pytest.mark.parametrize("flip", [False, True])
def test_lmi_agrees_with_spectral_at_order_200(flip):
    G = modal_system(200, seed=5, flip=flip)
    assert (
        ni.certify(G, "ni", "lmi").verdict
        == ni.certify(G, "ni", "spectral").verdict
        == ("fails" if flip else "holds")
    )


def test_beyond_the_dense_size_without_a_modal_witness_is_inconclusive_not_a_crash(monkeypatch):
    monkeypatch.setattr(lmi, "DENSE_LMI_MAX_N", 40)
    G = modal_system(60, repeat=True)  # repeated eigenvalues: no modal fast path
    cert = ni.certify(G, "ni", "lmi")
    assert cert.verdict == "inconclusive"
    assert "DENSE_LMI_MAX_N" in cert.explain()
    assert "spectral" in cert.explain()
