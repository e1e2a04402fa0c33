"""The import layering of .importlinter holds (what `make lint` checks with lint-imports)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from pipeline.engine.cache import ROOT


def test_the_import_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run([str(lint)], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:]
    assert "0 broken" in done.stdout



def test_results_member_keys_are_the_stages(make_cfg):
    """consistent_match keeps its own member_keys (so results import no stage); it must
    give the keys the consistent stage's does."""
    from pipeline.results import consistent_match
    from pipeline.stages import consistent

    cfg = make_cfg("profile=smoke")
    assert consistent_match.member_keys(cfg) == consistent.member_keys(cfg)
