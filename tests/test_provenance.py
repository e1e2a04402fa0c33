"""What ran (readings of the report's provenance): a run's own outputs are not local
changes; a changed code or config file is named and hashed. On a temporary git repo."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from pipeline.results import provenance


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=root, check=True, capture_output=True,
                          text=True).stdout.strip()


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "config", "user.email", "test@example.invalid")
    _git(tmp_path, "config", "user.name", "test")
    for rel, body in (("conf/config.yaml", "seeds: 5\n"), ("madqn/run.py", "x = 1\n"),
                      ("figures/results.csv", "a\n1\n"),
                      ("data/results/per_seed.csv", "a\n1\n")):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(body)
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-qm", "start")
    return tmp_path


def test_a_runs_outputs_are_not_local_changes(repo: Path):
    head = _git(repo, "rev-parse", "--short", "HEAD")
    assert provenance.commit_note(repo) == head
    (repo / "figures" / "results.csv").write_text("a\n2\n")  # the run rewrote them
    (repo / "data" / "results" / "per_seed.csv").write_text("a\n2\n")
    (repo / "figures" / "fig01.png").write_bytes(b"new output")
    assert provenance.local_changes(repo) == []
    assert provenance.commit_note(repo) == head


def test_code_and_config_changes_are_named_and_hashed(repo: Path):
    head = _git(repo, "rev-parse", "--short", "HEAD")
    (repo / "conf" / "config.yaml").write_text("seeds: 3\n")
    (repo / "madqn" / "new.py").write_text("y = 2\n")  # untracked code runs too
    (repo / "figures" / "results.csv").write_text("a\n2\n")
    assert provenance.local_changes(repo) == ["conf/config.yaml", "madqn/new.py"]
    note = provenance.commit_note(repo)
    digest = provenance.changes_hash(["conf/config.yaml", "madqn/new.py"], repo)
    assert note == f"{head} + local changes to conf/config.yaml, madqn/new.py (sha256 {digest})"
    (repo / "conf" / "config.yaml").write_text("seeds: 2\n")  # another change, another hash
    assert provenance.changes_hash(["conf/config.yaml", "madqn/new.py"], repo) != digest
    (repo / "madqn" / "run.py").unlink()
    assert "madqn/run.py" in provenance.local_changes(repo)


def test_outside_git_the_commit_is_unknown(tmp_path: Path):
    assert provenance.commit_note(tmp_path / "nowhere") == "unknown (no git checkout)"
