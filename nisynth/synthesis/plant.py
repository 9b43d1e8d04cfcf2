"""Damping synthesis for a user's own NI plant: maximize the smallest closed-loop damping ratio.

The problem
    For the positive-feedback loop ``u = C(s) y``, ``y = G(s) u`` with an NI plant ``G`` (square,
    without poles at the origin) and a frequency band ``[w_lo, w_hi]``, maximize

        ``zeta_min = min { -Re p / |p| : p closed-loop pole, w_lo <= |p| <= w_hi }``

    over strictly NI controllers ``C`` of a family (``"ppf"``: sums of positive-position-feedback
    filters) under the DC loop-gain cap ``lambda_max(G(0) C(0)) <= dc_loop_gain_max < 1``, which
    by the Lanzon-Petersen theorem (Lanzon and Petersen 2008, IEEE TAC 53(4)) makes the loop
    internally stable with gain margin ``1 / lambda_max(G(0) C(0))``.

The modules
    The loop, its closed-loop state matrix and the objective (exact, smooth and epigraph forms)
    are in ``nisynth.synthesis.loop_damping``; the lightly damped modes of ``G`` and the default
    band in ``nisynth.synthesis.plant_modes``; the PPF family, its SNI property, the DC
    constraint and the parametrization in ``nisynth.synthesis.ppf``; the multistart search in
    ``nisynth.synthesis.damping_search``; the result in ``nisynth.synthesis.damping_design``; the
    reading of a problem file's ``[requirements]`` in ``nisynth.synthesis.plant_requirements``.

This module is the entry point: :func:`synthesize_damping` runs the search and re-analyses the
best candidates on the full model (C certified SNI by :func:`nisynth.certify`, the loop checked by
:func:`nisynth.feedback_stability`, the cap re-computed); a design that misses a constraint is
never reported as optimal. :class:`PlantRequirements` are its written requirements.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..certify import certify
from ..errors import ArgumentError
from ..lti import LTISystem, as_system
from .damping_design import DampingDesign
from .damping_search import multistart, start_points
from .loop_damping import DampingObjective, closed_loop_damping
from .plant_modes import LIGHT_DAMPING, default_band, light_modes
from .plant_requirements import PLANT_REQUIREMENT_KEYS as PLANT_REQUIREMENT_KEYS
from .plant_requirements import plant_options_from_dict
from .ppf import FAMILIES, PPFParametrization, ppf_matrices

__all__ = [
    "DampingDesign",
    "synthesize_damping",
    "default_band",
    "FAMILIES",
    "LIGHT_DAMPING",
    "PlantRequirements",
    "plant_requirements_from_dict",
    "closed_loop_damping",
]


def synthesize_damping(
    G: Any,
    *,
    band: tuple[float, float] | None = None,
    order: int = 8,
    family: str = "ppf",
    dc_loop_gain_max: float = 0.6,
    n_starts: int = 8,
    seed: int = 0,
    progress: bool = True,
) -> DampingDesign:
    """Maximize the smallest closed-loop damping ratio in a band over SNI controllers of an NI plant.

    The loop is ``u = C(s) y``, ``y = G(s) u`` (positive feedback); the objective is
    ``min {-Re p / |p| : p closed-loop pole, |p| in band}``; C is strictly NI by construction and
    ``lambda_max(G(0) C(0)) <= dc_loop_gain_max < 1``, which by the Lanzon-Petersen theorem makes
    the loop internally stable with gain margin ``1 / lambda_max(G(0) C(0))``. The mathematics
    is in the module docstrings of ``nisynth.synthesis.loop_damping`` (the loop and the
    objective), ``nisynth.synthesis.ppf`` (the controller family and the DC constraint) and
    ``nisynth.synthesis.damping_search`` (the optimizer).

    Parameters
    ----------
    G : model
        The plant, square ``m x m``, NI, without poles at the origin (``G(0)`` must exist);
        anything :func:`nisynth.as_system` accepts (e.g. :func:`nisynth.models.modal`).
    band : (float, float), optional
        ``(w_lo, w_hi)`` in rad/s. Default ``(0, 1.5 w_4)``, ``w_4`` the 4th smallest natural
        frequency of the lightly damped poles of G (``default_band``).
    order : int
        Controller order (number of states), even, ``>= 2``; ``order // 2`` PPF terms. MIMO
        plants need ``order // 2 >= m`` for C to be SNI.
    family : {"ppf"}
        Controller family (``nisynth.synthesis.ppf``).
    dc_loop_gain_max : float
        Cap on ``lambda_max(G(0) C(0))``, in ``(0, 1)``.
    n_starts : int
        Number of starts of the multistart search (>= 1).
    seed : int
        Seed of the random starts.
    progress : bool
        Show a tqdm progress bar over the starts.

    Returns
    -------
    DampingDesign
        The controller, its objective, constraints, certificate and stability analysis;
        ``status == "optimal"`` only when every constraint is certified.

    Raises
    ------
    ArgumentError
        For a bad ``family``, ``order``, ``dc_loop_gain_max``, ``band`` or ``n_starts``, or a plant
        with a pole at the origin.
    """
    t0 = time.perf_counter()
    if family not in FAMILIES:
        raise ArgumentError(f"family must be one of {FAMILIES}, got {family!r}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 2 or order % 2:
        raise ArgumentError(f"order must be an even integer >= 2 (two states per PPF term), got {order!r}")
    try:
        cap = float(dc_loop_gain_max)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"dc_loop_gain_max must be a number in (0, 1), got {dc_loop_gain_max!r}") from exc
    if not (0.0 < cap < 1.0):
        raise ArgumentError(
            f"dc_loop_gain_max must be in (0, 1), got {dc_loop_gain_max!r}: 0 or less leaves no admissible "
            "gain, 1 or more forfeits the Lanzon-Petersen stability guarantee lambda_max(G(0)C(0)) < 1"
        )
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise ArgumentError(f"n_starts must be a positive integer, got {n_starts!r}")
    Gs = as_system(G, square=True, name="G")
    if Gs.n and np.min(np.abs(np.linalg.eigvals(Gs.A))) <= 1e-12 * max(1.0, np.abs(Gs.A).max()):
        raise ArgumentError(
            "G has a pole at the origin: G(0) and the DC loop-gain constraint are undefined "
            "(free-body modes need a different theorem)"
        )
    n_terms = int(order) // 2
    if band is None:
        band = default_band(Gs)
    else:
        try:
            band = (float(band[0]), float(band[1]))
        except (TypeError, ValueError, IndexError) as exc:
            raise ArgumentError(f"band must be (w_lo, w_hi) in rad/s, got {band!r}") from exc
        if not (math.isfinite(band[0]) and math.isfinite(band[1]) and 0 <= band[0] < band[1]):
            raise ArgumentError(f"band must satisfy 0 <= w_lo < w_hi < inf, got {band!r}")

    par = PPFParametrization(Gs, n_terms, cap, band)
    obj = DampingObjective(par, band)
    rng = np.random.default_rng(seed)
    modes = light_modes(Gs)
    xs = start_points(par, modes, band, int(n_starts), rng)

    runs = multistart(obj, xs, progress=progress)
    ranked = sorted(runs, key=lambda r: -r["final"])

    chosen: dict[str, Any] | None = None
    failures = []
    for r in ranked[: min(3, len(ranked))]:
        cand = _assess(Gs, par, obj, r["x"], cap, family, int(order))
        if cand["status"] == "optimal":
            chosen = cand
            break
        failures.append(cand["reason"])
        chosen = chosen or cand
    assert chosen is not None  # at least one start ran (n_starts >= 1)
    reason = chosen["reason"]
    if chosen["status"] != "optimal":
        reason = "no candidate met every constraint: " + "; ".join(failures)
    lam_all = np.linalg.eigvals(par.closed_loop(chosen["x"]))
    lam_all = lam_all[lam_all.imag >= 0]
    r_all = np.abs(lam_all)
    inb = (r_all >= band[0]) & (r_all <= band[1]) & (r_all > 0)
    pin = lam_all[inb][np.argsort(r_all[inb])]
    olp = Gs.poles() if Gs.n else np.zeros(0, complex)
    return DampingDesign(
        status=chosen["status"],
        reason=reason,
        controller=chosen["C"],
        min_damping=chosen["min_damping"],
        band=band,
        lambda_dc=chosen["lambda_dc"],
        dc_loop_gain_max=cap,
        alpha_star=float(chosen["stability"].alpha_star),
        sni=chosen["sni"],
        stability=chosen["stability"],
        poles_in_band=pin,
        poles=lam_all,
        open_loop_poles=olp[olp.imag >= 0],
        family=family,
        order=int(order),
        parameters=chosen["parameters"],
        starts=[{"initial": r["initial"], "smooth": r["smooth"], "final": r["final"]} for r in runs],
        wall_time=time.perf_counter() - t0,
        details={
            "objective_evaluations": obj.evals,
            "n_terms": n_terms,
            "m": Gs.m,
            "n_starts": int(n_starts),
            "seed": seed,
            "x": chosen["x"],
        },
    )


def _assess(
    Gs: LTISystem,
    par: PPFParametrization,
    obj: DampingObjective,
    x: np.ndarray,
    cap: float,
    family: str,
    order: int,
):
    """Re-analyse one candidate on the full model: certify C, analyse the loop, check the cap."""
    from ..analysis.interconnection import feedback_stability

    p = par.params(x)
    A, B, Cm = ppf_matrices(p["w"], p["z"], p["g"], p["V"])
    C = as_system((A, B, Cm, np.zeros((par.m, par.m))), name=f"{family} controller (order {order})")
    lam_dc = float(np.max(np.linalg.eigvals(Gs.dcgain() @ C.dcgain()).real))
    sni_cert = certify(C, "sni")
    stab = feedback_stability(Gs, C)
    failed = []
    if sni_cert.verdict != "holds":
        failed.append(f"C is not certified SNI ({sni_cert.verdict})")
    if stab.verdict != "holds":
        failed.append(f"the loop is not certified internally stable ({stab.verdict})")
    if not lam_dc <= cap * (1 + 1e-9):
        failed.append(f"lambda_max(G(0)C(0)) = {lam_dc:.6g} exceeds the cap {cap:.6g}")
    if failed:
        status, reason = "infeasible", "; ".join(failed)
    else:
        status = "optimal"
        reason = (
            "C certified SNI, the loop certified internally stable"
            + (f" ({stab.theorem})" if stab.theorem else "")
            + f", lambda_max(G(0)C(0)) = {lam_dc:.6g} <= {cap:.6g}"
        )
    return {
        "status": status,
        "reason": reason,
        "C": C,
        "sni": sni_cert,
        "stability": stab,
        "lambda_dc": lam_dc,
        "min_damping": obj.exact(x),
        "parameters": {"w": p["w"], "z": p["z"], "g": p["g"], "V": p["V"], "dc_fraction": p["fraction"]},
        "x": x,
    }


@dataclass(frozen=True)
class PlantRequirements:
    """Written requirements of a damping design for a plant (a problem file's ``[requirements]``
    with ``objective = "min_damping"`` beside a ``[plant]``).

    Attributes
    ----------
    plant : LTISystem
        The NI plant G.
    options : dict
        Keyword arguments of :func:`synthesize_damping` (``band``, ``order``, ``family``,
        ``dc_loop_gain_max``, ``n_starts``, ``seed``).
    reference : LTISystem or None
        A controller to compare with (the problem's ``[controller]``, when given).
    """

    plant: LTISystem
    options: dict
    reference: LTISystem | None = None

    def synthesize(self, *, progress: bool = False) -> DampingDesign:
        """Run :func:`synthesize_damping` on these requirements.

        Parameters
        ----------
        progress : bool
            Show a progress bar over the starts.

        Returns
        -------
        DampingDesign
        """
        return synthesize_damping(self.plant, progress=progress, **self.options)


def plant_requirements_from_dict(
    table: Any, plant: LTISystem, *, file: str | None = None, reference: LTISystem | None = None
) -> PlantRequirements:
    """Read ``[requirements]`` of a damping design for ``plant``.

    Parameters
    ----------
    table : dict
        The ``[requirements]`` table: ``objective = "min_damping"`` and any of ``family``,
        ``order``, ``dc_loop_gain_max``, ``band = [w_lo, w_hi]``, ``n_starts``, ``seed``.
    plant : LTISystem
        The problem's plant.
    file : str, optional
        The problem file, named in errors.
    reference : LTISystem, optional
        The problem's ``[controller]``, reported beside the design.

    Returns
    -------
    PlantRequirements

    Raises
    ------
    ProblemError
        Naming the file, the table and the key of an unknown key or a value
        :func:`synthesize_damping` refuses.
    """
    return PlantRequirements(plant, plant_options_from_dict(table, file=file), reference)
