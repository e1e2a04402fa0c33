"""The numbers the docs quote are the run's: each result quoted in docs/pipeline.md ("The
results in words"), data/paper/deviations.yaml and the README's verdict table, and each
measured time the README quotes, is rebuilt here from its source (figures/results.csv,
figures/claims.csv, data/results/per_seed.csv, benchmarks/timings.yaml) and must appear
in the text as written (whitespace aside). A typed number that disagrees with its source
fails, naming the sentence as it should read; the words stay the author's."""

from __future__ import annotations

import re
from collections.abc import Iterable
from decimal import ROUND_HALF_UP, Decimal

import pandas as pd
import pytest
import yaml

from tests.conftest import ROOT

RESULTS = pd.read_csv(ROOT / "figures" / "results.csv")
CLAIMS = pd.read_csv(ROOT / "figures" / "claims.csv")
PER_SEED = pd.read_csv(ROOT / "data" / "results" / "per_seed.csv", low_memory=False)
TIMINGS = yaml.safe_load((ROOT / "benchmarks" / "timings.yaml").read_text())
SHIELD = [f"{p}/shield" for p in ("circle", "square", "infinity")]
NO_SHIELD = [f"{p}/no_shield" for p in ("circle", "square", "infinity")]


def row(experiment: str, condition: str, metric: str, field: str = "reproduced") -> float:
    found = RESULTS[(RESULTS["experiment"] == experiment) & (RESULTS["condition"] == condition)
                    & (RESULTS["metric"] == metric)]
    assert len(found) == 1, (experiment, condition, metric)
    return float(found[field].iloc[0])


def rows(experiment: str, conditions: Iterable[str], metric: str,
         field: str = "reproduced") -> list[float]:
    return [row(experiment, c, metric, field) for c in conditions]


def detail(claim: str) -> list[float]:
    """The numbers of a claim's detail after its first colon, if any (claims.csv, by its
    name)."""
    found = CLAIMS[CLAIMS["claim"] == claim]
    assert len(found) == 1, claim
    text = str(found["detail"].iloc[0]).split(":", 1)[-1]
    return [float(x) for x in re.findall(r"(?<![\w/,])[-+]?\d+(?:\.\d+)?", text)]


def seeds_of(experiment: str, condition: str, metric: str) -> list[float]:
    lines = PER_SEED[(PER_SEED["kind"] == "row") & (PER_SEED["experiment"] == experiment)
                     & (PER_SEED["condition"] == condition) & (PER_SEED["metric"] == metric)]
    return [float(v) for v in lines["value"]]


def rnd(value: float, f: str = ".2f") -> str:
    """``value`` to ``f``'s decimals, half up as a reader rounds the 3 significant digits
    a claim's detail shows (0.625 -> 0.63; float formatting would give 0.62)."""
    places = int(f.strip("+").strip(".f"))
    out = Decimal(str(value)).quantize(Decimal(1).scaleb(-places), rounding=ROUND_HALF_UP)
    return f"{out:+}" if f.startswith("+") else str(out)


def span(values: Iterable[float], f: str = ".2f") -> str:
    """``lo-hi`` as the docs write a range (one number when both round alike)."""
    values = list(values)
    lo, hi = rnd(min(values), f), rnd(max(values), f)
    return lo if lo == hi else f"{lo}-{hi}"


def timing(name: str, host: str, commit: str | None = None) -> list[float]:
    return [r["seconds"] for r in TIMINGS[name]
            if r["host"] == host and (commit is None or r["commit"] == commit)]


