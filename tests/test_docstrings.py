"""Every public function, class and method documents every parameter (numpydoc conventions).

Modelled on python-control's ``control/tests/docstrings_test.py``. The public callables are the
functions and classes in ``nisynth.__all__`` and in the ``__all__`` of the public subpackages and
modules, and the public methods those classes define. Each docstring is parsed with
``numpydoc.docscrape`` and must have

* a summary line;
* every parameter of the signature in its Parameters or Other Parameters section, except
  ``self`` / ``cls`` and private parameters (a leading underscore: internal state such as a
  dataclass's cache field); ``*args`` / ``**kwargs`` may be written with or without the stars;
* no documented parameter that the signature lacks; keyword arguments that a ``**kwargs``
  parameter passes on may be documented in Other Parameters.

A class documents its constructor's parameters in the class docstring (numpydoc), not on
``__init__``; a dataclass field may be documented under Attributes instead, since it is its own
constructor parameter. Classes whose constructor is inherited from a builtin class (the exceptions
in :mod:`nisynth.errors`) have no constructor parameters to document.

A last test checks that the API reference (``docs/api/*.rst``) names every public name.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import warnings
from pathlib import Path

import pytest
from numpydoc import docscrape  # noqa: E402 - in the test extra

ROOT = Path(__file__).resolve().parents[1]


def _docs_conf():
    """The Sphinx configuration module (``docs/conf.py``), the one home of the public namespaces."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("nisynth_docs_conf", ROOT / "docs" / "conf.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


#: the public namespaces; a callable is named by the first of these that exports it
PUBLIC_MODULES = _docs_conf().PUBLIC_MODULES


def _public_names() -> list[tuple[str, str, object]]:
    """``(module, name, object)`` for every name in the public modules' ``__all__``."""
    out = []
    for modname in PUBLIC_MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            out.append((modname, name, getattr(mod, name)))
    return out


def _own_methods(cls: type) -> list[tuple[str, object]]:
    """Public methods (functions, class and static methods) that nisynth classes in ``cls``'s MRO
    define; properties, dunder methods and anything inherited from outside nisynth are left out."""
    seen: dict[str, object] = {}
    for klass in cls.__mro__:
        if not klass.__module__.startswith("nisynth"):
            continue
        for name, attr in vars(klass).items():
            if name.startswith("_") or name in seen:
                continue
            if isinstance(attr, classmethod | staticmethod):
                seen[name] = attr.__func__
            elif inspect.isfunction(attr):
                seen[name] = attr
    return list(seen.items())


def public_callables() -> dict[str, object]:
    """``qualified public name -> function or class``, each object once, in the order of the
    public modules' ``__all__``; the methods follow their class."""
    out: dict[str, object] = {}
    ids: set[int] = set()
    for modname, name, obj in _public_names():
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or id(obj) in ids:
            continue
        ids.add(id(obj))
        out[f"{modname}.{name}"] = obj
        if inspect.isclass(obj):
            for mname, meth in _own_methods(obj):
                if id(meth) not in ids:
                    ids.add(id(meth))
                    out[f"{modname}.{name}.{mname}"] = meth
    return out


def _documented(entries) -> list[str]:
    """Parameter names of numpydoc ``Parameter`` entries (``x, y : float`` names two)."""
    names = []
    for entry in entries:
        for part in entry.name.split(","):
            part = part.strip().replace("\\", "").lstrip("*")
            if part:
                names.append(part)
    return names


def _constructor_inherited(cls: type) -> bool:
    """True when ``cls`` takes both ``__init__`` and ``__new__`` from a builtin class (``object``,
    ``Exception``): then its constructor has no parameters of its own to document."""
    for attr in ("__init__", "__new__"):
        for klass in cls.__mro__:
            if attr in vars(klass):
                if klass.__module__ != "builtins":
                    return False
                break
    return True


