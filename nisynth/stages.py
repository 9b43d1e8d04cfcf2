"""The pipeline's stages as plain functions of a loaded problem.

Each stage returns ``{"result": ..., "json": dict, "text": str}``: the Python objects, a
JSON-ready summary (what ``--json`` prints and ``results.json`` stores) and a short text
for the terminal. Stages never touch the file system (plots are returned as figures).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .certify import certify
from .certify.certificate import to_jsonable

__all__ = ["certify_stage", "default_problem_files", "PROBLEMS_DIR"]

#: the shipped problem files (a checkout's ``problems/`` folder)
PROBLEMS_DIR = Path(__file__).resolve().parent.parent / "problems"
DEFAULT_PROBLEMS = ("paper_experiment1.toml", "paper_experiment2.toml")


def default_problem_files() -> list[Path]:
    """The reference problems shipped in ``problems/`` (the main job's default input)."""
    from .errors import ProblemError

    files = [PROBLEMS_DIR / f for f in DEFAULT_PROBLEMS]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise ProblemError(f"shipped reference problems not found: {missing}; pass problem files explicitly")
    return files


def certify_stage(system: Any, spec: Any) -> dict:
    """Certify ``system`` for every property x method of a :class:`~nisynth.problem.CertifySpec`."""
    certs = [certify(system, prop, method) for prop in spec.properties for method in spec.methods]
    table = [{"property": c.property, "method": c.method, "verdict": c.verdict} for c in certs]
    return {
        "certificates": certs,
        "json": {"certificates": [c.to_dict() for c in certs], "summary": to_jsonable(table)},
        "text": "\n".join(f"{c.property.upper():9s} {c.method:9s} {c.verdict}" for c in certs),
    }
