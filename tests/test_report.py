"""The report page (figures/index.html): the HTML builder on small frames, the stages
that write it, and the page itself in a real browser (the system Chromium, driven by
Playwright; skipped, saying why, when either is missing)."""

import os
import re
import shutil
import types
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

from pipeline.results import report, report_io
from pipeline.results.report_assets import FIGURES, captions_from_tex
from tests.conftest import ROOT

FIGURES_DIR = ROOT / "figures"
PAPER_TEX = [ROOT.parent / "shared" / "paper" / "seed-paper.tex",
             Path("/work/shared/paper/seed-paper.tex")]
NASTY = 'beats <script>alert("x")</script> & "quoted" \'too\''


def claims_frame(**extra) -> pd.DataFrame:
    frame = pd.DataFrame({
        "claim": ["sim_train: MADQN needs fewer steps", "shielding lowers the circle RMS",
                  "MADQN beats open-loop KMOC: payload circle", NASTY],
        "passed": [False, True, True, False],
        "detail": ["steps 10230 vs 7426", "RMS 0.26 vs 0.64", "RMS 0.26 vs 2.27", NASTY],
        "verdict": ["contradicted", "holds", "holds", "inconclusive"],
        "effect": [-2803.6, 0.379, 2.01, 0.1], "margin_low": [-4457.0, 0.344, 1.96, -0.2],
        "margin_high": [-1149.0, 0.414, 2.06, 0.4], "n_seeds": [5, 5, 5, 5],
        "counted": ["claim", "claim", "sensitivity", "claim"],
        "deviation": ["reading item 2: fewer steps", "", "", NASTY]})
    for k, v in extra.items():
        frame[k] = v
    return frame


def results_frame() -> pd.DataFrame:
    return pd.DataFrame({
        "experiment": ["trajectory", "payload"], "condition": ["circle/shield", "point/0g"],
        "metric": ["rms", "rms"], "reported": [0.31, 0.22], "reproduced": [0.263, 0.232],
        "ci_low": [0.255, 0.217], "ci_high": [0.272, 0.246], "n_seeds": [5, 5],
        "ratio": [0.85, 1.05], "ratio_low": [0.807, 0.947], "ratio_high": [0.893, 1.16],
        "verdict": ["reproduced", "contradicted"], "reported_in_pi": [False, True],
        "deviation": ["", NASTY]})


class Rows(HTMLParser):
    """Counts each table's body rows and collects every tag with its attributes."""

    def __init__(self):
        super().__init__()
        self.table, self.in_body, self.rows, self.tags = None, False, {}, []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        if tag == "table":
            self.table = attrs.get("id")
        elif tag == "tbody":
            self.in_body = True
        elif tag == "tr" and self.in_body and self.table:
            self.rows[self.table] = self.rows.get(self.table, 0) + 1

    def handle_endtag(self, tag):
        if tag == "tbody":
            self.in_body = False


def parse(page: str) -> Rows:
    p = Rows()
    p.feed(page)
    return p


def test_one_row_per_claim_with_its_verdict_word():
    claims = claims_frame()
    page = report.build_page(results_frame(), claims, provenance={"commit": "abc1234"})
    parsed = parse(page)
    assert parsed.rows == {"claims-table": 4, "numbers-table": 2}
    # the counted claims only: 3 of the 4 rows (the sensitivity row is beside them)
    assert "Of the paper's 3 counted statements, 1 hold, 1 are inconclusive, 1 are " \
           "contradicted" in page
    # the commit is this host's: a placeholder the page's script fills from host.js
    assert "over 5 seeds per stage (commit <code data-host=\"commit\">abc1234</code>" in page
    for word in ("holds", "contradicted", "inconclusive", "reproduced"):
        assert re.search(rf'<span class="v \w+">{word}</span>', page), word
    rows = [a for t, a in parsed.tags if t == "tr" and "data-verdict" in a]
    assert [r["data-counted"] for r in rows[:4]] == list(claims["counted"])
    assert [r["data-stage"] for r in rows[:4]] == ["sim_train", "trajectory", "payload", "all"]


def test_text_is_escaped():
    page = report.build_page(results_frame(), claims_frame(),
                             deviations=[{"claim": "beats", "reason": NASTY}])
    assert page.count("<script>") == 1  # the page's own
    assert "alert(&quot;x&quot;)" in page and "&lt;script&gt;" in page
    assert "&#x27;too&#x27;" in page
    # the deviation is linked, its text on hover in an escaped attribute
    links = [a for t, a in parse(page).tags if t == "a" and a.get("href") == "#deviation-1"]
    assert len(links) == 2 and links[0]["title"] == NASTY


