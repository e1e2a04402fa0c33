"""Every door of the command line refuses a bad input by name, in one line, exit 2,
before anything computes: the run (``python -m pipeline``, single and multirun) and
``python -m pipeline why`` alike, ``+key=value`` included (Hydra accepts a new key
with ``+``; the schema does not). In-process, so the whole file takes seconds; the real
command line's refusals (``+shield.Kmm=1`` among them) are tests/test_validate.py's."""

from __future__ import annotations

import pytest

from madqn.validate import InvalidValue
from pipeline.engine.checked import compose_checked, sweep_points

# (overrides, the key the one line must name); each refused by the run and by why
BAD = [
    (["stage=trajectory", "+shield.Kmm=1"], "shield.Kmm"),  # Hydra's own hint, followed
    (["stage=trajectory", "shield.Kmm=1"], "shield.Kmm"),
    (["stage=hw_train", "+hw_train.episodez=5"], "hw_train.episodez"),
    (["stage=hw_train", "++hw_train.episodez=5"], "hw_train.episodez"),
    (["stage=trajectory", "+foo=1"], "foo"),
    (["stage=trajectory", "+agent.foo=1"], "agent.foo"),
    (["stage=trajectory", "baseline_kmoc.lr=0.1"], "baseline_kmoc.lr"),  # another kind's
    (["stage=trajectory", "+robot.params.foo=1"], "robot.params.foo"),
    (["stage=trajectory", "shield.K_mm=abc"], "shield.K_mm"),  # a type error
    (["stage=trajectory", "seeds=1.5"], "seeds"),
    (["stage=hw_train", "hw_train.target_mm=abc"], "hw_train.target_mm"),
    (["stage=trajectory", "shield.K_mm=-1"], "shield.K_mm"),  # a range error
    (["stage=trajectory", "stack_slots=0"], "stack_slots"),
    (["stage=nope"], "stage"),
    (["stage=trajectory", "shield=nope"], "shield"),
    (["stage=trajectory", "shield.K_mm=[1"], "shield.K_mm=[1"),  # does not parse
]


def pick(*overrides: str) -> list[tuple[list[str], str]]:
    """The cases of :data:`BAD` whose last override is one of ``overrides``."""
    return [case for case in BAD if case[0][-1] in overrides]


@pytest.mark.parametrize("overrides,key", BAD)
def test_compose_checked_refuses_by_name(overrides, key):
    with pytest.raises(InvalidValue) as caught:
        compose_checked(overrides)
    line = str(caught.value)
    assert line.startswith(f"{key}:") and "\n" not in line, line


def test_documented_plus_doors_pass():
    """``+member=<id>`` (README, docs/pipeline.md) and the free-form dicts stay open."""
    cfg = compose_checked(["stage=payload", "+member=m05"])
    assert cfg.consistent.member == "m05"
    compose_checked(["stage=robustness",
                     "+robustness.assumptions.x={key: scene.rod.rod_ramp_s, default: 1.0}"])
    compose_checked(["stage=trajectory", "+robot.params.payload_g=10"])
    with pytest.raises(InvalidValue, match=r"add it with \+robot.params.payload_g"):
        compose_checked(["stage=trajectory", "robot.params.payload_g=10"])


@pytest.mark.parametrize("overrides,key", pick("+shield.Kmm=1", "shield.K_mm=abc",
                                                "shield.K_mm=-1", "stage=nope"))
def test_why_refuses_what_the_run_refuses(overrides, key, capsys):
    from pipeline.engine import why_cli

    assert why_cli.cli(overrides) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {key}:"), err


@pytest.mark.parametrize("overrides,key", [
    *pick("+hw_train.episodez=5"),
    (["-m", "stage=trajectory", "shield.K_mm=1,abc"], "shield.K_mm"),  # a sweep's value
    (["-m", "stage=trajectory", "+shield.Kmm=1,2"], "shield.Kmm"),
])
def test_run_precheck_refuses(overrides, key, capsys):
    from pipeline.__main__ import _precheck

    with pytest.raises(SystemExit) as caught:
        _precheck(overrides)
    assert caught.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {key}:"), err


def test_sweep_points_cover_every_value():
    points = list(sweep_points(["stage=trajectory", "shield.K_mm=0.5,1,1.5,2",
                                "shield.beta=0.05,0.1"]))
    assert {p[1] for p in points} == {f"shield.K_mm={k}" for k in ("0.5", "1", "1.5", "2")}
    assert {p[2] for p in points} == {"shield.beta=0.05", "shield.beta=0.1"}
    assert len(points) == 1 + 3 + 1


def test_why_all_names_every_reason():
    from pipeline.engine.why import explain

    previous = {"config": {f"k{i}": i for i in range(9)}, "upstream": {}, "code": "c",
                "versions": {}}
    now = {f"k{i}": i + 1 for i in range(9)}
    cut = explain(previous, now, {}, "c", {})
    assert cut.endswith("and 5 more (why --all names them)")
    full = explain(previous, now, {}, "c", {}, shown=None)
    assert full.count("config k") == 9 and "more" not in full


def test_help_fits_a_screen():
    from pipeline.__main__ import _usage

    text = _usage()
    lines = text.splitlines()
    assert len(lines) <= 24 and max(map(len, lines)) <= 100
    for word in ("why", "diff", "cache export", "trajectory", "--cfg job", "docs/pipeline.md",
                 "+member=<id>"):
        assert word in text, word


def test_robustness_text_help(capsys):
    from pipeline.results import robustness_text

    with pytest.raises(SystemExit) as caught:
        robustness_text.main(["--help"])
    assert caught.value.code == 0 and "robustness.csv" in capsys.readouterr().out
    with pytest.raises(SystemExit) as caught:
        robustness_text.main(["/nonexistent/robustness.csv"])
    assert caught.value.code == 2


@pytest.mark.parametrize("overrides,key", pick("+shield.Kmm=1", "shield.K_mm=abc",
                                                "stage=nope"))
def test_cache_export_refuses_what_the_run_refuses(overrides, key, tmp_path):
    import io

    from pipeline.engine import share_cli

    out, err = io.StringIO(), io.StringIO()
    code = share_cli.cli(["export", *overrides, "--out", str(tmp_path / "a.tar")], out, err)
    assert code == 2 and err.getvalue().strip().splitlines()[0].startswith(f"error: {key}:")
    assert not (tmp_path / "a.tar").exists()
