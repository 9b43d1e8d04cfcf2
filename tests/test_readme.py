"""The README's Python tour runs as written, and its stated numbers are what nisynth computes."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_tour_runs(monkeypatch):
    monkeypatch.chdir(README.parent)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "README has no python tour"
    ns: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), ns)  # noqa: S102 - the README's own example
    assert ns["cert"].holds
    assert ns["ks"].value == pytest.approx(6.181872146, rel=1e-9)
    assert ns["ks"].gain_margin == pytest.approx(27.28810387, rel=1e-9)


def test_readme_gives_the_two_commands_ci_runs():
    text = README.read_text()
    ci = (README.parent / ".ci" / "run").read_text()
    test_cmd = ("python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' "
                "&& .venv/bin/python -m pytest -q")
    assert test_cmd in text and test_cmd in ci
    assert "python3 -m venv .venv && .venv/bin/pip install -q -e . && .venv/bin/nisynth run" in text
