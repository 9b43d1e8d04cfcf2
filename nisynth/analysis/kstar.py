"""The critical integral gain k* of the networked formation loop: the entry point :func:`kstar`.

Setting (docs/theory.md §7.1-§7.5, paper eqs. (7)-(8)): agent i is
``G_i(s)`` (nominally ``1/s`` per axis), the controller is the negative feedback
``u = -k (C(s) ⊗ I)(L_M ⊗ I) y`` (error form ``u = -k C(s) L_M e``), so the loop is
``L_M ⊗ k C(s) G(s)``.

Homogeneous SISO case (``agents=None``, ``gains=None``, SISO ``C``)
    With ``L_M = V diag(lambda_i) V^T`` the loop decouples into the scalar loops
    ``lambda_i k C(s) G(s)`` (docs/theory.md §7.2); with ``C G = n/d`` the mode characteristic
    polynomials are ``d(s) + k lambda_i n(s)``. Let ``S = {g > 0 : d + g n Hurwitz}``. The
    networked loop is stable iff ``k lambda_i in S`` for every i. ``S`` is computed *exactly*
    (Arb isolation of the imaginary-axis crossings, one exact Routh test per interval between
    consecutive critical gains: ``nisynth.analysis.stable_gain_set``). Then
    ``k* = GM / lambda_max(L_M)`` where ``GM`` ends the stable interval of ``S`` starting at 0,
    with the certified ``lambda_max`` bracket (``nisynth.analysis.lm_view``) giving the ``k*``
    bracket; the certificate is named in ``KStar.method`` and ``details["lambda_method"]``
    (``nisynth.analysis.kstar_homogeneous``).

Heterogeneous case (``agents=[...]``, per-agent ``gains``, or MIMO ``C``)
    The loop no longer decouples. The closed-loop state matrix is affine in k,
    ``A_cl(k) = A_0 + k E`` (built blockwise by :func:`closed_loop_matrices`), and
    ``k* = min{k > 0 : A_cl(k) has an eigenvalue on the imaginary axis}``
    (``nisynth.analysis.kstar_hetero``). See :func:`kstar` for what is certified there.

The pieces live in their own modules and are re-exported here, the import path of the k*
analysis: ``nisynth.analysis.lm_view`` (:func:`as_lm`, :class:`LMView`: the network adapter and
Assumption 1), ``nisynth.analysis.stable_gain_set`` (:func:`scalar_stable_set`,
:func:`loop_polynomials`, :func:`hurwitz_exact`), ``nisynth.analysis.kstar_homogeneous``,
``nisynth.analysis.kstar_hetero`` (:func:`closed_loop_matrices`) and
``nisynth.analysis.kstar_result`` (:class:`KStar`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ArgumentError, ShapeError
from ..lti import LTISystem, as_system
from .kstar_hetero import agent_gains, closed_loop_matrices, kstar_hetero
from .kstar_homogeneous import kstar_homogeneous
from .kstar_result import KStar
from .lm_view import DENSE_EIG_MAX, LMView, as_lm
from .stable_gain_set import ScalarStableSet, loop_polynomials, scalar_stable_set
from .stable_gain_set import hurwitz_exact as hurwitz_exact
from .stable_gain_set import rational_coefficients as rational_coefficients

__all__ = [
    "KStar",
    "LMView",
    "ScalarStableSet",
    "as_lm",
    "closed_loop_matrices",
    "kstar",
    "loop_polynomials",
    "scalar_stable_set",
    "DENSE_EIG_MAX",
]


def kstar(
    C: Any, net: Any, *, agent: Any = None, agents: Any = None, gains: Any = None, rtol: float = 1e-9
) -> KStar:
    """Critical gain ``k*`` of the networked loop ``u = -k C(s) L_M e`` (docs/theory.md §7.2).

    Parameters
    ----------
    C : model
        Controller (SISO, or m x m for m-dimensional agents). Anything ``as_system`` accepts.
    net : Network or array_like
        A :class:`nisynth.network.Network` or a symmetric ``L_M`` satisfying Assumption 1.
    agent : model, optional
        Homogeneous agent model (default ``1/s``), e.g. ``1/s + delta(s)``; scalar loop
        ``C(s) agent(s)``, solved exactly (module docstring).
    agents : sequence of models, optional
        One model per agent (heterogeneous case).
    gains : array_like, optional
        Per-agent gain multipliers ``g_i > 0``: the loop gain is ``k diag(g)``.
    rtol : float
        Relative width target of the certified bracket (heterogeneous case).

    Returns
    -------
    KStar

    Notes
    -----
    Homogeneous SISO case: exact (module docstring); the bracket combines the Arb enclosure of
    ``GM`` with the certified ``lambda_max`` bracket.

    Heterogeneous case: ``A_cl(k) = A_0 + k E`` (``nisynth.analysis.kstar.closed_loop_matrices``).
    What is certified:

    * ``k_hi`` is unstable: an eigenvalue of ``A_cl(k_hi)`` has ``Re > 10 e`` where
      ``e = eps ||A||_1 / s`` is LAPACK's first-order error bound (``s = |y^H x|`` for unit
      left/right eigenvectors).
    * ``k_lo`` is stable: every eigenvalue has ``Re < -10 e_j``.
    * ``k_hi / k_lo - 1 <= rtol`` (widened by factors of 10, with a warning, when the bounds do not
      allow it; "numerical only" is said when no width up to 5% certifies).

    These are first-order (asymptotic) bounds, not interval arithmetic. That no crossing occurs
    in ``(0, k_lo]`` is established numerically, not proven: candidate crossing gains come from
    (i) the real positive generalized eigenvalues of ``(A_0, -E)`` (a root through the origin)
    and (ii) the negative-real-axis crossings of the eigenvalue loci of the return ratio
    ``T(jw)`` (``-1/k`` is then an eigenvalue of ``T``): sign changes of ``Im lambda_j(w)`` along
    branches matched by an assignment on an adaptively bisected logarithmic grid (refined until
    the matching is unambiguous near the axis), Brent refinement of the first crossings and a
    Newton polish of ``Re lambda(A_cl(k)) = 0`` (inverse iteration, the final pencil check).
    The small-gain end (open-loop right-half-plane modes; stability at ``1e-7`` of the first
    candidate) and the spectral abscissa at 8 gains below the first candidate are checked; a
    crossing missed by the loci scan but seen by the abscissa is located by bisection (warned).
    Crossings above ``k_cap`` (``1e8`` over the loop scale, in ``details``) are not searched.
    """
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ArgumentError(f"rtol must be in (0, 1), got {rtol!r}")
    if agent is not None and agents is not None:
        raise ArgumentError("give either agent= (homogeneous) or agents= (one per agent), not both")
    view = as_lm(net)
    Cs = as_system(C, square=True)
    if agents is None and gains is None and Cs.is_siso:
        return kstar_homogeneous(Cs, view, agent)
    M = view.M
    if agents is None:
        base = agent if agent is not None else _integrators(Cs.m)
        agents_sys = [as_system(base, square=True)] * M
    else:
        agents_list = list(agents)
        if len(agents_list) != M:
            raise ShapeError(f"agents has {len(agents_list)} models but the network has M = {M} agents")
        agents_sys = [as_system(a, square=True) for a in agents_list]
    g = agent_gains(gains, M)
    return kstar_hetero(Cs, view, agents_sys, g, rtol)


def _integrators(m: int) -> LTISystem:
    return as_system((np.zeros((m, m)), np.eye(m), np.eye(m), np.zeros((m, m))))
