"""Every named numerical tolerance of nisynth, in one registry.

Modelled on python-control's ``control.config.defaults``: :data:`defaults` maps a dotted name
``"<area>.<name>"`` to its current value, :func:`set_defaults` changes the values of one area,
:func:`reset_defaults` restores the shipped ones and :func:`override` changes some for the
duration of a ``with`` block. Every function that uses a tolerance reads it here *when it is
called* (a keyword argument such as ``rtol=`` still overrides it for one call), so one setting
changes the behaviour everywhere.

The values are relative: each is multiplied, where it is used, by the magnitude of the data it
is compared with (the norm of a realization, the largest eigenvalue of a matrix, the gain at the
crossing, ...); :func:`table` lists each one with what it is relative to. Machine precision
:data:`EPS` is a constant, not a setting.

Examples
--------
>>> import nisynth as ni
>>> ni.tolerances.defaults["certify.rtol"]
1e-09
>>> with ni.tolerances.override({"certify.rtol": 1e-7}):
...     ni.tolerances.get("certify.rtol")
1e-07
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from .errors import ArgumentError

__all__ = ["EPS", "Tolerance", "defaults", "get", "set_defaults", "reset_defaults", "override", "table"]

#: machine precision of IEEE double (a constant: the unit of the rounding-level tolerances)
EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Tolerance:
    """One registered tolerance.

    Parameters
    ----------
    name : str
        Dotted name, ``"<area>.<name>"``.
    default : float
        The shipped value.
    meaning : str
        What the tolerance decides.
    scale : str
        What it is relative to where it is used.
    """

    name: str
    default: float
    meaning: str
    scale: str


#: the registered tolerances, by dotted name
REGISTRY: dict[str, Tolerance] = {}

#: the current values, by dotted name (read by every function that uses one; change them with
#: :func:`set_defaults` or :func:`override`)
defaults: dict[str, float] = {}


def _register(name: str, default: float, meaning: str, scale: str) -> None:
    REGISTRY[name] = Tolerance(name, float(default), meaning, scale)
    defaults[name] = float(default)


# certification ----------------------------------------------------------------------------
_register(
    "certify.rtol",
    1e-9,
    "re-check of a certificate's witness (equalities, semidefiniteness, frequency sweeps)",
    "max(1, |A|, |B|, |C|, |D|) of the realization",
)
# realizations -----------------------------------------------------------------------------
_register(
    "lti.minreal_rtol",
    1e-9,
    "singular values treated as zero in each step of the controllability/observability staircase",
    "the largest singular value of that step",
)
# loop margins -----------------------------------------------------------------------------
_register(
    "margins.rtol",
    1e-9,
    "crossings of the unit circle / negative real axis: polishing and de-duplication",
    "the crossing frequency and the loop gain there",
)
_register(
    "margins.axis_rtol",
    1e-3,
    "eigenvalues z with |Re z| <= axis_rtol |z| are candidate imaginary-axis crossings "
    "(each is then polished and checked; a loose screen, not a decision)",
    "|z|",
)
# interconnections -------------------------------------------------------------------------
_register(
    "interconnection.zero_gain_rtol",
    1e-9,
    "critical gains below this are taken as the gain 0 when the stability intervals are cut",
    "the largest critical gain (at least 1)",
)
_register(
    "interconnection.alpha_rtol",
    1e-9,
    "bracket width at which the bisection for alpha* stops",
    "alpha*",
)
# simulation -------------------------------------------------------------------------------
_register(
    "sim.cbf_tol",
    1e-12,
    "a barrier constraint counts as satisfied (and the nominal input as safe) within this",
    "absolute, in (m/s) m: the constraint's units",
)
_register(
    "sim.chebyshev_tol",
    1e-13,
    "accuracy the Chebyshev expansion of the one-step transition map must reach against expm",
    "the largest entry of the transition map (at least 1)",
)
# synthesis (stopping rules of the derivative-free search) --------------------------------
_register(
    "synthesis.df_xatol",
    1e-6,
    "simplex diameter at which a Nelder-Mead run stops",
    "the scaled parameters (1 = the start's magnitude)",
)
_register(
    "synthesis.df_ftol",
    1e-9,
    "change of the best vertex's objective at which a Nelder-Mead run stops",
    "the objective",
)
_register(
    "synthesis.df_restart_tol",
    1e-7,
    "a restart that improves the best value by less than this ends the search",
    "the best value",
)

_SHIPPED = dict(defaults)


def _check(name: str, value: object) -> float:
    if name not in REGISTRY:
        known = ", ".join(sorted(REGISTRY))
        raise ArgumentError(f"unknown tolerance {name!r}; the registered ones are: {known}")
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ArgumentError(f"tolerance {name!r} must be a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ArgumentError(f"tolerance {name!r} must be finite and >= 0, got {value!r}")
    return v


def get(name: str) -> float:
    """The current value of the tolerance ``name`` (e.g. ``"certify.rtol"``).

    Parameters
    ----------
    name : str
        Dotted name of a registered tolerance (see :func:`table`).

    Returns
    -------
    float
        Its value in :data:`defaults`, validated (finite, non-negative).
    """
    return _check(name, defaults.get(name))


def set_defaults(area: str, **values: float) -> None:
    """Set tolerances of one area, python-control style: ``set_defaults("certify", rtol=1e-8)``.

    Parameters
    ----------
    area : str
        The part before the dot (``"certify"``, ``"margins"``, ``"sim"``, ...).
    **values : float
        New values by the part after the dot; each is validated before any is set.
    """
    new = {f"{area}.{k}": _check(f"{area}.{k}", v) for k, v in values.items()}
    defaults.update(new)


def reset_defaults() -> None:
    """Restore every tolerance to its shipped value."""
    defaults.clear()
    defaults.update(_SHIPPED)


@contextmanager
def override(values: Mapping[str, float]) -> Iterator[None]:
    """Change some tolerances for the duration of a ``with`` block.

    Parameters
    ----------
    values : mapping
        New values by dotted name, e.g. ``{"certify.rtol": 1e-7}``; validated before any is set.
    """
    new = {k: _check(k, v) for k, v in values.items()}
    old = {k: defaults[k] for k in new}
    defaults.update(new)
    try:
        yield
    finally:
        defaults.update(old)


def table() -> str:
    """Every registered tolerance with its current and shipped value, what it decides and what
    it is relative to, as a plain-text table.

    Returns
    -------
    str
    """
    rows = []
    for name, tol in sorted(REGISTRY.items()):
        cur = defaults.get(name, tol.default)
        mark = "" if cur == tol.default else f" (shipped {tol.default:g})"
        rows.append(f"{name} = {cur:g}{mark}\n    {tol.meaning}\n    relative to: {tol.scale}")
    return "\n".join(rows)
