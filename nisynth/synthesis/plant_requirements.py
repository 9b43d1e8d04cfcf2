"""Reading a problem file's ``[requirements]`` table of a damping design for a plant.

A problem with a ``[plant]`` and ``[requirements] objective = "min_damping"`` asks for
``synthesize_damping``; the table's other keys (:data:`PLANT_REQUIREMENT_KEYS`) are its keyword
arguments. :func:`plant_options_from_dict` checks every key and value when the file is loaded (a
bad file fails then, not after minutes of optimization), with a ``ProblemError`` naming the file,
the table and the key, and returns the keyword arguments; ``plant_requirements_from_dict`` in
``nisynth.synthesis.plant`` pairs them with the plant in a ``PlantRequirements``.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import ProblemError
from .ppf import FAMILIES

#: keys of a problem file's ``[requirements]`` table for a plant (objective "min_damping")
PLANT_REQUIREMENT_KEYS = ("objective", "family", "order", "dc_loop_gain_max", "band", "n_starts", "seed")


def plant_options_from_dict(table: Any, *, file: str | None = None) -> dict[str, Any]:
    """Check a ``[requirements]`` table of a damping design; return its keyword arguments.

    Parameters
    ----------
    table : dict
        The ``[requirements]`` table: ``objective = "min_damping"`` and any of ``family``,
        ``order``, ``dc_loop_gain_max``, ``band = [w_lo, w_hi]``, ``n_starts``, ``seed``.
    file : str, optional
        The problem file, named in errors.

    Returns
    -------
    dict
        The table without ``objective``, ``band`` as a tuple of floats: keyword arguments of
        ``synthesize_damping``.

    Raises
    ------
    ProblemError
        Naming the file, the table and the key of an unknown key or a value
        ``synthesize_damping`` refuses.
    """
    if not isinstance(table, dict):
        raise ProblemError(f"must be a table, got {type(table).__name__}", file=file, section="requirements")
    for key in table:
        if key not in PLANT_REQUIREMENT_KEYS:
            raise ProblemError(
                f"unknown key for a plant damping design; known: {list(PLANT_REQUIREMENT_KEYS)}",
                file=file,
                section="requirements",
                key=key,
            )
    opts = {k: v for k, v in table.items() if k != "objective"}
    if "band" in opts:
        b = opts["band"]
        if not (isinstance(b, list) and len(b) == 2 and all(isinstance(x, (int, float)) for x in b)):
            raise ProblemError(
                f"band must be [w_lo, w_hi] in rad/s, got {b!r}",
                file=file,
                section="requirements",
                key="band",
            )
        opts["band"] = (float(b[0]), float(b[1]))
    # validate every value now (a bad file fails at load time, not after minutes of work)
    checks = {
        "family": lambda v: v in FAMILIES,
        "order": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 2 and v % 2 == 0,
        "dc_loop_gain_max": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1,
        "n_starts": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1,
        "seed": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "band": lambda v: math.isfinite(v[1]) and 0 <= v[0] < v[1],
    }
    need = {
        "family": f"one of {list(FAMILIES)}",
        "order": "an even integer >= 2 (two states per PPF term)",
        "dc_loop_gain_max": "a number in (0, 1) (the Lanzon-Petersen theorem needs lambda_max(G(0)C(0)) < 1)",
        "n_starts": "a positive integer",
        "seed": "an integer",
        "band": "0 <= w_lo < w_hi < inf",
    }
    for key, ok in checks.items():
        if key in opts and not ok(opts[key]):
            raise ProblemError(
                f"must be {need[key]}, got {table[key]!r}", file=file, section="requirements", key=key
            )
    return opts
