"""The paper's claims, checked on the pipeline run at its default settings.

The first test runs ``python -m pipeline stage=all`` (the same command as ``make
figures``); in CI the cache starts empty, so this reruns the whole paper on the twin, and
later tests read the summaries it cached. A claim or a number that honestly does not
reproduce is listed with its reason in data/paper/deviations.yaml and skipped here.
"""

import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir

from pipeline.engine.config import register
from pipeline.engine.runner import Resolver
from pipeline.results import claims as claims_mod
from pipeline.results import paper
from pipeline.results.stage_frames import DATA_STAGES, from_entry
from tests.conftest import ROOT

pytestmark = pytest.mark.slow  # make check: the whole paper on the twin

# every counted statement of data/paper/claims.yaml
CLAIMS = [s.claim for s in claims_mod.load_statements() if s.counted == "claim"]
PER_SEED = "data/results/per_seed.csv"
HOST_PER_SEED = "data/results/host_per_seed.csv"  # the loop's wall clock: the host's own
# what a run writes into the checkout that git tracks (figures/runs/ and host files ignored)
TRACKED_OUTPUTS = ("figures", "data/results")
# the README's picture of the page: tests/test_report.py's browser test takes it, not the run
SCREENSHOT = "figures/report.png"


def _committed(path: str) -> bytes:
    """The committed bytes of ``path`` (git's HEAD; the file as found where no git)."""
    out = subprocess.run(["git", "show", f"HEAD:{path}"], cwd=ROOT, capture_output=True)
    return out.stdout if out.returncode == 0 else (ROOT / path).read_bytes()


COMMITTED_PER_SEED = _committed(PER_SEED)  # read before the run below rewrites the file


@pytest.fixture(scope="module")
def results():
    out = subprocess.run([sys.executable, "-m", "pipeline", "stage=all"], cwd=ROOT,
                         capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config")
    resolver = Resolver(cfg)
    summaries = {s: from_entry(resolver.ensure(s)) for s in DATA_STAGES}
    rows = paper.reproduce(summaries, paper.load_reported())
    return rows, claims_mod.claims(summaries, rows)


def test_every_figure_and_table_is_written(results):
    for name in ("fig04_rewards", "fig06_hw_training", "fig07_trajectory", "fig08_payload_point",
                 "fig09_payload_trajectory", "fig10_foam", "fig11_collision", "fig12_nitinol",
                 "fig_shield_sensitivity", "fig_jacobian", "fig_reproduced_vs_reported"):
        for ext in ("png", "pdf"):
            assert (ROOT / "figures" / f"{name}.{ext}").stat().st_size > 1000, name
    for ext in ("csv", "md", "tex"):
        assert (ROOT / "figures" / f"results.{ext}").exists()


def test_per_seed_values_are_the_committed_bytes(results):
    """The cross-host check: every per-seed value the run writes equals the committed one
    byte for byte (the host's wall-clock lines are in host_per_seed.csv, untracked)."""
    written = (ROOT / PER_SEED).read_bytes().splitlines()
    committed = COMMITTED_PER_SEED.splitlines()
    assert len(written) == len(committed) > 600
    differ = [(a, b) for a, b in zip(committed, written, strict=True) if a != b]
    assert not differ, f"{len(differ)} per-seed rows differ, first: {differ[0]}"


def test_the_wall_clock_lines_are_beside_the_committed_file(results):
    assert b"measured compute" not in COMMITTED_PER_SEED
    host = (ROOT / HOST_PER_SEED).read_bytes().splitlines()
    assert len(host) > 10 and all(b"measured compute" in line for line in host[1:])


def test_a_fresh_run_leaves_the_tracked_outputs_as_committed(results):
    """make figures on any host leaves git status clean: a diff in a tracked output is a
    result that moved (the host's numbers and the stamps' keys are kept out of them)."""
    out = subprocess.run(["git", "status", "--porcelain", "--", *TRACKED_OUTPUTS,
                          f":!{SCREENSHOT}"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip(f"no git checkout: {out.stderr.strip()}")
    assert out.stdout == "", f"the run changed tracked outputs:\n{out.stdout}"


@pytest.mark.parametrize("claim", CLAIMS)
def test_paper_claim(results, claim):
    _, claims = results
    found = claims[claims["claim"] == claim]
    assert len(found) == 1, f"claim {claim!r} not evaluated"
    row = found.iloc[0]
    reason = row.deviation
    if reason and (not row.passed or row.verdict == "contradicted"):
        pytest.skip(f"listed deviation: {reason}")
    assert row.passed and row.verdict != "contradicted", (
        f"{row.claim}: {row.verdict}, {row.detail}")


def test_every_rms_within_factor_two(results):
    rows, _ = results
    rms = rows[rows["metric"].str.fullmatch(r"rms(_after_\d+)?")]
    assert len(rms) >= 15
    bad = [f"{r.experiment} {r.condition} {r.metric}: reproduced {r.reproduced:.3g} vs "
           f"reported {r.reported:.3g}" for r in rms.itertuples()
           if not r.deviation and not 0.5 <= r.ratio <= 2.0]
    skipped = rms[rms["deviation"] != ""]
    assert not bad, "outside a factor of 2 (and not a listed deviation): " + "; ".join(bad)
    if len(skipped):
        pytest.skip(f"{len(skipped)} listed deviations: " + "; ".join(
            f"{r.experiment} {r.condition} {r.metric} ({r.deviation})"
            for r in skipped.itertuples()))
