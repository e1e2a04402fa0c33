"""Sharing computed stages: real entries exported to one archive, imported into another
cache and read back as hits; tampered, partial and unsafe archives refused."""

import io
import json
import shutil
import subprocess
import sys
import tarfile
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest
from hydra import compose, initialize_config_dir

from pipeline.engine import cache as cache_mod
from pipeline.engine import share, share_cli
from pipeline.engine.cache import MANIFEST, Cache, file_records
from pipeline.engine.config import register
from pipeline.engine.runner import Resolver
from tests.conftest import ROOT

# the cheapest real chain: trajectory and its upstream hw_train, smoke sizes, one seed
TINY = ("stage=trajectory", "profile=smoke", "seeds=1")


def _cfg(cache_dir: Path, *extra: str):
    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="config", overrides=[*TINY, f"cache.dir={cache_dir}", *extra])


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A cache holding hw_train and trajectory (about 3 s), and their exported archive."""
    root = tmp_path_factory.mktemp("share")
    resolver = Resolver(_cfg(root / "cache"))
    traj = resolver.ensure("trajectory")
    cache = Cache(root / "cache")
    entries = share.closure(cache, [("trajectory", traj.key)])
    report = share.export(cache, entries, root / "trajectory.tar.gz")
    return SimpleNamespace(root=root, cache=cache, entries=entries, archive=report.path,
                           code=resolver.code, traj=traj, hw=resolver.entries["hw_train"])


def _rewrite(src: Path, dst: Path, edit: Callable[[str, bytes], bytes | None] = lambda n, d: d,
             extra: tuple[tuple[tarfile.TarInfo, bytes], ...] = ()) -> Path:
    """A copy of the archive ``src`` with each member's bytes passed through ``edit``
    (None drops the member) and ``extra`` members appended."""
    with tarfile.open(src) as tin, tarfile.open(dst, "w") as tout:
        for m in tin.getmembers():
            data = edit(m.name, tin.extractfile(m).read())
            if data is not None:
                info = tarfile.TarInfo(m.name)
                info.size, info.mode = len(data), m.mode
                tout.addfile(info, io.BytesIO(data))
        for info, data in extra:
            info.size = len(data) if info.isreg() else 0
            tout.addfile(info, io.BytesIO(data) if info.isreg() else None)
    return dst


def _left_in(cache_root: Path) -> list[str]:
    """What a cache holds besides the lock files (temporary folders included)."""
    return sorted(str(p.relative_to(cache_root)) for p in cache_root.glob("*/*")
                  if not p.name.endswith(".lock"))


def test_export_then_import_gives_identical_entries_read_back_as_hits(source, tmp_path,
                                                                      caplog):
    hw, traj = source.hw, source.traj
    assert [(e.stage, e.key) for e in source.entries] == [("hw_train", hw.key),
                                                         ("trajectory", traj.key)]
    with tarfile.open(source.archive) as tar:
        names = tar.getnames()
    assert names[0] == share.INDEX  # first, so that a cut-short archive still lists its entries
    assert f"trajectory/{traj.key}/{MANIFEST}" in names
    assert f"hw_train/{hw.key}/madqn.pt" in names

    dest = tmp_path / "cache"
    report = share.import_archive(Cache(dest), source.archive)
    assert [(e.stage, e.key) for e in report.imported] == [("hw_train", hw.key),
                                                          ("trajectory", traj.key)]
    assert report.skipped == [] and report.refused == []
    for e in source.entries:
        copy = dest / e.stage / e.key
        assert file_records(copy) == file_records(e.path)  # every file, byte for byte
        assert (copy / MANIFEST).read_bytes() == (e.path / MANIFEST).read_bytes()
    assert _left_in(dest) == [f"hw_train/{hw.key}", f"trajectory/{traj.key}"]  # no temp left

    resolver = Resolver(_cfg(dest), code=source.code)
    with caplog.at_level("INFO", logger="pipeline"):
        assert resolver.ensure("trajectory").path == dest / "trajectory" / traj.key
        assert resolver.ensure("hw_train").path == dest / "hw_train" / hw.key
    lines = [r.getMessage() for r in caplog.records]
    assert f"[trajectory] cached {traj.key}" in lines and f"[hw_train] cached {hw.key}" in lines
    assert not any("computing" in line for line in lines)


def test_reimport_skips_the_entries_already_there(source, tmp_path):
    dest = Cache(tmp_path / "cache")
    share.import_archive(dest, source.archive)
    again = share.import_archive(dest, source.archive)
    assert again.imported == [] and again.refused == []
    assert [(e.stage, e.key) for e in again.skipped] == [(e.stage, e.key) for e in source.entries]


def test_a_tampered_file_refuses_its_entry_and_names_it(source, tmp_path):
    target = f"trajectory/{source.traj.key}/summary.parquet"

    def flip(name: str, data: bytes) -> bytes:  # same size: only the hash can tell
        return data[:100] + bytes([data[100] ^ 0xFF]) + data[101:] if name == target else data

    archive = _rewrite(source.archive, tmp_path / "tampered.tar", flip)
    dest = tmp_path / "cache"
    report = share.import_archive(Cache(dest), archive)
    assert [(e.stage, e.key) for e in report.imported] == [("hw_train", source.hw.key)]
    [refused] = report.refused
    assert (refused.stage, refused.key) == ("trajectory", source.traj.key)
    assert str(refused) == (f"trajectory/{source.traj.key}: summary.parquet differs from "
                            "its recorded hash")
    assert _left_in(dest) == [f"hw_train/{source.hw.key}"]  # nothing of the refused entry
    assert Cache(dest).lookup("trajectory", source.traj.key) is None


@pytest.mark.parametrize("edit,reason", [
    (lambda name, data: None if name.endswith("trajectory/KEY/run.mcap") else data,
     "run.mcap is missing from the archive"),
    (lambda name, data: None if name.endswith(f"trajectory/KEY/{MANIFEST}") else data,
     f"{MANIFEST} is missing from the archive"),
    (lambda name, data: (json.dumps({**json.loads(data), "config": {"seeds": 9}}).encode()
                         if name.endswith(f"trajectory/KEY/{MANIFEST}") else data),
     "recorded inputs hash to"),
], ids=["file-missing", "manifest-missing", "manifest-edited"])
def test_a_partial_or_rewritten_entry_is_refused(source, tmp_path, edit, reason):
    key = source.traj.key
    archive = _rewrite(source.archive, tmp_path / "partial.tar",
                       lambda n, d: edit(n.replace(key, "KEY"), d))
    dest = tmp_path / "cache"
    report = share.import_archive(Cache(dest), archive)
    [refused] = report.refused
    assert refused.key == key and reason in refused.reason
    assert _left_in(dest) == [f"hw_train/{source.hw.key}"]


def test_an_extra_file_and_a_cut_short_archive_are_refused(source, tmp_path):
    stray = tarfile.TarInfo(f"trajectory/{source.traj.key}/extra.bin")
    archive = _rewrite(source.archive, tmp_path / "extra.tar", extra=((stray, b"x"),))
    [refused] = share.import_archive(Cache(tmp_path / "a"), archive).refused
    assert refused.reason == f"extra.bin is not in its {MANIFEST}"

    whole = _rewrite(source.archive, tmp_path / "whole.tar")
    with tarfile.open(whole) as tar:
        cut_at = tar.getmember(f"trajectory/{source.traj.key}/run.mcap").offset_data + 100
    cut = tmp_path / "cut.tar"
    cut.write_bytes(whole.read_bytes()[:cut_at])
    report = share.import_archive(Cache(tmp_path / "b"), cut)
    assert [e.stage for e in report.imported] == ["hw_train"]
    [refused] = report.refused
    assert refused.stage == "trajectory" and "run.mcap" in refused.reason
    assert _left_in(tmp_path / "b") == [f"hw_train/{source.hw.key}"]


def _member(name: str, kind: bytes = tarfile.REGTYPE, link: str = "") -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type, info.linkname = kind, link
    return info


@pytest.mark.parametrize("member,why", [
    (_member("../evil.txt"), "a path with '..'"),
    (_member("hw_train/KEY/../../../evil.txt"), "a path with '..'"),
    (_member("/tmp/evil.txt"), "an absolute path"),
    (_member("hw_train/KEY/link", tarfile.SYMTYPE, "/etc/passwd"), "a link"),
    (_member("hw_train/KEY/hard", tarfile.LNKTYPE, "cache-archive.json"), "a link"),
    (_member("hw_train/KEY/dev", tarfile.CHRTYPE), "a device or pipe"),
], ids=["dotdot", "dotdot-inside", "absolute", "symlink", "hardlink", "device"])
def test_an_unsafe_member_refuses_the_whole_archive(source, tmp_path, member, why):
    member.name = member.name.replace("KEY", source.hw.key)
    archive = _rewrite(source.archive, tmp_path / "bad.tar", extra=((member, b"evil"),))
    dest = tmp_path / "nested" / "cache"
    with pytest.raises(share.ShareError, match="nothing imported") as err:
        share.import_archive(Cache(dest), archive)
    assert repr(member.name) in str(err.value) and why in str(err.value)
    assert not dest.exists() or _left_in(dest) == []  # not even the good entries
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "nested" / "evil.txt").exists()


def test_export_refuses_a_missing_upstream_entry_and_all_leaves_out_damage(source, tmp_path):
    copy = Cache(tmp_path / "cache")
    shutil.copytree(source.cache.root, copy.root)
    shutil.rmtree(copy.entry_path("hw_train", source.hw.key))
    with pytest.raises(share.ShareError, match=f"hw_train/{source.hw.key} \\(needed by "
                                               f"trajectory/{source.traj.key}\\): not in"):
        share.closure(copy, [("trajectory", source.traj.key)])
    (copy.entry_path("trajectory", source.traj.key) / "run.mcap").write_bytes(b"cut")
    entries, left_out = share.all_entries(copy)
    assert entries == [] and [r.stage for r in left_out] == ["trajectory"]
    with pytest.raises(share.ShareError, match="no cache entries"):
        share.export(copy, entries, tmp_path / "empty.tar")
    assert not (tmp_path / "empty.tar").exists()


def test_the_stage_command_exports_the_stage_and_its_upstream(source, tmp_path, monkeypatch,
                                                              capsys):
    monkeypatch.setattr(cache_mod, "source_fingerprint", lambda *a, **k: source.code)
    out = tmp_path / "t.tgz"
    argv = ["export", *TINY, f"cache.dir={source.cache.root}", "--out", str(out)]
    assert share_cli.cli(argv) == 0
    printed = capsys.readouterr().out
    assert f"hw_train/{source.hw.key}" in printed and "exported 2 entries" in printed
    with tarfile.open(out) as tar:
        assert json.loads(tar.extractfile(share.INDEX).read())["entries"] == [
            {"stage": e.stage, "key": e.key} for e in source.entries]
    assert share_cli.cli(["export", "stage=payload", *TINY[1:], f"cache.dir={source.cache.root}",
                      "--out", str(tmp_path / "p.tar")]) == 1
    assert "holds no entry payload/" in capsys.readouterr().err
    assert share_cli.cli(["export", "stage=trajectory", "seeds=0", "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("error: seeds: must be >= 1")


def test_the_command_line_exports_all_and_imports(source, tmp_path, capsys):
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "pipeline", "cache", *args], cwd=ROOT,
                              capture_output=True, text=True, timeout=120)

    archive = tmp_path / "all.tar"
    out = run("export", "--all", f"cache.dir={source.cache.root}", "--out", str(archive))
    assert out.returncode == 0, out.stderr
    assert "exported 2 entries" in out.stdout
    dest = tmp_path / "cache"
    first = run("import", str(archive), f"cache.dir={dest}")
    assert first.returncode == 0, first.stderr
    assert f"imported trajectory/{source.traj.key}" in first.stdout
    assert "imported 2, skipped 0, refused 0 of 2 entries" in first.stdout
    again = run("import", str(archive), f"cache.dir={dest}")
    assert f"skipped hw_train/{source.hw.key} (already in the cache)" in again.stdout
    assert "imported 0, skipped 2, refused 0 of 2 entries" in again.stdout

    bad = _rewrite(archive, tmp_path / "bad.tar", extra=((_member("../x"), b"x"),))
    assert share_cli.cli(["import", str(bad), f"cache.dir={tmp_path / 'other'}"]) == 1
    assert "refused member '../x'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:  # neither stage= nor --all
        share_cli.cli(["export", "--out", str(archive)])
    assert usage.value.code == 2 and "stage=<name>) or --all" in capsys.readouterr().err


def test_why_names_hits_and_what_a_miss_changed(source, capsys):
    from pipeline.engine import why_cli

    cache_dir = source.root / "cache"
    assert why_cli.report(Resolver(_cfg(cache_dir), code=source.code), "trajectory") == [
        f"hw_train: hit {source.hw.key}", f"trajectory: hit {source.traj.key}"]
    moved = why_cli.report(Resolver(_cfg(cache_dir, "shield.K_mm=1.5"), code=source.code),
                       "trajectory")
    assert moved[0] == f"hw_train: hit {source.hw.key}"
    assert moved[1].startswith("trajectory: miss ") and "shield.K_mm 2.0 -> 1.5" in moved[1]
    assert why_cli.cli([*TINY, f"cache.dir={cache_dir}"]) == 0
    assert "trajectory: " in capsys.readouterr().out
    assert why_cli.cli(["profile=smoke"]) == 2  # no stage named
