"""Formation offsets and initial layouts of the agents.

:func:`formation_offsets` gives the offsets ``h_i`` (M x 2, metres) of a named formation centred
on the virtual target (the reference paper's Section 5, eqs. (7)-(8): agent ``i`` tracks
``r(t) + h_i``). Triangle and square formations place the agents evenly by arc length along
the perimeter of the polygon, starting at a corner, so that with ``M = q * (number of corners)``
the corners are among them (paper Fig. 8: six agents on a triangle, corners and edge midpoints).

:func:`random_layout` draws initial positions uniformly in a rectangular arena, rejecting
points closer than a minimum separation to those already placed.
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import cast

import numpy as np

from ..errors import ArgumentError
from ..lti import readonly as _ro

__all__ = ["SHAPES", "formation_offsets", "random_layout"]

#: formation shapes understood by :func:`formation_offsets`
SHAPES = ("triangle", "square", "polygon", "line")


def _perimeter_points(vertices: np.ndarray, M: int) -> np.ndarray:
    """``M`` points evenly spaced (by arc length) on the closed polygon through ``vertices``,
    starting at the first vertex. With ``M = q * len(vertices)`` the vertices are among them."""
    V = np.asarray(vertices, float)
    seg = np.roll(V, -1, axis=0) - V
    lens = np.linalg.norm(seg, axis=1)
    total = lens.sum()
    s = np.arange(M) * total / M
    out = np.empty((M, 2))
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    for n, si in enumerate(s):
        k = min(int(np.searchsorted(cum, si, side="right")) - 1, len(V) - 1)
        out[n] = V[k] + (si - cum[k]) / lens[k] * seg[k]
    return out


def formation_offsets(shape: str, M: int, scale: float = 1.0) -> np.ndarray:
    """Offsets ``h_i`` (M x 2, metres) of a named formation centred on the target.

    Parameters
    ----------
    shape : {"triangle", "square", "polygon", "line"}
        ``"triangle"``: equilateral triangle pointing up, agents evenly spaced along its
        perimeter starting at the top corner — for M = 6 the three corners and the three edge
        midpoints in perimeter order (corner, midpoint, corner, ...), as in the paper's Fig. 8.
        ``"square"``: the same on a square (M = 4: its corners). ``"polygon"``: the vertices
        of a regular M-gon. ``"line"``: a horizontal line, spacing ``scale``.
    M : int
        Number of agents.
    scale : float
        Circumradius (distance from the centre to a corner) for triangle, square and polygon;
        spacing between neighbours for line.

    Returns
    -------
    numpy.ndarray
        Read-only (M, 2) array; its centroid of corners is the origin (the target).
    """
    if shape not in SHAPES:
        raise ArgumentError(f"formation shape must be one of {SHAPES}, got {shape!r}")
    if isinstance(M, bool) or not isinstance(M, Integral) or M < 1:
        raise ArgumentError(f"number of agents must be an integer >= 1, got {M!r}")
    if not (isinstance(scale, Real) and math.isfinite(scale) and scale > 0):
        raise ArgumentError(f"formation scale must be a positive finite length (m), got {scale!r}")
    if M == 1:
        return _ro(np.zeros((1, 2)))
    if shape == "line":
        x = (np.arange(M) - (M - 1) / 2) * scale
        return _ro(np.column_stack([x, np.zeros(M)]))
    if shape == "polygon":
        ang = np.pi / 2 + 2 * np.pi * np.arange(M) / M
        return _ro(scale * np.column_stack([np.cos(ang), np.sin(ang)]))
    nv = 3 if shape == "triangle" else 4
    start = np.pi / 2 if shape == "triangle" else 3 * np.pi / 4
    ang = start - 2 * np.pi * np.arange(nv) / nv
    verts = scale * np.column_stack([np.cos(ang), np.sin(ang)])
    return _ro(_perimeter_points(verts, M))


def random_layout(M: int, arena: np.ndarray, sep: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform positions in the arena, rejecting points closer than ``sep`` (up to 200 tries
    per agent, then accepting the best)."""
    pts: list[np.ndarray] = []
    for _ in range(M):
        best, bestd = None, -1.0
        for _ in range(200):
            p = np.array([rng.uniform(arena[0], arena[1]), rng.uniform(arena[2], arena[3])])
            d = min((float(np.linalg.norm(p - q)) for q in pts), default=np.inf)
            if d >= sep:
                best = p
                break
            if d > bestd:
                best, bestd = p, d
        pts.append(cast(np.ndarray, best))  # set on the first try: every d > bestd = -1
    return np.array(pts)
