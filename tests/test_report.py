"""The main job's report: generated for the shipped problems, self-contained, numbers equal to
the Python API's, and rendered by a real browser (headless Chromium) without errors."""

from __future__ import annotations

import base64
import json
import math
import shutil
import subprocess
from html.parser import HTMLParser
from io import BytesIO

import matplotlib.image as mpimg
import numpy as np
import pytest

import nisynth as ni
from nisynth.report import run_report
from nisynth.stages import default_problem_files

pytestmark = pytest.mark.slow  # the report runs every stage of the shipped problems


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.ids, self.anchors = [], [], set(), []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag in ("link", "script") and (a.get("href") or a.get("src")):
            self.links.append(a.get("href") or a.get("src"))
        if tag == "a" and a.get("href", "").startswith("#"):
            self.anchors.append(a["href"][1:])


@pytest.fixture(scope="module")
def report(tmp_path_factory, synthesis_sharer):
    """The main job's report on the shipped defaults (the synthesis is the session's design of the
    shipped problem; the optimizer itself is checked by test_synthesis)."""
    out = tmp_path_factory.mktemp("report")
    with pytest.MonkeyPatch.context() as mp:
        synthesis_sharer(mp)
        res = run_report(default_problem_files(), out, progress=False)
    return out, res


def test_report_files_exist(report):
    out, res = report
    assert (out / "report.html").is_file() and (out / "results.json").is_file()
    assert len(res["figures"]) >= 8
    assert all(p.is_file() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in res["figures"])


def test_html_parses_and_every_figure_is_embedded(report):
    out, res = report
    p = _Collect()
    p.feed((out / "report.html").read_text(encoding="utf-8"))
    assert len(p.imgs) == len(res["figures"])
    assert not p.links, f"external resources referenced: {p.links}"
    for src in p.imgs:
        assert src.startswith("data:image/png;base64,")
        img = mpimg.imread(BytesIO(base64.b64decode(src.split(",", 1)[1])), format="png")
        assert img.shape[0] > 50 and img.shape[1] > 50 and float(np.std(img)) > 0.01
    missing = [a for a in p.anchors if a not in p.ids]
    assert not missing, f"summary links to missing sections {missing}"


def test_results_json_equals_the_python_api(report):
    out, _ = report
    data = json.loads((out / "results.json").read_text())
    for f in default_problem_files():
        prob = ni.load_problem(f)
        st = data["problems"][prob.name]["stages"]
        ks = ni.kstar(prob.controller, prob.network)
        assert st["analyse"]["kstar"]["value"] == pytest.approx(ks.value, rel=1e-12)
        got = {(c["property"], c["method"]): c["verdict"] for c in st["certify"]["certificates"]}
        for prop in prob.certify.properties:
            for method in prob.certify.methods:
                assert got[(prop, method)] == ni.certify(prob.controller, prop, method).verdict
        k = st["analyse"]["k"]
        mg = ni.margins(prob.controller, prob.network, k)
        assert st["analyse"]["margins"]["dm"] == pytest.approx(mg.dm, rel=1e-9)
        assert st["analyse"]["margins"]["gm"] == pytest.approx(mg.gm, rel=1e-9)
        sim = ni.simulate(prob)
        t_set = st["simulate"]["metrics"]["settling_time"]
        assert (t_set is None and sim.metrics.settling_time is None) or t_set == pytest.approx(
            sim.metrics.settling_time, rel=1e-12
        )
        proofs = {p["claim"]: p["verdict"] for p in st["prove"]["proofs"]}
        assert proofs and all(v == "holds" for v in proofs.values())
        assert math.isfinite(data["seconds"])


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


CHROME_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def test_report_renders_in_headless_chromium(report, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip(
            "Chromium is not installed here (.ci/run installs Debian's chromium); "
            "cannot render the report in a browser"
        )
    out, res = report
    url = (out / "report.html").as_uri()
    base = [exe, *CHROME_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(
        base + ["--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom", url],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    n = len(res["figures"])
    assert f'data-images="{n}/{n}"' in dom.stdout, "not every image decoded in the browser"
    console_errors = [
        ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln and ("Uncaught" in ln or "Error" in ln)
    ]
    assert not console_errors, console_errors
    shot = tmp_path / "shot.png"
    r = subprocess.run(
        base + ["--window-size=1200,2000", f"--screenshot={shot}", url],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and shot.is_file(), r.stderr[-2000:]
    img = mpimg.imread(shot)
    assert img.shape[0] >= 1000 and float(np.std(img[..., :3])) > 0.02, "screenshot is blank"