def check_docstring(obj: object, name: str | None = None) -> list[str]:
    """Problems with ``obj``'s docstring (empty when it is complete); each names ``obj``."""
    name = name or getattr(obj, "__qualname__", repr(obj))
    if not (inspect.getdoc(obj) or "").strip():  # an override inherits its base's docstring, as in Sphinx
        return [f"{name}: no docstring"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns about sections it does not know
        doc = docscrape.ClassDoc(obj, config={}) if inspect.isclass(obj) else docscrape.FunctionDoc(obj)
    problems = []
    if not "".join(doc["Summary"]).strip():
        problems.append(f"{name}: no summary line")

    if inspect.isclass(obj) and _constructor_inherited(obj):
        return problems
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # builtins without a signature
        return problems
    params = list(sig.parameters.values())
    is_method = not inspect.isclass(obj) and "." in getattr(obj, "__qualname__", "")
    if is_method and params and params[0].name in ("self", "cls"):
        params = params[1:]
    wanted = [p.name for p in params if not p.name.startswith("_")]
    var_kw = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params)

    main = _documented(doc["Parameters"])
    other = _documented(doc["Other Parameters"])
    documented = main + other
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        documented += _documented(doc["Attributes"])

    for p in wanted:
        if p not in documented:
            problems.append(f"{name}: parameter {p!r} is not documented")
    for p in main + (other if not var_kw else []):
        if p not in wanted:
            problems.append(f"{name}: documented parameter {p!r} is not in the signature")
    return problems


CALLABLES = public_callables()


def test_collects_the_public_api():
    """The collection sees the top-level API, the subpackages and the methods of public classes."""
    names = set(CALLABLES)
    for expected in (
        "nisynth.certify",
        "nisynth.Network",
        "nisynth.Network.lambda_max",
        "nisynth.sim.closed_loop_matrix",
        "nisynth.campaigns.run_scenario",
        "nisynth.lti.exact_siso",
    ):
        assert expected in names, expected
    assert len(CALLABLES) > 150


@pytest.mark.parametrize("name", list(CALLABLES))
def test_docstring_documents_parameters(name):
    problems = check_docstring(CALLABLES[name], name)
    assert not problems, "\n".join(problems)


def _bad(a, b, *args, c=1, **kwargs):
    """Do something.

    Parameters
    ----------
    a : int
        Documented.
    d : float
        Not a parameter.
    """


def _no_summary(x):
    """
    Parameters
    ----------
    x : int
        Documented.
    """


class _BadClass:
    """A class whose constructor parameter is not documented."""

    def __init__(self, size):
        self.size = size

    def grow(self, by, *, twice=False):
        """Grow.

        Parameters
        ----------
        by : int
            Amount.
        *args
            Not in the signature.
        """


def _good(a, *args, b=None, **kwargs):
    """Do something well.

    Parameters
    ----------
    a : int
        First.
    *args : float
        More.
    b : str, optional
        Keyword.
    **kwargs
        Passed on.

    Other Parameters
    ----------------
    tol : float
        Passed on through ``kwargs``.
    """


def test_checker_reports_problems():
    """The checker can fail: it names the callable and the missing or extra parameter."""
    problems = check_docstring(_bad, "_bad")
    assert "_bad: parameter 'b' is not documented" in problems
    assert "_bad: parameter 'args' is not documented" in problems
    assert "_bad: parameter 'c' is not documented" in problems
    assert "_bad: parameter 'kwargs' is not documented" in problems
    assert "_bad: documented parameter 'd' is not in the signature" in problems
    assert not any("'a'" in p for p in problems)
    assert check_docstring(_no_summary, "_no_summary") == ["_no_summary: no summary line"]
    assert check_docstring(_BadClass, "_BadClass") == ["_BadClass: parameter 'size' is not documented"]
    assert set(check_docstring(_BadClass.grow, "grow")) == {
        "grow: parameter 'twice' is not documented",
        "grow: documented parameter 'args' is not in the signature",
    }
    assert check_docstring(_good, "_good") == []
    assert check_docstring(lambda: None, "anon") == ["anon: no docstring"]


def test_api_reference_names_every_public_name():
    """``docs/api/*.rst`` lists every name of the public modules' ``__all__`` (as an autodoc
    directive or an autosummary entry), so the reference cannot silently fall behind."""
    text = "\n".join(p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs" / "api").glob("*.rst")))
    listed = set(re.findall(r"^\.\. auto\w+:: (\S+)|^   ~?(\S+)$", text, re.MULTILINE))
    listed = {a or b for a, b in listed}
    pages = {p.stem for p in (ROOT / "docs" / "api").glob("*.rst")}
    missing = []
    for modname, name, _ in _public_names():
        page = "nisynth" if modname == "nisynth" else modname.split(".")[1]
        if page not in pages:
            missing.append(f"{modname}: no page docs/api/{page}.rst")
        elif name not in listed and f"nisynth.{name}" not in listed:
            missing.append(f"{modname}.{name}")
    assert not missing, missing
