"""Lightly damped modes of an NI plant and the frequency band of damping synthesis they define.

The modes
    The lightly damped poles of ``G`` are its upper-half-plane poles ``p`` whose damping ratio
    ``zeta(p) = -Re p / |p|`` is below :data:`LIGHT_DAMPING`, sorted by natural frequency ``|p|``.
    Each comes with the principal direction of its residue: for the pole ``p_k`` with right and
    left eigenvectors ``x_k`` and ``w_k^T`` of ``A_g`` (``W = X^{-1}``) the residue of ``G`` is
    ``R_k = C_g x_k w_k^T B_g``, and ``2j Im(p_k) R_k = phi phi^T`` for a modal ``G`` with mode
    shape ``phi``. The direction is the eigenvector of the symmetric part of ``Re(2j Im(p_k) R_k)``
    belonging to its eigenvalue of largest modulus. The starts of the search
    (``nisynth.synthesis.damping_search``) tune PPF filters to these modes along these directions.

The default band
    ``[0, 1.5 w_4]`` with ``w_4`` the 4th smallest natural frequency ``|p|`` of the lightly damped
    poles of ``G`` (the largest one when ``G`` has fewer than four; all non-zero poles of ``G``
    when none is lightly damped): the first few modes of a flexible structure, where a low-order
    controller has authority.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ArgumentError
from ..lti import LTISystem, as_system

#: poles of G with a damping ratio below this are "lightly damped" (they define the default band)
LIGHT_DAMPING = 0.2


def light_modes(Gs: LTISystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lightly damped poles of G (upper half-plane), sorted by ``|p|``, with their residues'
    principal directions ``(|p|, p, directions (k x m))``.

    Parameters
    ----------
    Gs : LTISystem
        The plant, square ``m x m``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        Natural frequencies ``|p|``, the poles ``p`` and unit directions (one row per pole).
    """
    if Gs.n == 0:
        return np.zeros(0), np.zeros(0, complex), np.zeros((0, Gs.m))
    lam, X = np.linalg.eig(Gs.A)
    keep = [k for k in range(lam.size) if lam[k].imag > 0 and -lam[k].real / abs(lam[k]) < LIGHT_DAMPING]
    keep.sort(key=lambda k: abs(lam[k]))
    dirs = np.zeros((len(keep), Gs.m))
    try:
        W = np.linalg.inv(X)
    except np.linalg.LinAlgError:  # pragma: no cover - defective A: no residues, generic directions
        W = None
    for i, k in enumerate(keep):
        if W is None:
            dirs[i] = np.ones(Gs.m) / math.sqrt(Gs.m)
            continue
        R = np.outer(Gs.C @ X[:, k], W[k] @ Gs.B) * (2j * lam[k].imag)  # phi phi^T for a modal G
        M = R.real
        M = (M + M.T) / 2
        ev, U = np.linalg.eigh(M)
        j = int(np.argmax(np.abs(ev)))
        d = U[:, j]
        dirs[i] = d if abs(ev[j]) > 0 else np.ones(Gs.m) / math.sqrt(Gs.m)
    return np.abs(lam[keep]), lam[keep], dirs


def default_band(G: Any) -> tuple[float, float]:
    """The default band ``(0, 1.5 w_4)`` of :func:`nisynth.synthesize_damping`.

    Parameters
    ----------
    G : model
        The plant (anything :func:`nisynth.as_system` accepts).

    Returns
    -------
    (float, float)
        ``0`` and 1.5 times the 4th smallest natural frequency ``|p|`` of the lightly damped poles
        of ``G`` (damping ratio below :data:`LIGHT_DAMPING`; the largest when there are fewer
        than four; all poles of ``G`` when none is lightly damped).

    Raises
    ------
    ArgumentError
        When ``G`` has no oscillatory pole to define a band by.
    """
    Gs = as_system(G, square=True, name="G")
    wn, _, _ = light_modes(Gs)
    if wn.size == 0:
        lam = Gs.poles() if Gs.n else np.zeros(0)
        wn = np.sort(np.abs(lam[np.abs(lam) > 0]))
    if wn.size == 0:
        raise ArgumentError("G has no non-zero pole: give the band explicitly")
    return 0.0, float(1.5 * wn[min(3, wn.size - 1)])
