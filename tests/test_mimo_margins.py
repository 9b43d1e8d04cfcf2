"""MIMO loop margins: loop-at-a-time and disk margins against python-control and closed forms."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import nisynth as ni
from nisynth.analysis.mimo_margins import MIMOLoopMargins, _channel_loop, disk_margin


@pytest.mark.parametrize(
    "num,den",
    [
        ([1], [1, 1]),
        pytest.param([2, 1], [1, 3, 2, 0], marks=pytest.mark.slow),
        pytest.param([4], [1, 2, 3, 1], marks=pytest.mark.slow),
        pytest.param([1, 1, 1], [2, 7, 17, 17, 5, 0], marks=pytest.mark.slow),
    ],
)
def test_siso_disk_margin_matches_python_control_on_a_dense_grid(num, den):
    w = np.logspace(-3, 3, 200_001)
    ref, _, _ = control.disk_margins(control.tf(num, den), w, skew=0.0)
    dm = disk_margin(ni.tf(num, den))
    if math.isinf(ref) or ref > 1e6:
        assert dm.alpha > 1e6
    else:
        assert dm.alpha == pytest.approx(float(ref), rel=1e-4)
        assert dm.alpha <= float(ref) * (1 + 1e-9)  # grid-free: never above the gridded minimum
    assert dm.phase == pytest.approx(math.degrees(2 * math.atan(dm.alpha / 2)))


def test_first_order_loop_closed_form():
    dm = disk_margin(ni.tf([1], [1, 1]))  # (1 - L)/(1 + L) = s/(s + 2): norm 1, alpha = 2
    assert dm.alpha == pytest.approx(2.0, rel=1e-8)
    assert dm.gain_range[0] == pytest.approx(0.0, abs=1e-8) and dm.phase == pytest.approx(90.0, rel=1e-8)


def test_channel_loop_is_the_loop_with_the_others_closed():
    rng = np.random.default_rng(2)
    A = -np.diag(rng.uniform(0.5, 3, 4))
    B, C = rng.standard_normal((4, 2)), rng.standard_normal((2, 4))
    s = ni.as_system((A, B, C, np.zeros((2, 2))))
    L = control.ss(A, B, C, 0)
    for w in (0.1, 1.0, 7.0):
        Lw = control.evalfr(L, 1j * w)
        l1 = Lw[0, 0] - Lw[0, 1] * Lw[1, 0] / (1 + Lw[1, 1])
        l2 = Lw[1, 1] - Lw[1, 0] * Lw[0, 1] / (1 + Lw[0, 0])
        assert _channel_loop(s, 0)(1j * w)[0, 0] == pytest.approx(l1, rel=1e-10)
        assert _channel_loop(s, 1)(1j * w)[0, 0] == pytest.approx(l2, rel=1e-10)


def test_decoupled_loop_gives_the_siso_margins_per_channel():
    L1, L2 = ni.tf([2, 1], [1, 3, 2, 0]), ni.tf([4], [1, 2, 3, 1])
    A = np.zeros((0, 0))
    s1, s2 = ni.as_system(L1), ni.as_system(L2)
    from scipy.linalg import block_diag

    L = (block_diag(s1.A, s2.A), block_diag(s1.B, s2.B), block_diag(s1.C, s2.C), np.zeros((2, 2)))
    r = ni.loop_margins(L)
    assert isinstance(r, MIMOLoopMargins) and r.closed_loop_stable and A.size == 0
    for lm, Li in zip(r.loop_at_a_time, (L1, L2)):
        ref = ni.loop_margins(Li)
        assert lm.gm == pytest.approx(ref.gm, rel=1e-8) and lm.pm == pytest.approx(ref.pm, rel=1e-8)
    assert r.gm == pytest.approx(min(ni.loop_margins(L1).gm, ni.loop_margins(L2).gm), rel=1e-8)
    # the multiloop bound never exceeds a channel's margin
    assert r.disk_multiloop.alpha <= min(d.alpha for d in r.disk_loop_at_a_time) * (1 + 1e-9)
    assert r.disk_multiloop.bound == "lower"
    import json

    json.dumps(r.to_dict())
    assert "channel 1" in r.explain()


def test_spinning_satellite_loop_at_a_time_hides_a_tiny_multiloop_margin():
    """Doyle's spinning body: each loop alone looks perfect, the simultaneous margin is tiny."""
    a = 10.0
    A = np.array([[0.0, a], [-a, 0.0]])
    L = (A, np.eye(2), np.array([[1.0, a], [-a, 1.0]]), np.zeros((2, 2)))
    r = ni.loop_margins(L)
    assert r.closed_loop_stable
    assert all(lm.gm == math.inf for lm in r.loop_at_a_time)
    assert all(d.alpha >= 1.0 for d in r.disk_loop_at_a_time)
    assert r.disk_multiloop.alpha < 0.25
    # the bound is a true lower bound: a simultaneous diagonal gain change inside it stays stable
    g = r.disk_multiloop.gain_range
    for f1, f2 in ((g[0] * 1.001, g[1] * 0.999), (g[1] * 0.999, g[0] * 1.001)):
        F = np.diag([f1, f2])
        Acl = A - np.eye(2) @ F @ L[2]
        assert np.max(np.linalg.eigvals(Acl).real) < 0


def test_unstable_closed_loop_has_zero_disk_margins():
    L = (
        np.array([[0.0, 1.0], [-1.0, 0.0]]) * 0 + np.eye(2) * 0.5,
        -np.eye(2) * 3,
        np.eye(2),
        np.zeros((2, 2)),
    )
    r = ni.loop_margins(L)
    assert not r.closed_loop_stable
    assert r.disk_multiloop.alpha == 0.0 and all(d.alpha == 0.0 for d in r.disk_loop_at_a_time)


def test_non_square_loop_is_refused():
    with pytest.raises(ni.NotSquareError):
        ni.loop_margins((-np.eye(2), np.ones((2, 1)), np.eye(2), np.zeros((2, 1))))
