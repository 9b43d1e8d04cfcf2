"""The tolerance registry: validation, scoping, and that a setting reaches the code that uses it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nisynth as ni
from nisynth import tolerances
from nisynth.errors import ArgumentError


@pytest.fixture(autouse=True)
def _restore():
    yield
    tolerances.reset_defaults()


def test_every_registered_tolerance_is_documented_and_valid():
    assert tolerances.REGISTRY, "the registry is empty"
    for name, tol in tolerances.REGISTRY.items():
        area, _, key = name.partition(".")
        assert area and key, name
        assert tol.meaning and tol.scale, name
        assert math.isfinite(tol.default) and tol.default >= 0
        assert tolerances.get(name) == tol.default
        assert name in tolerances.table()


@pytest.mark.parametrize("value", [-1e-9, math.nan, math.inf, "1e-9", True, None])
def test_bad_values_are_refused_naming_the_tolerance(value):
    with pytest.raises(ArgumentError, match="certify.rtol"):
        tolerances.set_defaults("certify", rtol=value)
    assert tolerances.get("certify.rtol") == 1e-9  # nothing was set


def test_unknown_names_are_refused_with_the_known_ones():
    with pytest.raises(ArgumentError, match="margins.rtol"):
        tolerances.set_defaults("margins", rtl=1e-8)
    with pytest.raises(ArgumentError, match="unknown tolerance"):
        tolerances.get("nope.nope")


def test_override_is_scoped_and_restored_after_an_error():
    with tolerances.override({"margins.rtol": 1e-6}):
        assert tolerances.get("margins.rtol") == 1e-6
    assert tolerances.get("margins.rtol") == 1e-9
    with pytest.raises(RuntimeError), tolerances.override({"margins.rtol": 1e-6}):
        raise RuntimeError
    assert tolerances.get("margins.rtol") == 1e-9
    tolerances.set_defaults("margins", rtol=1e-7)
    assert "shipped 1e-09" in tolerances.table()
    tolerances.reset_defaults()
    assert tolerances.get("margins.rtol") == 1e-9


def test_a_setting_reaches_minreal():
    """A mode coupled at 1e-7 of the data is kept at the shipped 1e-9 and removed at 1e-6."""
    A = np.diag([-1.0, -2.0])
    B = np.array([[1.0], [1e-7]])
    C = np.array([[1.0, 1.0]])
    assert ni.minreal(ni.ss(A, B, C, 0)).system.n == 2
    with tolerances.override({"lti.minreal_rtol": 1e-6}):
        assert ni.minreal(ni.ss(A, B, C, 0)).system.n == 1
    assert ni.minreal(ni.ss(A, B, C, 0)).system.n == 2


def test_a_setting_reaches_the_margins_argument_check():
    """``loop_margins`` refuses an rtol above 1e-2; the registry value is subject to the same check."""
    L = ni.tf([1.0], [1.0, 1.0, 0.0])
    assert ni.loop_margins(L).pm > 0
    with tolerances.override({"margins.rtol": 0.5}), pytest.raises(ArgumentError, match="rtol"):
        ni.loop_margins(L)
    with pytest.raises(ArgumentError, match="rtol"):
        ni.loop_margins(L, rtol=0.5)  # the keyword still overrides for one call


def test_a_setting_reaches_the_certificate_rechecks():
    """``rel_tol`` (the scale of every certificate re-check) follows ``"certify.rtol"``."""
    from nisynth.certify.common import rel_tol

    G = ni.as_system(ni.tf([1.0], [1.0, 1.0]))
    base = rel_tol(G)
    with tolerances.override({"certify.rtol": 1e-6}):
        assert rel_tol(G) == pytest.approx(1e3 * base)
    assert rel_tol(G, 1e-3) == pytest.approx(1e6 * base)
