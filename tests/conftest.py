"""Test configuration: hypothesis profiles, and the session's designs of the shipped synthesis problems.

``CI`` set (as ``.ci/run`` is run) selects the ``ci`` profile: derandomized, so a CI run is
reproducible and cannot fail on a draw that the previous run did not make. Everywhere else the
default profile explores new examples on every run (and keeps failures in the example database),
which is how new counterexamples are found: run the suite locally, or the ``slow`` heavy sweeps.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def shipped_design():
    """The design of a shipped synthesis problem (``problems/<name>``), synthesized once per session.

    Synthesizing a shipped problem takes tens of seconds; several tests need the same design (the
    rows it must beat, the JSON of ``nisynth run``), so they share one. The function also gives the
    design's requirements' source, so a test can check it is the problem it asked for.
    """
    from pathlib import Path

    from nisynth.problem import load_problem
    from nisynth.synthesis.design import synthesize  # the defining module: never a test's stand-in

    root = Path(__file__).resolve().parents[1] / "problems"
    cache: dict = {}

    def get(name: str):
        if name not in cache:
            cache[name] = synthesize(load_problem(root / name).requirements, progress=False)
        return cache[name]

    return get


@pytest.fixture(scope="session")
def synthesis_sharer(shipped_design):
    """``apply(monkeypatch)``: make ``synthesize`` of a shipped problem return the session's design of
    that problem (any other requirements are synthesized as usual). For fixtures of any scope."""
    from pathlib import Path

    import nisynth
    import nisynth.synthesis

    problems = Path(__file__).resolve().parents[1] / "problems"
    real = nisynth.synthesis.synthesize

    def cached(req, **kw):
        name = Path(getattr(req, "source", "") or "").name
        if name.startswith("synth_") and (problems / name).is_file() and set(kw) <= {"progress"}:
            return shipped_design(name)
        return real(req, **kw)

    def apply(mp) -> None:
        mp.setattr(nisynth.synthesis, "synthesize", cached)
        mp.setattr(nisynth, "synthesize", cached)

    return apply


@pytest.fixture
def share_synthesis(monkeypatch, synthesis_sharer):
    """Make ``synthesize`` of a shipped problem return the session's design of that problem, for
    tests of what is built around a synthesis (the README's code and commands, the report's JSON);
    the optimizer run itself is checked by test_synthesis."""
    synthesis_sharer(monkeypatch)
