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

