"""The homogeneous networked system ``L_M (x) G`` (paper, Lemma 1): :class:`NetworkedSystem`.

:func:`nisynth.certify` certifies a NetworkedSystem structurally through Lemma 1
(``nisynth.certify.networked``: ``L_M > 0`` and the property of ``G``);
:meth:`NetworkedSystem.system` builds its dense realization
``(I_M (x) A, I_M (x) B, L_M (x) C, L_M (x) D)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ArgumentError, NetworkError
from ..lti import LTISystem, as_system
from .graph import Network

__all__ = ["NetworkedSystem", "networked"]


@dataclass(frozen=True, eq=False)
class NetworkedSystem:
    """The homogeneous networked system ``L_M (x) G(s)`` (paper, Lemma 1).

    :func:`nisynth.certify` recognises this object and certifies it through Lemma 1
    (module ``nisynth.certify.networked``); :meth:`system` builds the dense realization.
    Build it with :func:`nisynth.networked`.

    Attributes
    ----------
    G : LTISystem
        The agent (or controller) model, square m x m.
    net : Network
        The communication network, whose ``L_M`` multiplies ``G``.
    """

    G: LTISystem
    net: Network

    @property
    def M(self) -> int:
        return self.net.M

    @property
    def n(self) -> int:
        """States of the networked realization (``M n_G``)."""
        return self.net.M * self.G.n

    def system(self, max_states: int = 5000) -> LTISystem:
        """Dense realization ``(I_M (x) A, I_M (x) B, L_M (x) C, L_M (x) D)`` of ``L_M (x) G``.

        It realizes ``L_M (x) G`` because ``(L_M (x) C)(sI - I (x) A)^{-1}(I (x) B) =
        (L_M (x) C)(I (x) (sI - A)^{-1})(I (x) B) = L_M (x) C(sI - A)^{-1}B`` (mixed-product
        rule). It is minimal when (A, B, C) is minimal and ``L_M`` is nonsingular:
        controllability of the block-diagonal pair is that of (A, B), and
        ``L_M (x) C = (L_M (x) I)(I (x) C)`` with ``L_M (x) I`` invertible keeps observability.
        For singular ``L_M`` the realization has unobservable copies of G's modes.

        Parameters
        ----------
        max_states : int
            Refuse (NetworkError) to build a realization with more than this many states
            (``M n_G``).

        Returns
        -------
        LTISystem
        """
        if self.n > max_states:
            raise NetworkError(
                f"the dense realization would have {self.n} states (> max_states = "
                f"{max_states}); use the structured certificate or raise max_states"
            )
        LM = self.net.LM
        I = np.eye(self.M)
        G = self.G
        name = f"L_M (x) {G.name}" if G.name else "L_M (x) G"
        return as_system((np.kron(I, G.A), np.kron(I, G.B), np.kron(LM, G.C), np.kron(LM, G.D)), name=name)

    def __call__(self, s: complex) -> np.ndarray:
        """``L_M (x) G(s)`` at one point (dense)."""
        return np.kron(self.net.LM, self.G(complex(s)))

    def __repr__(self) -> str:
        return f"<NetworkedSystem: L_M (x) G, M={self.M} agents, G {self.G.p}x{self.G.m} of order {self.G.n}>"


def networked(G: Any, net: Network) -> NetworkedSystem:
    """Compose a homogeneous square model ``G`` with a :class:`~nisynth.Network` into ``L_M (x) G``.

    Parameters
    ----------
    G : LTISystem or anything :func:`nisynth.as_system` accepts
        The agent (or controller) model, square.
    net : Network
        The communication network.

    Returns
    -------
    NetworkedSystem
    """
    if not isinstance(net, Network):
        raise ArgumentError(f"networked() needs a Network as second argument, got {type(net).__name__}")
    return NetworkedSystem(as_system(G, square=True), net)
