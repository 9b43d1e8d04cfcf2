"""The result of the critical-gain analysis: :class:`KStar`, the critical gain ``k*`` of the
networked formation loop with its certified bracket and the stable gain set (computed by
:func:`nisynth.analysis.kstar.kstar`, docs/theory.md §7.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..results import Result, to_jsonable

__all__ = ["KStar"]


@dataclass(frozen=True)
class KStar(Result):
    """The critical gain k* and the stable gain set.

    Attributes
    ----------
    value : float
        ``k*`` (``math.inf`` when no finite gain destabilizes; ``0.0`` when small gains are
        already unstable).
    omega : float
        Frequency (rad/s) of the imaginary-axis closed-loop pole pair at ``k*``.
    mode : float
        Critical Laplacian eigenvalue (``lambda_max(L_M)`` in the homogeneous case; ``nan`` in
        the heterogeneous case).
    method : str
    bracket : (float, float)
        Enclosure of k*: proven, except that in the homogeneous case with
        ``details["lambda_method"] == "rayleigh+lanczos-gap"`` its lower end holds with the
        guard's probability (``details["lambda_detail"]``).
    intervals : tuple of (float, float)
        All stable k intervals found (``k*`` ends the first one).
    warnings : tuple of str
    gain_margin : float
        ``GM`` of the scalar loop (homogeneous case), else ``nan``.
    details : dict
        Method-specific evidence (critical gains, ``lambda_max`` bracket, checks).
    """

    value: float
    omega: float
    mode: float
    method: str
    bracket: tuple[float, float]
    intervals: tuple[tuple[float, float], ...] = ()
    warnings: tuple[str, ...] = ()
    gain_margin: float = math.nan
    details: dict = field(default_factory=dict)

    def __float__(self) -> float:
        return float(self.value)

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict (one key per attribute).

        Returns
        -------
        dict
        """
        return to_jsonable(
            {
                "value": self.value,
                "omega": self.omega,
                "mode": self.mode,
                "method": self.method,
                "bracket": list(self.bracket),
                "intervals": [list(t) for t in self.intervals],
                "warnings": list(self.warnings),
                "gain_margin": self.gain_margin,
                "details": self.details,
            }
        )

    def explain(self) -> str:
        """A plain-text summary: ``k*`` with its certified bracket, the critical frequency and mode,
        the gain margin, the stable gain intervals and the warnings.

        Returns
        -------
        str
            Several lines of text.
        """
        lines = [
            f"k* = {self.value:.10g}  (certified bracket [{self.bracket[0]:.12g}, "
            f"{self.bracket[1]:.12g}]; method: {self.method})"
        ]
        if math.isfinite(self.value) and self.value > 0:
            lines.append(
                f"  at k = k* a closed-loop pole pair sits at +-j{self.omega:.10g} rad/s; "
                f"the loop is stable for 0 < k < k* (open at k*)"
            )
        if not math.isnan(self.mode):
            lines.append(f"  critical Laplacian eigenvalue lambda = {self.mode:.10g}")
        if not math.isnan(self.gain_margin):
            lines.append(f"  gain margin of the scalar loop: GM = {self.gain_margin:.10g}")
        if len(self.intervals) > 1:
            lines.append(
                "  the stable gain set is a union of intervals: "
                + ", ".join(f"({a:.6g}, {b:.6g})" for a, b in self.intervals)
            )
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)