def pipeline_md() -> list[str]:
    kmoc_open = detail("MADQN beats KMOC (open-loop): nitinol circle")[1:] + detail(
        "MADQN beats KMOC (open-loop): nitinol square")[1:]
    foam_on = [detail(f"shielding lowers the foam point RMS at ({p})")[0]
               for p in ("0,8", "0,16", "10,16")]
    foam_off = [detail(f"shielding lowers the foam point RMS at ({p})")[1]
                for p in ("0,8", "0,16", "10,16")]
    k_osc = detail("shield: a smaller K oscillates more near the target")
    madqn_sim, dqn_sim = detail("sim_train: MADQN converges within 100 episodes, single DQN "
                                "does not")[0:2]
    pct = ["circle", "square", "infinity"]
    lines = rows("foam", ["line/y10/madqn_shield", "line/y12/madqn_shield"], "rms")
    rod = [row("collision", "circle/rod", f"max_error_contact_{i}") for i in (1, 2)]
    tube = rows("nitinol", ["circle/madqn", "square/madqn"], "rms")
    maxima = span(rows("trajectory", NO_SHIELD, "max")), span(rows("trajectory", SHIELD, "max"))
    coupling = detail(CLAIMS[CLAIMS["id"] == "dof_coupling"].claim.iloc[0])[0]
    discrete = (rows("payload", ["circle/madqn", "square/madqn"], "rms")
                + [row("foam", "line/y10/madqn_shield", "rms")])
    return [
        f"cuts the trajectory RMS by {span(rows('trajectory', pct, 'shield_reduction_pct'), '.1f')}"
        f" % (paper {span(rows('trajectory', pct, 'shield_reduction_pct', 'reported'), '.1f')} %)",
        f"to {span(rows('trajectory', SHIELD, 'rms'))} mm (paper "
        f"{span(rows('trajectory', SHIELD, 'rms', 'reported'))});",
        f"reaches {row('hw_train', 'madqn', 'rms_after_50'):.2f} and "
        f"{row('hw_train', 'madqn', 'rms_after_75'):.2f} mm RMS after 50 and 75 episodes "
        f"(paper {row('hw_train', 'madqn', 'rms_after_50', 'reported'):.2f}, "
        f"{row('hw_train', 'madqn', 'rms_after_75', 'reported'):.2f}; "
        f"{row('hw_train', 'madqn', 'rms_after_25'):.2f} after 25, paper "
        f"{row('hw_train', 'madqn', 'rms_after_25', 'reported'):.2f})",
        f"a rolling error of {row('hw_train', 'madqn', 'rolling_error_after_100'):.2f} mm after "
        f"100 (paper {row('hw_train', 'madqn', 'rolling_error_after_100', 'reported'):.2f})",
        f"payload point RMS {span(rows('payload', ['point/0g', 'point/10g', 'point/30g'], 'rms'))}"
        " mm at 0, 10 and 30 g",
        f"the 30 g trajectories {span(rows('payload', ['circle/madqn', 'square/madqn'], 'rms'))} "
        f"mm (paper {span(rows('payload', ['circle/madqn', 'square/madqn'], 'rms', 'reported'))})",
        f"the foam points {span(rows('foam', ['point/0,8/shield', 'point/0,16/shield'], 'rms'))}"
        f" mm and lines {span(lines)} mm",
        f"the 2 N rod contacts {span(rod)} mm at most (paper "
        f"{row('collision', 'circle/rod', 'max_error_contact_1', 'reported'):.2f} and "
        f"{row('collision', 'circle/rod', 'max_error_contact_2', 'reported'):.2f}",
        f"MADQN on the nitinol tube {span(tube)} mm (paper "
        f"{row('nitinol', 'circle/madqn', 'rms', 'reported'):.2f}, "
        f"{row('nitinol', 'square/madqn', 'rms', 'reported'):.2f}",
        f"the 3-D KMOC ({row('nitinol', 'circle/kmoc', 'rms'):.2f}, "
        f"{row('nitinol', 'square/kmoc', 'rms'):.2f} mm)",
        f"the open-loop reading ({span(kmoc_open)} mm)",
        f"({maxima[0]} to {maxima[1]} mm)",
        f"({span(foam_on)} against {span(foam_off)} mm)",
        f"largest cross-coupling {coupling:.2f}",
        f"K = 2 mm ({k_osc[1]:.2f} against {k_osc[3]:.2f} mm)",
        f"30 g paths at {span(rows('payload', ['circle/kmoc', 'square/kmoc'], 'rms'))} mm and the "
        f"foam line y = 10 mm at {detail('shielded MADQN beats kmoc: foam line y10')[1]:.2f} mm, "
        f"under MADQN's discrete steps ({span(discrete)} mm)",
        f"(all seeds, tail error {dqn_sim:.2f} mm",
        f"the one lattice point ({madqn_sim:.2f} mm)",
        f"({row('hw_train', 'dqn/madqn', 'train_time_ratio'):.2f}x MADQN's, not 3x)",
        f"settles by episode {row('sim_train', 'madqn', 'stable_episode'):.0f}, not 60-70",
        f"({row('hw_train', 'madqn', 'control_time_min'):.1f} and "
        f"{row('hw_train', 'dqn', 'control_time_min'):.1f} min of control time)",
    ]


