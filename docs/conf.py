"""Sphinx configuration: the API reference (autodoc + autosummary + numpydoc) and the Markdown pages.

Build (warnings are errors)::

    .venv/bin/python -m sphinx -W --keep-going -n -b html docs /tmp/nisynth-docs

No intersphinx: the build needs no network.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import nisynth  # noqa: E402

project = "nisynth"
author = "nisynth developers"
copyright = "nisynth developers, BSD-3-Clause"
version = release = nisynth.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

# -- autodoc / autosummary ----------------------------------------------------------------------------
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
autosummary_generate = False  # the API pages are written out; nothing is generated into the tree

# -- numpydoc -----------------------------------------------------------------------------------------
numpydoc_show_class_members = False  # methods are documented by autodoc's :members:
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- MyST (the Markdown pages docs/README.md, docs/theory.md, docs/numerics.md) ------------------------
myst_heading_anchors = 3

# -- HTML ---------------------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"nisynth {release}"


# -- public aliases -----------------------------------------------------------------------------------
# Every object is documented once, under its first public name (``nisynth.Network``, then the
# subpackage pages for the names not re-exported at the top level). Docstrings also cite objects by
# their other public spellings (``nisynth.network.Network``, ``nisynth.lti.as_system``) or by the module
# that defines them (``nisynth.analysis.kstar.kstar``); those names are registered as aliases of the
# documented entry so that the cross-references resolve under ``-n`` (nitpicky).
PUBLIC_MODULES = (
    "nisynth",
    "nisynth.certify",
    "nisynth.analysis",
    "nisynth.synthesis",
    "nisynth.sim",
    "nisynth.campaigns",
    "nisynth.proofs",
    "nisynth.lti",
    "nisynth.network",
    "nisynth.errors",
    "nisynth.problem",
    "nisynth.results",
    "nisynth.tolerances",
)


def _spellings() -> dict[int, list[str]]:
    """``id(obj) -> [public names..., defining-module name]`` for the public classes and functions."""
    import importlib
    import inspect

    out: dict[int, list[str]] = {}
    for modname in PUBLIC_MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                names = out.setdefault(id(obj), [])
                for full in (f"{modname}.{name}", f"{obj.__module__}.{obj.__qualname__}"):
                    if full not in names:
                        names.append(full)
    return out


def _register_aliases(app, env) -> None:
    from sphinx.domains.python import ObjectEntry

    objects = env.get_domain("py").objects
    for names in _spellings().values():
        documented = [n for n in names if n in objects and not objects[n].aliased]
        if len(documented) != 1:
            continue
        canonical = documented[0]
        prefix = canonical + "."
        members = {
            k[len(canonical) :]: v for k, v in objects.items() if k == canonical or k.startswith(prefix)
        }
        for alias in names:
            for suffix, entry in members.items():
                entry_alias = ObjectEntry(entry.docname, entry.node_id, entry.objtype, True)
                objects.setdefault(alias + suffix, entry_alias)


def setup(app):
    app.connect("env-check-consistency", _register_aliases)
