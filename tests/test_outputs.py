"""Published figures and tables: only the default configuration writes figures/, every
file records its profile and config hash, and a smoke run leaves git status clean."""

import csv
import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from PIL import Image  # noqa: E402

from pipeline.results.provenance import config_hash, default_hash, output_dir, stamp_file  # noqa: E402
from tests.conftest import ROOT  # noqa: E402

STAMP = {"profile": "smoke", "config_hash": "0123456789ab", "cache_key": "k1"}


def test_only_the_default_config_writes_figures(make_cfg):
    default = make_cfg()
    assert config_hash(default) == default_hash() and output_dir(default) == Path("figures")
    # where and how a run executes is not part of the configuration
    same = make_cfg("stage=figures", "jobs=1", "threads=2", "cache.dir=/tmp/x", "seeds=5")
    assert config_hash(same) == config_hash(default) and output_dir(same) == Path("figures")
    smoke = make_cfg("profile=smoke")
    assert output_dir(smoke) == Path("figures/runs") / f"custom-{config_hash(smoke)}"
    assert output_dir(make_cfg("seeds=3")) != output_dir(smoke) != Path("figures")
    explicit = make_cfg("source=recorded", "figures.out_dir=figures/recorded")
    assert output_dir(explicit) == Path("figures/recorded")  # a chosen directory is kept


def test_every_format_records_profile_and_hash(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp_path / "f.png")
    fig.savefig(tmp_path / "f.pdf")
    plt.close(fig)
    (tmp_path / "results.md").write_text("# Results\n")
    (tmp_path / "results.tex").write_text("\\begin{table}\\end{table}\n")
    (tmp_path / "results.csv").write_text('a,b\n1,"x, y"\n')
    out = tmp_path / "out"
    out.mkdir()
    for name in ("f.png", "f.pdf", "results.md", "results.tex", "results.csv"):
        stamp_file(tmp_path / name, out / name, STAMP)
    digest = hashlib.sha256(b"# Results\n").hexdigest()[:12]  # the content, not the key
    assert (out / "results.md").read_text().rstrip().endswith(
        f"_Generated with profile smoke, config hash 0123456789ab, content sha256 {digest}._")
    assert (out / "results.tex").read_text().startswith("% generated with profile smoke")
    rows = list(csv.reader((out / "results.csv").open()))
    assert rows == [["a", "b", "profile", "config_hash"], ["1", "x, y", "smoke", "0123456789ab"]]
    with Image.open(out / "f.png") as im:
        assert im.text["profile"] == "smoke" and im.text["config_hash"] == "0123456789ab"
    pdf = (out / "f.pdf").read_bytes()
    assert pdf.startswith((tmp_path / "f.pdf").read_bytes())  # an incremental update
    start = int(re.findall(rb"startxref\s+(\d+)", pdf)[-1])
    assert pdf[start:].startswith(b"xref")
    obj, offset = re.match(rb"xref\n(\d+) 1\n(\d{10}) 00000 n", pdf[start:]).groups()
    assert pdf[int(offset):].startswith(obj + b" 0 obj")
    info = pdf[int(offset):start]
    assert b"/Keywords (profile=smoke config_hash=0123456789ab)" in info
    assert re.search(rb"/Info " + obj + rb" 0 R /Prev \d+", pdf[start:])


def test_a_stamp_moves_only_with_the_content(tmp_path):
    """The same figure published from two cache entries (another key: the code moved, the
    pixels did not) is the same file; another picture is another file."""
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp_path / "f.png")
    fig.savefig(tmp_path / "f.pdf")
    ax.plot([0, 1], [1, 0])
    fig.savefig(tmp_path / "g.png")
    plt.close(fig)
    for name in ("f.png", "f.pdf"):
        a = stamp_file(tmp_path / name, tmp_path / f"a-{name}", STAMP).read_bytes()
        b = stamp_file(tmp_path / name, tmp_path / f"b-{name}",
                       {**STAMP, "cache_key": "k2"}).read_bytes()
        assert a == b, name
    g = stamp_file(tmp_path / "g.png", tmp_path / "a-g.png", STAMP).read_bytes()
    assert g != (tmp_path / "a-f.png").read_bytes()


def _status() -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout


def test_smoke_run_leaves_git_status_clean(tmp_path):
    """The smoke profile through every publishing stage (figures and tables from the
    recorded logs, so no data stage computes): nothing tracked changes."""
    before = _status()
    runs = ROOT / "figures" / "runs"
    existing = set(runs.iterdir()) if runs.exists() else set()
    out = subprocess.run([sys.executable, "-m", "pipeline", "stage=all", "source=recorded",
                          "profile=smoke", f"cache.dir={tmp_path}/cache"], cwd=ROOT,
                         capture_output=True, text=True, timeout=1800,
                         env={**os.environ, "PIPELINE_PROGRESS_S": "0"})
    assert out.returncode == 0, out.stderr[-2000:]
    assert _status() == before
    made = set(runs.iterdir()) - existing
    try:
        written = re.findall(r"wrote (\S+)", out.stdout + out.stderr)
        assert written and all(w.startswith("figures/runs/smoke-") for w in written)
        assert any(w.endswith("/index.html") for w in written)  # the page, from recorded runs
        md = next(Path(ROOT / w) for w in written if w.endswith("results.md")).read_text()
        assert "profile smoke, config hash" in md
        # library logging stays quiet (fontTools logged ~800 lines per figures run)
        log = (out.stdout + out.stderr).splitlines()
        assert not [line for line in log if "subsetted" in line or "pruned" in line]
        assert len(log) < 60
    finally:
        for d in made:
            shutil.rmtree(d, ignore_errors=True)


def test_the_readme_headline_is_the_committed_verdict():
    """The README's counts of the paper's statements are those of figures/claims.csv."""
    rows = list(csv.DictReader((ROOT / "figures" / "claims.csv").open()))
    counted = [r["verdict"] for r in rows if r["counted"] == "claim"]
    readme = " ".join((ROOT / "README.md").read_text().split())
    found = re.search(r"of the paper's (\d+) statements, (\d+) hold, (\d+) are inconclusive "
                      r"and (\d+) are contradicted", readme)
    assert found, "the README's results section states the verdict"
    assert [int(g) for g in found.groups()] == [
        len(counted), counted.count("holds"), counted.count("inconclusive"),
        counted.count("contradicted")]