def deviations_yaml() -> list[str]:
    madqn_sim, dqn_sim = detail("sim_train: MADQN converges within 100 episodes, single DQN "
                                "does not")[0:2]
    steps = detail("sim_train: MADQN needs fewer steps than single DQN")[-2:]
    ratio = row("hw_train", "dqn/madqn", "train_time_ratio")
    kmoc_open = [detail(f"MADQN beats KMOC (open-loop): payload {p}")[1]
                 for p in ("circle", "square")]
    tube_open = [detail(f"MADQN beats KMOC (open-loop): nitinol {p}")[1]
                 for p in ("circle", "square")]
    return [
        f"KMOC tracks at {span(rows('payload', ['circle/kmoc', 'square/kmoc'], 'rms'))} mm "
        f"(paper {span(rows('payload', ['circle/kmoc', 'square/kmoc'], 'rms', 'reported'))} mm)",
        f"misses by {span(kmoc_open, '.1f')} mm",
        f"follows the circle at {row('nitinol', 'circle/kmoc', 'rms'):.2f} mm and the square at "
        f"{row('nitinol', 'square/kmoc', 'rms'):.2f} mm (paper "
        f"{row('nitinol', 'circle/kmoc', 'rms', 'reported'):.2f} and "
        f"{row('nitinol', 'square/kmoc', 'rms', 'reported'):.2f} mm), worse than MADQN "
        f"({span(rows('nitinol', ['circle/madqn', 'square/madqn'], 'rms'))} mm)",
        f"misses both by {span(tube_open, '.1f')} mm",
        f"tail error of {madqn_sim:.2f} mm; the single agent can hold one axis and settles at "
        f"{dqn_sim:.2f} mm",
        f"settles by episode {row('sim_train', 'madqn', 'stable_episode'):.0f} (interval "
        f"{row('sim_train', 'madqn', 'stable_episode', 'ci_low'):.0f}-"
        f"{row('sim_train', 'madqn', 'stable_episode', 'ci_high'):.0f} over 5 seeds)",
        f"settles by episode {row('sim_train', 'madqn', 'stable_episode'):.0f} (seeds "
        f"{span(seeds_of('sim_train', 'madqn', 'stable_episode'), '.0f')})",
        f"the single agent needs {ratio:.2f}x MADQN's steps over 100 episodes, not 3x (the",
        f"the single agent needs {ratio:.2f}x MADQN's steps over 100 episodes on the twin",
        f"({steps[1]:.0f} against {steps[0]:.0f} steps over 100 episodes)",
        f"({row('hw_train', 'madqn', 'control_time_min'):.1f} and "
        f"{row('hw_train', 'dqn', 'control_time_min'):.1f} min)",
        f"the shielded maxima are {span(rows('trajectory', SHIELD, 'max', 'ratio'))}x the "
        f"paper's, the unshielded {span(rows('trajectory', NO_SHIELD, 'max', 'ratio'))}x, while "
        f"every RMS of the same runs is within "
        f"{span(rows('trajectory', SHIELD + NO_SHIELD, 'rms', 'ratio'))}x",
    ]


