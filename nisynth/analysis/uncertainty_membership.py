"""Membership of an uncertainty family in Theorem 3's class, and the evidence for it.

Agents are ``G(s) = 1/s + delta(s)`` (per axis). Theorem 3 of the reference paper
(docs/theory.md §7, §7.10) covers every ``delta`` that is

* stable and negative imaginary: ``Im delta(jw) <= 0`` for ``w > 0``;
* with ``delta(0) > 0``;
* and ``delta(inf) >= 0``.

This module holds what the families of :mod:`nisynth.analysis.uncertainty_families` build their
answer from:

* :class:`Membership`: the answer (``in_class`` proven, refuted or undecided, the reason, the
  method and per-vertex evidence);
* :func:`certify_ni`: the verdict of ``nisynth.certify.certify(delta, "ni")`` at one member
  (evidence, not the proof over the box);
* :func:`at_zero` and :func:`at_inf`: the end values ``delta(0)`` and ``delta(inf)`` of a rational
  ``delta`` given by its coefficients;
* :data:`Poly`: the ``(num, den)`` coefficient pair (``Fraction``, highest power first) in which
  every ``delta`` and agent model is written.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from ..results import to_jsonable

__all__ = ["Membership"]

#: a rational function as ``(num, den)`` coefficients, highest power first
Poly = tuple[list[Fraction], list[Fraction]]


def certify_ni(delta: Poly) -> str:
    """Verdict of ``nisynth.certify.certify(delta, "ni")`` or a note why it is unavailable.

    Parameters
    ----------
    delta : tuple of (list of Fraction, list of Fraction)
        ``(num, den)`` of ``delta(s)``, highest power first.

    Returns
    -------
    str
        The verdict (``"holds"``, ``"fails"``, ...), ``"holds (delta = 0)"`` for a zero numerator,
        or ``"unavailable (...)"`` when the certifier raises.
    """
    if all(c == 0 for c in delta[0]):
        return "holds (delta = 0)"
    try:
        from ..certify import certify

        return certify((delta[0], delta[1]), "ni", method="auto").verdict
    except Exception as exc:  # noqa: BLE001 - the certifier is optional evidence here
        return f"unavailable ({type(exc).__name__}: {exc})"[:160]


@dataclass(frozen=True)
class Membership:
    """Whether every member of a family is in Theorem 3's class (stable NI ``delta`` with
    ``delta(0) > 0`` and ``delta(inf) >= 0``).

    Attributes
    ----------
    in_class : bool or None
        ``True`` proven for the whole box, ``False`` some member is outside, ``None`` undecided.
    reason : str
    method : str
        ``"symbolic"`` (closed-form argument over the box) or ``"sampled"``.
    vertex_checks : tuple of (dict, str)
        ``certify(delta, "ni")`` verdicts at the box vertices (evidence, not the proof).
    """

    in_class: bool | None
    reason: str
    method: str
    vertex_checks: tuple[tuple[dict, str], ...] = ()

    def to_dict(self) -> dict:
        return to_jsonable(
            {
                "in_class": self.in_class,
                "reason": self.reason,
                "method": self.method,
                "vertex_checks": [[p, v] for p, v in self.vertex_checks],
            }
        )


def at_zero(p: Poly) -> float | None:
    """``delta(0)`` of ``p = (num, den)``; ``None`` when ``den(0) = 0`` (a pole at the origin).

    Parameters
    ----------
    p : tuple of (list of Fraction, list of Fraction)
        ``(num, den)`` coefficients, highest power first.

    Returns
    -------
    float or None
    """
    n, d = p
    return None if d[-1] == 0 else float(n[-1] / d[-1])


def at_inf(p: Poly) -> float:
    """``delta(inf)`` of ``p = (num, den)`` (coefficients as for :func:`at_zero`): ``0`` when
    strictly proper, else the ratio of the leading coefficients."""
    n, d = p
    dn = len(n) - 1
    dd = len(d) - 1
    if dn < dd:
        return 0.0
    return float(n[0] / d[0])
