"""The README's Python tour runs as written, and its stated numbers are what nisynth computes."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


@pytest.mark.slow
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
    fb = ns["fb"]
    assert fb.holds and fb.theorem == "lanzon-petersen-2008"
    assert fb.alpha_star == pytest.approx(1 / fb.dc_loop_gain, rel=1e-9)


def test_readme_gives_the_two_commands_ci_runs():
    text = README.read_text()
    ci = (README.parent / ".ci" / "run").read_text()
    test_cmd = (
        "python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' && .venv/bin/python -m pytest -q"
    )
    assert test_cmd in text and test_cmd in ci
    assert "python3 -m venv .venv && .venv/bin/pip install -q -e . && .venv/bin/nisynth run" in text


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


@pytest.mark.slow
def test_readme_synthesis_and_campaign_block_runs(monkeypatch, share_synthesis):
    monkeypatch.chdir(README.parent)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    blocks = _python_blocks()
    assert len(blocks) >= 2, "README lost its synthesis/campaign example"
    ns: dict = {}
    exec(compile("import nisynth as ni\n" + blocks[1], "README.md", "exec"), ns)  # noqa: S102
    assert ns["des"].status == "optimal"
    assert all(c.holds for c in ns["des"].certificates)
    assert ns["res"].summary()["scenarios"] > 0


def _cli_examples() -> list[list[str]]:
    """Every ``nisynth ...`` line of the README's command-line block, optional ``[...]`` parts dropped."""
    import shlex

    text = README.read_text()
    block = text[text.index("Command line") :]
    block = re.search(r"```bash\n(.*?)```", block, flags=re.S).group(1)
    out = []
    for line in block.splitlines():
        line = re.sub(r"\[[^\]]*\]", "", line).strip()
        if line.startswith("nisynth "):
            out.append(shlex.split(line)[1:])
    return out


CLI_EXAMPLES = _cli_examples()
_FAST = {"certify", "kstar", "analyse"}


def _cli_params():
    """Each README command as written and, for the quick commands, in the other output form (a
    heavy command -- a synthesis, a simulation, a campaign, a report -- runs once, as written; its
    other output form prints the same result through its explain() or to_dict(), which the stage
    tests cover)."""
    for argv in CLI_EXAMPLES:
        written = "--json" in argv
        for as_json in (False, True):
            if argv[0] not in _FAST and as_json != written:
                continue
            marks = () if argv[0] in _FAST else (pytest.mark.slow,)
            form = "json" if as_json else "text"
            yield pytest.param(argv, as_json, marks=marks, id=f"{form}-{' '.join(argv)}")


def test_readme_lists_every_subcommand():
    assert {a[0] for a in CLI_EXAMPLES} >= {
        "certify",
        "kstar",
        "analyse",
        "prove",
        "simulate",
        "synthesize",
        "campaign",
        "run",
    }


@pytest.mark.parametrize("argv, as_json", list(_cli_params()))
def test_readme_cli_example_runs(argv, as_json, tmp_path, monkeypatch, capsys, share_synthesis):
    """Each README command works as written, with and without ``--json`` (one JSON object on stdout)."""
    import json

    from nisynth.cli import main

    monkeypatch.setenv("MPLBACKEND", "Agg")
    root = README.parent
    args = [str(root / a) if a.startswith("problems/") else a for a in argv]
    args = [a for a in args if a != "--json"] + (["--json"] if as_json else [])
    if "--out" in args:  # outputs go to a fresh folder, never into the repository
        i = args.index("--out")
        args[i + 1] = str(tmp_path / args[i + 1])
    monkeypatch.chdir(tmp_path)
    code = main(args)
    out = capsys.readouterr().out
    assert code == 0, out
    if as_json:
        payload = json.loads(out)
        assert isinstance(payload, dict) and payload
    else:
        assert out.strip()


def test_floor_constraints_pin_every_declared_lower_bound():
    """constraints/floor.txt holds exactly the lower bound of every runtime dependency."""
    import tomllib

    root = README.parent
    deps = tomllib.loads((root / "pyproject.toml").read_text())["project"]["dependencies"]
    floors = {}
    for line in (root / "constraints" / "floor.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, ver = line.split("==")
            floors[name.strip().lower()] = ver.strip().removesuffix(".*")
    declared = {}
    for d in deps:
        m = re.fullmatch(r"([A-Za-z0-9_.\-]+)(?:\[[^\]]*\])?>=([0-9.]+)", d.replace(" ", ""))
        assert m, f"dependency {d!r} has no lower bound"
        declared[m.group(1).lower()] = m.group(2)
    assert floors == declared


def test_developing_md_floor_commands_are_the_ci_commands():
    root = README.parent
    ci = (root / ".ci" / "run").read_text()
    dev = (root / "DEVELOPING.md").read_text()
    floor_install = ".venv-floor/bin/pip install -q -c constraints/floor.txt -e '.[test]'"
    for cmd in ("python3 -m venv .venv-floor", floor_install, '-m pytest -q -m "not slow"'):
        assert cmd in dev and cmd in ci, cmd
    assert '-m pytest -q -m "not slow"' in README.read_text()
