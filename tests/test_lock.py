"""requirements.lock (the exact versions make setup installs) agrees with pyproject.toml."""

import re
import subprocess
import sys
import tomllib

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

from pipeline.results.report_io import lock_note
from tests.conftest import ROOT


def _entries(path=ROOT / "requirements.lock") -> list[str]:
    """Each pin of a lock file as one line, ``name==version --hash=sha256:...``
    (continuations joined, comments dropped, whitespace normalised)."""
    text = path.read_text().replace("\\\n", " ")
    lines = (" ".join(line.split("#", 1)[0].split()) for line in text.splitlines())
    return [line for line in lines if line]


def _pins() -> dict[str, str]:
    """{name: version} of requirements.lock, each entry checked to carry its sha256."""
    pins = {}
    for line in _entries():
        pin, *options = line.split()
        name, _, version = pin.partition("==")
        assert version, f"requirements.lock: {pin!r} is not an exact pin"
        assert any(re.fullmatch(r"--hash=sha256:[0-9a-f]{64}", o) for o in options), (
            f"requirements.lock: {pin} has no sha256")
        pins[canonicalize_name(name)] = Version(version).public
    return pins


def test_every_dependency_is_pinned_inside_its_range():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = [*project["dependencies"], *project["optional-dependencies"]["dev"]]
    pins = _pins()
    for spec in map(Requirement, wanted):
        name = canonicalize_name(spec.name)
        assert name in pins, f"{spec.name} is in pyproject.toml but not in requirements.lock"
        assert spec.specifier.contains(pins[name], prereleases=True), (
            f"requirements.lock pins {spec.name}=={pins[name]}, outside {spec.specifier}")


def test_the_report_names_the_lock():
    assert lock_note().startswith("requirements.lock (blake2b ")


def test_make_lock_rewrites_the_lock_it_was_installed_from(tmp_path):
    """scripts/lock.py on the environment make setup installed gives back every pin and
    sha256 of requirements.lock (an environment with more installed gives more pins)."""
    out = tmp_path / "requirements.lock"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "lock.py"), str(out)], check=True,
                   capture_output=True, timeout=600)
    locked, made = set(_entries()), set(_entries(out))
    assert len(locked) > 50 and locked <= made, locked - made
