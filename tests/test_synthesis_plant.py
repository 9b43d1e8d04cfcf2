"""Damping synthesis for a user's NI plant (``nisynth.synthesis.plant``) and ``models.pinned_beam``.

Every constraint of a returned design is re-checked here independently of the optimizer: the
closed-loop poles with python-control (``control.feedback(G, C, sign=+1)``), the DC loop gain
``lambda_max(G(0) C(0))`` from the two DC gains, SNI of C by the exact and the LMI certifiers and
internal stability by :func:`nisynth.feedback_stability`.
"""

from __future__ import annotations

import dataclasses
import json
import math

import control  # noqa: E402 - a core dependency
import numpy as np
import pytest

import nisynth
from nisynth.errors import ArgumentError, ShapeError
from nisynth.models import pinned_beam
from nisynth.synthesis import plant
from nisynth.synthesis.plant import DampingDesign, default_band, synthesize_damping


def min_damping_control(G, C, band) -> float:
    """Smallest damping ratio in the band of the poles of python-control's positive-feedback loop."""
    Gc = control.ss(G.A, G.B, G.C, G.D)
    Cc = control.ss(C.A, C.B, C.C, C.D)
    p = control.poles(control.feedback(Gc, Cc, sign=+1))
    assert np.all(p.real < 0), "the closed loop is unstable"
    p = p[p.imag >= 0]
    r = np.abs(p)
    inb = (r >= band[0]) & (r <= band[1]) & (r > 0)
    return float(np.min(-p[inb].real / r[inb]))


def check_design(G, d: DampingDesign, cap: float, *, lmi: bool = True) -> None:
    """Each constraint, recomputed without the optimizer's code."""
    assert d.status == "optimal", d.reason
    C = d.controller
    assert C.n == d.order and np.all(C.D == 0)
    # objective: same min damping from python-control's closed loop
    z = min_damping_control(G, C, d.band)
    assert z == pytest.approx(d.min_damping, rel=1e-6, abs=1e-9)
    # DC loop gain cap
    lam = float(np.max(np.linalg.eigvals(G.dcgain() @ C.dcgain()).real))
    assert lam <= cap * (1 + 1e-9)
    assert lam == pytest.approx(d.lambda_dc, rel=1e-9)
    # C strictly NI, by two certifiers (the exact one is SISO only; MIMO: LMI and spectral)
    methods = ("exact", "lmi") if C.is_siso else ("lmi", "spectral")
    for method in methods if lmi else methods[1:]:
        assert nisynth.certify(C, "sni", method=method).verdict == "holds", method
    # the loop is internally stable (NI theorem), alpha* = 1 / lambda_dc
    fs = nisynth.feedback_stability(G, C)
    assert fs.verdict == "holds"
    assert fs.theorem == "lanzon-petersen-2008"
    assert fs.alpha_star == pytest.approx(1.0 / lam, rel=1e-6)


# ------------------------------------------------------------------------- pinned_beam
def test_pinned_beam_is_the_modal_sum():
    G = pinned_beam(n_modes=5, w_lo=2.0, w_hi=50.0, zeta_lo=0.01, zeta_hi=0.03, positions=(0.2, 0.7))
    assert (G.n, G.m) == (10, 2)
    w = np.geomspace(2.0, 50.0, 5)
    z = np.linspace(0.01, 0.03, 5)
    s = 0.3 + 2.0j
    k = np.arange(1, 6)
    Phi = np.sin(np.pi * np.outer(k, [0.2, 0.7]))
    ref = sum(np.outer(Phi[i], Phi[i]) / (s**2 + 2 * z[i] * w[i] * s + w[i] ** 2) for i in range(5))
    got = G.C @ np.linalg.solve(s * np.eye(G.n) - G.A, G.B) + G.D
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    assert nisynth.certify(G, "ni").verdict == "holds"


def test_pinned_beam_mode_numbers_and_errors():
    G = pinned_beam(n_modes=2, positions=(0.5,), mode_numbers=[1, 2])
    np.testing.assert_allclose(G.C[0, [0, 2]], [1.0, 0.0], atol=1e-15)  # x = 0.5 is a node of mode 2
    with pytest.raises(ArgumentError):
        pinned_beam(n_modes=0)
    with pytest.raises(ArgumentError):
        pinned_beam(w_lo=5.0, w_hi=1.0)
    with pytest.raises(ArgumentError):
        pinned_beam(positions=(1.5,))
    with pytest.raises(ShapeError):
        pinned_beam(n_modes=3, mode_numbers=[1, 2])


def test_default_band():
    G = pinned_beam()
    lo, hi = default_band(G)
    assert lo == 0.0
    assert hi == pytest.approx(1.5 * 100.0 ** (3 / 14), rel=1e-9)  # 4th of 15 log-spaced 1..100
    assert default_band(pinned_beam(n_modes=2, w_lo=3.0, w_hi=4.0))[1] == pytest.approx(6.0)


