"""Every ``python -m pipeline`` command in README.md, docs/*.md (docs/pipeline.md holds
the how-tos), benchmarks/README.md and the conf/ comments composes (``--cfg job``: nothing
is computed) and passes validation, so the docs cannot rot; a command whose next line is
``error: ...`` is a documented refusal and must fail validation with that message. A
multirun line is composed once per sweep value. Every relative link in those Markdown
files points at a file that exists, and every ``#anchor`` at one of its headings."""

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser

from madqn.validate import InvalidValue
from pipeline.engine.validate import validate
from tests.conftest import ROOT

COMMAND = re.compile(r"python -m pipeline(?=\s|`|$)")


def markdown_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
            ROOT / "benchmarks" / "README.md"]


def doc_files() -> list[Path]:
    return [*markdown_files(), *sorted((ROOT / "conf").rglob("*.yaml"))]


def doc_commands(path: Path) -> list[tuple[str, list[str]]]:
    """``(where, arguments)`` of each command in ``path``; continuation lines joined,
    inline code cut at its backtick, trailing comments dropped, templates skipped.
    ``where`` is ``file:line``, or ``file:line:error: ...`` for a documented refusal."""
    lines, out, i = path.read_text().splitlines(), [], 0
    while i < len(lines):
        match = COMMAND.search(lines[i])
        where = f"{path.relative_to(ROOT)}:{i + 1}"
        if match:
            cmd = lines[i][match.end():]
            while cmd.rstrip().endswith("\\") and i + 1 < len(lines):
                i += 1
                cmd = cmd.rstrip()[:-1] + " " + lines[i].strip().lstrip("#").strip()
            cmd = re.split(r"\s#", cmd.split("`")[0])[0]
            if i + 1 < len(lines) and lines[i + 1].startswith("error: "):
                where += ":" + lines[i + 1]
            if not any(t in cmd for t in ("<", "[overrides]", "...")):
                out.append((where, hydra_overrides(shlex.split(cmd))))
        i += 1
    return out


def hydra_overrides(args: list[str]) -> list[str]:
    """A command's Hydra arguments: ``cache export|import`` (pipeline/engine/share_cli.py)
    and ``why`` take the pipeline's overrides beside their own options and archive, which
    are dropped; ``diff`` takes none."""
    if args[:1] == ["diff"]:
        return []
    if args[:1] not in (["cache"], ["why"]):
        return args
    rest, out = iter(args[2:] if args[0] == "cache" else args[1:]), []
    for a in rest:
        if a == "--out":
            next(rest, None)
        elif "=" in a and not a.startswith("-"):
            out.append(a)
    return out


def single_runs(args: list[str]) -> list[list[str]]:
    """A command as single runs: every value of every sweep key appears in one of them."""
    args = [a for a in args if a not in ("-m", "--multirun")]
    parsed = OverridesParser.create().parse_overrides(args)
    sweeps = {i: list(o.sweep_string_iterator()) for i, o in enumerate(parsed)
              if o.is_sweep_override()}
    if not sweeps:
        return [args]
    first = {i: f"{parsed[i].get_key_element()}={vals[0]}" for i, vals in sweeps.items()}
    runs = []
    for i, vals in sweeps.items():
        for val in vals if i == min(sweeps) else vals[1:]:
            point = {**first, i: f"{parsed[i].get_key_element()}={val}"}
            runs.append([point.get(j, a) for j, a in enumerate(args)])
    return runs


ALL = [(where, run) for f in doc_files() for where, args in doc_commands(f)
       for run in single_runs(args)]


def test_the_docs_hold_the_commands_this_test_expects():
    wheres = {w.split(":")[0] for w, _ in ALL}
    assert any(w.startswith("docs/pipeline.md") and ":error: " in w for w, _ in ALL)  # a refusal
    assert {"README.md", "docs/pipeline.md", "docs/hardware.md", "benchmarks/README.md",
            "conf/effects/hardware.yaml"} <= wheres
    howto = [run for w, run in ALL if w.startswith("docs/pipeline.md")]
    assert ["stage=all", "effects.params.noise_mm=0.05", "cache.force=true"] in howto
    assert any("effects.params.backlash_mm=0.15" in run for run in howto)  # sweep expanded
    assert any("baseline_kmoc.lambda_=0.05" in run for run in howto)  # the new KMOC keys


def compose_each(runs: list[list[str]]) -> list[tuple[int, str]]:
    """``(exit status, stderr)`` of ``python -m pipeline RUN --cfg job`` for each run, all in
    this one process (the module run as ``-m`` runs it; Hydra's global state cleared
    between runs): the command line as a user types it, at a tenth of a fresh process's
    start-up each."""
    import contextlib
    import io
    import runpy

    from hydra.core.global_hydra import GlobalHydra

    out, argv = [], sys.argv
    for run in runs:
        sys.argv, err, code = ["pipeline", *run, "--cfg", "job"], io.StringIO(), 0
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                runpy.run_module("pipeline", run_name="__main__", alter_sys=True)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
        GlobalHydra.instance().clear()
        out.append((code, err.getvalue()))
    sys.argv = argv
    return out


def _compose_in_subprocess(runs: list[list[str]]) -> list[tuple[int, str]]:
    """:func:`compose_each` in a fresh process: Hydra's run state (``HydraConfig``) must
    not leak into the tests that share this worker."""
    proc = subprocess.run([sys.executable, "-m", "tests.test_doc_commands"], cwd=ROOT,
                          input=json.dumps(runs), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_every_documented_command_composes():
    results = _compose_in_subprocess([run for _, run in ALL])
    failed = [f"{where}: {' '.join(run)}\n{stderr.strip()[-500:]}"
              for (where, run), (code, stderr) in zip(ALL, results, strict=True) if code != 0]
    assert not failed, "\n\n".join(failed)


def test_a_command_that_does_not_compose_is_reported():
    results = _compose_in_subprocess([["stage=trajectory"], ["nope=1"]])
    assert [code for code, _ in results] == [0, 1]


@pytest.mark.parametrize("where,run", ALL, ids=[":".join(w.split(":")[:2]) for w, _ in ALL])
def test_every_documented_command_passes_validation(make_cfg, where, run):
    cfg = make_cfg(*[a for a in run if not a.startswith("hydra")])
    if ":error: " not in where:
        validate(cfg)
        return
    with pytest.raises(InvalidValue) as err:  # a documented refusal, word for word
        validate(cfg)
    assert f"error: {err.value}" == where.split(":", 2)[2]


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def _anchors(path: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens,
    ``-1``, ``-2``, ... for repeats; headings inside code blocks do not count."""
    anchors, count, fenced = set(), {}, False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"#{1,6} (.*)", line)):
            slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            n = count[slug] = count.get(slug, -1) + 1
            anchors.add(f"{slug}-{n}" if n else slug)
    return anchors


def test_every_relative_link_resolves():
    broken = []
    for md in markdown_files():
        text = re.sub(r"```.*?```", "", md.read_text(), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z][a-z0-9+.-]*:", target):  # https:, mailto:, ...
                continue
            path, _, anchor = target.partition("#")
            dest = (md.parent / path).resolve() if path else md
            where = f"{md.relative_to(ROOT)}: {target}"
            if not dest.exists():
                broken.append(f"{where} (no such file)")
            elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
                broken.append(f"{where} (no heading with that anchor)")
    assert not broken, "\n".join(broken)


if __name__ == "__main__":  # the composing test's subprocess: runs on stdin, results on stdout
    results = compose_each(json.load(sys.stdin))
    print(json.dumps(results))