def readme_table() -> list[str]:
    """The "here (5 seeds)" column of the README's verdict table, cell by cell."""
    def d(claim: str) -> list[float]:
        return detail(claim)

    babble = [d(f"shielding decreases the babbling at the start of the {p}")
              for p in ("circle", "square", "infinity")]
    foam_pts = [d(f"shielding lowers the foam point RMS at ({p})") for p in ("0,8", "0,16",
                                                                            "10,16")]
    foam_lines = [d(f"shielded MADQN beats madqn_no_shield: foam line {y}") for y in ("y10",
                                                                                     "y12")]
    lines_on = rows("foam", ["line/y10/madqn_shield", "line/y12/madqn_shield"], "rms")
    sim_sd = d("sim_train: the single agent's return oscillates more than MADQN's")
    final = d("sim_train: the single agent's return is unsatisfactory at 100 episodes")
    hw_steps = d("hw_train: MADQN needs fewer steps than single DQN")
    sim_steps = d("sim_train: MADQN needs fewer steps than single DQN")
    tail = d("hw_train: MADQN converges within 100 episodes, single DQN does not")[-2:]
    faster = d("hw_train: MADQN converges in fewer episodes than single DQN")[-2:]
    kmoc = {p: d(f"MADQN beats KMOC: payload {p}") for p in ("circle", "square")}
    line = {y: d(f"shielded MADQN beats kmoc: foam line {y}") for y in ("y10", "y12")}
    success = [d(f"payload success rate rises with online steps at {g} g")[-1]
               for g in (0, 10, 30)]
    improves = [d(f"payload point tracking improves with online steps at {g} g")[-1]
                for g in (0, 10, 30)]
    recover = [d(f"tracking recovers after rod contact {i}") for i in (1, 2)]
    k_arrive = d("shield: a larger K needs more steps to arrive")
    k_osc = d("shield: a smaller K oscillates more near the target")
    contact = [d(f"error during rod contact {i} < 1 mm")[0] for i in (1, 2)]
    worst = d("every shielded RMS < 1 mm")[-1]
    coupling = detail(CLAIMS[CLAIMS["id"] == "dof_coupling"].claim.iloc[0])[0]
    return [
        f"| RMS {span(rows('trajectory', NO_SHIELD, 'rms'))} -> "
        f"{span(rows('trajectory', SHIELD, 'rms'))} mm, max "
        f"{span(rows('trajectory', NO_SHIELD, 'max'), '.1f')} -> "
        f"{span(rows('trajectory', SHIELD, 'max'))} mm |",
        f"| sign reversals per step over the first 40 steps {span(b[-2] for b in babble)} vs "
        f"{span(b[-1] for b in babble)} |",
        f"| each seed's largest, seed mean {worst:.2f}; {contact[0]:.2f}, {contact[1]:.2f} mm |",
        f"| {span(p[0] for p in foam_pts)} vs {span(p[1] for p in foam_pts)} mm; "
        f"{span(lines_on)} vs {span(ln[1] for ln in foam_lines)} mm |",
        f"| final {final[1]:.0f} vs {final[0]:.0f}; across-seed SD {sim_sd[0]:.0f} vs "
        f"{sim_sd[1]:.0f} and {sim_sd[2]:.0f} |",
        f"| episode {row('sim_train', 'madqn', 'stable_episode'):.0f} |",
        f"| {hw_steps[0]:.0f} vs {hw_steps[1]:.0f} / {sim_steps[0]:.0f} vs {sim_steps[1]:.0f}; "
        f"ratio of steps {row('hw_train', 'dqn/madqn', 'train_time_ratio'):.2f} |",
        f"| both converge (tail error {tail[0]:.2f} vs {tail[1]:.2f} mm); episode "
        f"{faster[0]:.0f} vs {faster[1]:.0f} |",
        f"| {row('nitinol', 'circle/madqn', 'rms'):.2f}/{row('nitinol', 'square/madqn', 'rms'):.2f}"
        f" vs {row('nitinol', 'circle/kmoc', 'rms'):.2f}/{row('nitinol', 'square/kmoc', 'rms'):.2f}"
        " mm |",
        f"| {kmoc['circle'][0]:.2f}/{kmoc['square'][0]:.2f} vs {kmoc['circle'][1]:.2f}/"
        f"{kmoc['square'][1]:.2f}; {line['y10'][0]:.2f}/{line['y12'][0]:.2f} vs "
        f"{line['y10'][1]:.2f}/{line['y12'][1]:.2f} |",
        f"| success second half minus first {span(success)}; first-5 minus last-5 "
        f"{span(improves, '.3f')} mm; slope "
        f"{d('foam: the (10, 16) error declines over the repeats')[0]:+.3f} mm per repeat |",
        f"| RMS after {recover[0][1]:.2f}/{recover[1][1]:.2f} vs during {recover[0][0]:.2f}/"
        f"{recover[1][0]:.2f} mm |",
        f"| largest cross-coupling {coupling:.2f}; tip jerk {k_osc[1]:.2f} vs {k_osc[3]:.2f} mm; "
        f"lead-in {k_arrive[1]:.1f} vs {k_arrive[3]:.1f} steps |",
    ]