def test_the_paper_columns_when_present():
    claims = claims_frame(id=["sim_fewer", "shield_rms", "shield_rms", "x"],
                          quote=["shorter training time", "Shielding improved", None, "q"],
                          section=["III", "IV-C", None, "-"],
                          figure=["fig04_rewards", "fig07_trajectory", None, "nope"],
                          stage=["sim_train", "trajectory", "nitinol, payload", "tables"])
    page = report.build_page(results_frame(), claims)
    assert '<span class="quote">shorter training time</span> (Sec. III)' in page
    tags = parse(page).tags
    ids = [a["id"] for t, a in tags if t == "tr" and "data-verdict" in a and "id" in a]
    assert ids == ["claim-sim-fewer", "claim-shield-rms", "claim-shield-rms-3", "claim-x"]
    stages = [a["data-stage"] for t, a in tags if t == "tr" and "data-counted" in a]
    assert stages == ["sim_train", "trajectory", "nitinol payload", "tables"]
    hrefs = {a["href"] for t, a in tags if t == "a"}
    assert {"#fig-fig04-rewards", "#fig-fig07-trajectory", "#claim-sim-fewer"} <= hrefs
    # without the columns the stage and the figure follow from the claim's wording
    plain = parse(report.build_page(results_frame(), claims_frame())).tags
    assert "#fig-fig07-trajectory" in {a["href"] for t, a in plain if t == "a"}
    # an older claims.csv without counted or n_seeds still makes a page, every row counted
    old = report.build_page(results_frame(), claims_frame().drop(columns=["counted",
                                                                          "n_seeds"]))
    assert "Of the paper's 4 counted statements" in old
    assert parse(old).rows["claims-table"] == 4 and 'data-counted="claim"' in old


def test_the_robustness_map_as_a_grid():
    page = report.build_page(results_frame(), claims_frame())
    assert "The robustness map: not run" in page
    grid = pd.DataFrame({
        "claim": ["A", "B", "A", "B"], "assumption": ["delay_steps"] * 4,
        "value": [0, 0, 1, 1], "holds": [True, False, False, False],
        "margin": [0.5, -0.1, -0.2, float("nan")],
        "level": ["default", "default", "high", "high"]})
    page = report.build_page(results_frame(), claims_frame(), robustness=grid,
                             robustness_md="## Reading\n\n- A: holds at **default**.",
                             robustness_provenance={"commit": "c30b4bd"})
    cells = [a for t, a in parse(page).tags if t == "td" and "title" in a]
    assert [c["title"] for c in cells] == [
        "A; default: holds, margin +0.5", "A; delay_steps = 1: fails, margin -0.2",
        "B; default: fails, margin -0.1", "B; delay_steps = 1: fails, margin -"]
    assert cells[1]["class"] == "bad flip" and cells[3]["class"] == "bad"
    assert "<li>A: holds at <b>default</b>.</li>" in page and "c30b4bd" in page


def test_captions_are_the_papers():
    tex = next((p for p in PAPER_TEX if p.exists()), None)
    if tex is None:
        pytest.skip(f"the paper's tex is not at {', '.join(map(str, PAPER_TEX))}")
    found = captions_from_tex(tex.read_text())
    for fig in FIGURES:
        if fig.label is not None:
            assert found[fig.label] == (fig.number, fig.caption), fig.file
            assert fig.file.startswith(f"fig{fig.number:02d}_")


def _published(tmp_path: Path) -> Path:
    out = tmp_path / "out"
    out.mkdir()
    for f in FIGURES_DIR.glob("*"):
        if f.suffix in (".csv", ".png") and not f.name.startswith("robustness"):
            shutil.copy2(f, out / f.name)
    return out