# ------------------------------------------------------------------------- bad requests
@pytest.mark.parametrize(
    "kw",
    [
        {"dc_loop_gain_max": 0.0},
        {"dc_loop_gain_max": -0.3},
        {"dc_loop_gain_max": 1.0},
        {"dc_loop_gain_max": "big"},
        {"family": "lqg"},
        {"order": 5},
        {"order": 0},
        {"n_starts": 0},
        {"band": (3.0, 1.0)},
    ],
)
def test_bad_requests_raise_argument_error(kw):
    with pytest.raises(ArgumentError):
        synthesize_damping(pinned_beam(n_modes=3), progress=False, **kw)


def test_free_body_plant_is_refused():
    G = nisynth.models.modal([0.0, 2.0], [0.0, 0.01], [[1.0], [0.5]])
    with pytest.raises(ArgumentError, match="origin"):
        synthesize_damping(G, order=2, progress=False)


# ------------------------------------------------------------------------- designs
def test_small_mimo_beam_all_constraints():
    G = pinned_beam(n_modes=6, w_lo=1.0, w_hi=30.0, positions=(0.13, 0.61))
    d = synthesize_damping(G, order=4, n_starts=2, progress=False)
    check_design(G, d, 0.6)
    ol = d.open_loop_poles
    inb = np.abs(ol) <= d.band[1]
    assert d.min_damping > 2 * np.min(-ol[inb].real / np.abs(ol[inb]))  # the controller adds damping
    json.dumps(d.to_dict())
    text = d.explain()
    assert "optimal" in text and "lambda_max" in text


def test_siso_plant():
    G = pinned_beam(n_modes=5, w_lo=1.0, w_hi=20.0, positions=(0.3,))
    assert G.is_siso
    d = synthesize_damping(G, order=4, dc_loop_gain_max=0.5, n_starts=2, progress=False)
    check_design(G, d, 0.5)
    assert d.min_damping > 3 * 0.005  # open loop: 0.5 % (two filters for the four modes in the band)


def test_explicit_band_and_dc_cap_binds():
    G = pinned_beam(n_modes=4, w_lo=1.0, w_hi=10.0, positions=(0.2, 0.7))
    d = synthesize_damping(G, band=(0.5, 3.0), order=4, dc_loop_gain_max=0.3, n_starts=1, progress=False)
    check_design(G, d, 0.3, lmi=False)
    assert d.band == (0.5, 3.0)
    assert all(0.5 <= abs(p) <= 3.0 for p in d.poles_in_band)


def test_failed_certificate_is_never_optimal(monkeypatch):
    real = plant.certify

    def doubtful(sys, prop, **kw):
        return dataclasses.replace(real(sys, prop, **kw), verdict="inconclusive")

    monkeypatch.setattr(plant, "certify", doubtful)
    G = pinned_beam(n_modes=3, w_lo=1.0, w_hi=5.0, positions=(0.2, 0.7))
    d = synthesize_damping(G, order=4, n_starts=1, progress=False)
    assert d.status == "infeasible"
    assert not d.optimal
    assert "SNI" in d.reason


def test_plot_is_agg_safe():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    G = pinned_beam(n_modes=3, w_lo=1.0, w_hi=5.0, positions=(0.2, 0.7))
    d = synthesize_damping(G, order=4, n_starts=1, progress=False)
    ax = d.plot()
    assert ax.get_xlabel().startswith("|p|")
    plt.close("all")


@pytest.mark.slow
def test_default_beam_target():
    G = pinned_beam()
    d = synthesize_damping(G, order=8, dc_loop_gain_max=0.6, progress=False)
    check_design(G, d, 0.6)
    assert d.min_damping >= 0.045


@pytest.mark.slow
def test_shipped_beam_problem_from_the_cli(capsys):
    """``nisynth synthesize problems/synth_beam_damping.toml --json``: the controller's matrices
    in the JSON meet the target and every constraint, recomputed from those matrices alone."""
    from nisynth.cli import main
    from nisynth.problem import load_problem
    from nisynth.stages import PROBLEMS_DIR

    path = PROBLEMS_DIR / "synth_beam_damping.toml"
    assert main(["synthesize", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "optimal"
    G = load_problem(path).plant
    C = nisynth.as_system(tuple(np.array(data["controller"][k], float) for k in "ABCD"))
    assert C.n == 8
    z = min_damping_control(G, C, tuple(data["band"]))
    assert z >= 0.045 and z == pytest.approx(data["min_damping"], rel=1e-6)
    assert float(np.max(np.linalg.eigvals(G.dcgain() @ C.dcgain()).real)) <= 0.6 * (1 + 1e-9)
    assert nisynth.certify(C, "sni").verdict == "holds"
    assert nisynth.feedback_stability(G, C).verdict == "holds"


@pytest.mark.slow
@pytest.mark.parametrize(
    "kw",
    [
        {"n_modes": 20, "positions": (0.13, 0.61)},
        {"n_modes": 10, "w_lo": 2.0, "w_hi": 150.0, "positions": (0.27, 0.83)},
    ],
)
def test_unseen_beams(kw):
    G = pinned_beam(**kw)
    d = synthesize_damping(G, order=8, dc_loop_gain_max=0.6, n_starts=4, progress=False)
    check_design(G, d, 0.6)
    assert d.min_damping >= 0.045
    assert math.isfinite(d.alpha_star)