def readme_times() -> list[str]:
    cold = next(r for r in TIMINGS["cold_figures"] if r["host"] == "intel")
    check_intel, check_amd = timing("make_check", "intel")[0], timing("make_check", "amd")[0]
    setup_ci = timing("make_setup", "intel", "9e682de")[0]
    return [
        f"then the package: {span(timing('make_setup', 'intel'), '.0f')} s on the Intel host",
        f"it took **{cold['seconds']} s ({cold['seconds'] / 60:.1f} min) on a 2-core Intel Xeon",
        f"after `make setup` {cold['setup_seconds']} s",
        f"served from the cache in `.cache/` ({cold['warm_seconds']} s on the Intel host)",
        f"the documented commands: {span(timing('make_test', 'intel'), '.0f')} s",
        f"{timing('make_test', 'amd')[0]:.0f} s on the 2-core AMD EPYC host",
        f"{check_intel:.0f} s on the Intel host, {check_amd:.0f} s on the AMD EPYC host",
        f"setup {setup_ci:.0f} s, test {timing('make_test', 'intel', '9e682de')[0]:.0f} s, check "
        f"{timing('make_check', 'intel', '9e682de')[0]:.0f} s at 9e682de (Intel); test "
        f"{timing('make_test', 'amd', '4eeea7d')[0]:.0f} s, check "
        f"{timing('make_check', 'amd', '4eeea7d')[0]:.0f} s at 4eeea7d (AMD EPYC)",
        f"on an empty cache {cold['seconds']} s at 5 seeds on the Intel host",
        f"| {timing('make_check', 'intel', '9e682de')[0]:.0f} s on an empty cache at 9e682de",
    ]


def _normal(text: str) -> str:
    return re.sub(r"\s+", " ", text)


CASES = ([("docs/pipeline.md", s) for s in pipeline_md()]
         + [("data/paper/deviations.yaml", s) for s in deviations_yaml()]
         + [("README.md", s) for s in readme_times() + readme_table()])
# item 22's headline lines in the README: tests/test_readme_results.py (word for word)


@pytest.mark.parametrize("path,expected", CASES, ids=[f"{p}:{i}" for i, (p, _) in
                                                      enumerate(CASES)])
def test_a_quoted_number_is_its_source(path, expected):
    text = _normal((ROOT / path).read_text())
    assert _normal(expected) in text, f"{path} should read: {expected!r}"


def test_the_helpers_read_what_they_name():
    assert span([0.271, 0.272]) == "0.27" and span([2.16, 2.47]) == "2.16-2.47"
    assert detail("hw_train: MADQN needs fewer steps than single DQN") == [5098, 7601]
    assert len(seeds_of("sim_train", "madqn", "stable_episode")) == 5


@pytest.mark.slow  # trains 3 seeds for 100 episodes: minutes (make check)
def test_the_library_snippet_prints_what_the_docs_say():
    """docs/pipeline.md's library snippet, run as written, prints the RMS the text quotes."""
    import subprocess
    import sys

    text = (ROOT / "docs" / "pipeline.md").read_text()
    code = text.split("## The library (`madqn/`)", 1)[1].split("```python\n", 1)[1]
    code = code.split("```", 1)[0]
    quoted = re.search(r"It prints ([\d.]+), ([\d.]+) and ([\d.]+) mm", text)
    assert quoted, "the text says what the snippet prints"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=1800)
    assert out.returncode == 0, out.stderr[-2000:]
    printed = [float(line.split()[1]) for line in out.stdout.splitlines()[1:4]]
    assert [f"{v:.3f}" for v in printed] == list(quoted.groups())