def test_publish_report_writes_the_page_beside_the_tables(make_cfg, tmp_path):
    out = _published(tmp_path)
    cfg = make_cfg(f"figures.out_dir={out}", f"cache.dir={tmp_path}/cache")
    entry = types.SimpleNamespace(stage="all", key="k" * 20, manifest={
        "upstream": {"trajectory": "t" * 20}, "created_unix_s": 1.7e9, "code": "c0de",
        "versions": {"torch": "2.13.0"}})
    page = report_io.publish_report(entry, cfg).read_text()
    assert (out / "index.html").exists()
    assert page.count("data:image/png;base64,") == sum((out / f"{f.file}.png").exists()
                                                       for f in FIGURES)
    assert "The robustness map: not run" in page and "k" * 20 in page
    assert "<code>" + "t" * 20 + "</code>" in page
    # what only this host knows is beside the page, not in it (the page is the same anywhere)
    host = (out / "host.js").read_text()
    assert "entry not in this cache" in host and "entry not in this cache" not in page
    assert report_io.host() in host and report_io.host() not in page


def test_the_all_and_report_stages_publish_the_page(make_cfg, monkeypatch, tmp_path):
    from pipeline.engine import cache, registry
    from pipeline.results import provenance
    from pipeline.stages import all as all_stage
    from pipeline.stages import report as report_stage

    calls = []
    monkeypatch.setattr(provenance, "publish", lambda e, c: calls.append(("files", e)) or [])
    monkeypatch.setattr(report_io, "publish_report",
                        lambda e, c: calls.append(("page", e)) or Path("index.html"))
    monkeypatch.setattr(cache.Cache, "lookup", lambda self, stage, key: f"{stage}:{key}")
    cfg = make_cfg(f"cache.dir={tmp_path}")
    assert all_stage.publish("all-entry", cfg) == [Path("index.html")]
    entry = types.SimpleNamespace(manifest={"meta": {"figures_key": "f1"}})
    assert report_stage.publish(entry, cfg) == [Path("index.html")]
    assert calls == [("files", "all-entry"), ("page", "all-entry"), ("files", "figures:f1"),
                     ("page", "figures:f1")]
    assert report_stage.upstream(cfg) == ["figures"] and "report" in registry.STAGE_NAMES


def chromium() -> str | None:
    for name in (os.environ.get("CHROMIUM", ""), "chromium", "chromium-browser"):
        path = shutil.which(name) if name else None
        if path:
            return path
    return None


def test_the_page_in_a_browser(tmp_path):
    """The committed figures/ as a page from file://: nothing fetched, no console error,
    one row per claim, the verdict filter, sorting, print to PDF. With UPDATE_REPORT_PNG=1
    its screenshot becomes figures/report.png (the README's picture of the page; `make
    report-png` after `make figures`), so that `make test` leaves the checkout as it was."""
    playwright = pytest.importorskip("playwright.sync_api",
                                     reason="playwright is not installed (make setup)")
    exe = chromium()
    if exe is None:
        pytest.skip("no chromium executable (Debian package chromium; make setup installs it)")
    results, claims = report_io._tables(FIGURES_DIR)
    path = report_io.write_page(FIGURES_DIR, report_io.folder_provenance(
        FIGURES_DIR, results, ROOT / ".cache"), FIGURES_DIR, out=tmp_path / "index.html")
    errors, requests = [], []
    with playwright.sync_playwright() as p:
        args = ["--no-sandbox"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []
        browser = p.chromium.launch(executable_path=exe, args=args)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(path.as_uri())
            shot = page.screenshot()  # the top: the verdict and the first claims
            rows = page.locator("#claims-table tbody tr")
            assert rows.count() == len(claims)
            assert page.locator("#claims-table tbody tr:visible").count() == len(claims)
            counts = claims["verdict"].astype(str).value_counts()
            rare = counts.index[-1]  # the least frequent verdict: the filter must hide rows
            select = 'select[data-table="claims-table"][data-key="verdict"]'
            page.select_option(select, rare)
            assert page.locator("#claims-table tbody tr:visible").count() == counts[rare]
            assert page.inner_text("#claims-table-shown") == \
                f"{counts[rare]} of {len(claims)} rows shown"
            page.select_option(select, "")
            page.click("#claims-table th:nth-child(3)")  # sort by the effect
            assert page.locator("#claims-table th[aria-sort]").count() == 1
            pdf = page.pdf(format="A4", print_background=True)
        finally:
            browser.close()
    assert not errors, errors
    assert all(u.startswith(("file:", "data:")) for u in requests), requests
    assert pdf.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf)) > 1
    assert shot.startswith(b"\x89PNG")
    target = FIGURES_DIR / "report.png"
    if os.environ.get("UPDATE_REPORT_PNG") == "1" and (
            not target.exists() or target.read_bytes() != shot):
        target.write_bytes(shot)
