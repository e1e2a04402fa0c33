"""Write requirements.lock: the exact versions installed in this environment, each with the
sha256 of the file pip installs for it on this platform.

`make lock` runs this with the environment's own python. `make setup` then installs the lock
with `pip install --require-hashes --no-deps -r requirements.lock`, so a file whose bytes
differ from the ones the committed results were computed with is refused, not installed.

The versions come from `pip freeze --all` (pip and the editable project left out); the hashes from
pip's own resolution report (`pip install --dry-run --report`), i.e. the index's sha256 of
the very file pip would fetch, checked by pip when it reads the file.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

HEADER = (
    "# The library versions the committed results (figures/) were computed with, each with\n"
    "# the sha256 of the file installed on this platform: `make setup` installs exactly these\n"
    "# (pip --require-hashes); `make lock` rewrites this file from .venv (scripts/lock.py).\n"
)


def frozen() -> list[str]:
    """`name==version` of every installed distribution but pip and the editable project.

    setuptools is kept (torch requires it at run time); pip is the installer, which
    `make setup` upgrades before it reads the lock.
    """
    out = subprocess.run(
        [sys.executable, "-m", "pip", "freeze", "--all", "--exclude-editable"],
        check=True, capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if "==" in line and not line.startswith("pip==")]


def hashes(pins: list[str]) -> dict[str, str]:
    """{name==version: sha256} from pip's report of installing exactly `pins`."""
    with tempfile.TemporaryDirectory() as tmp:
        req, report = Path(tmp) / "pins.txt", Path(tmp) / "report.json"
        req.write_text("\n".join(pins) + "\n")
        subprocess.run(
            [sys.executable, "-m", "pip", "install", "--quiet", "--dry-run", "--no-deps",
             "--ignore-installed", "-r", str(req), "--report", str(report)], check=True)
        items = json.loads(report.read_text())["install"]
    found = {}
    for item in items:
        meta, info = item["metadata"], item["download_info"]
        digest = info.get("archive_info", {}).get("hashes", {}).get("sha256")
        if digest is None:
            raise SystemExit(f"lock: pip gave no sha256 for {meta['name']} ({info['url']})")
        found[f"{meta['name'].lower()}=={meta['version']}"] = digest
    return found


def main(out: Path = Path("requirements.lock")) -> None:
    pins = frozen()
    digests = hashes(pins)
    lines = [HEADER.rstrip("\n")]
    for pin in pins:
        digest = digests.get(pin.lower())
        if digest is None:
            raise SystemExit(f"lock: {pin} is installed but pip's report does not list it")
        lines.append(f"{pin} \\\n    --hash=sha256:{digest}")
    out.write_text("\n".join(lines) + "\n")
    print(f"{out}: {len(pins)} pins, each with its sha256")


if __name__ == "__main__":
    main(*map(Path, sys.argv[1:2]))  # python scripts/lock.py [OUT]
