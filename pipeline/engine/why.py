"""Why a stage reruns: what differs between its new cache key's inputs and the newest
entry the cache holds for that stage (config keys, upstream entries, code, libraries).

The runner logs it beside every ``computing`` line, as Snakemake's and DVC's users ask:

    [payload] computing 3f2a...: baseline_kmoc.gain 1.0 -> 0.5
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

MANIFEST = "manifest.json"
SHOWN = 4  # differences named in one line; the rest are counted


def _flat(node: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Dotted leaves of a nested dict (lists are leaves)."""
    if isinstance(node, Mapping):
        for k, v in node.items():
            yield from _flat(v, f"{prefix}.{k}" if prefix else str(k))
    else:
        yield prefix, node


def differences(before: Mapping, after: Mapping) -> list[str]:
    """``key a -> b`` for every dotted leaf that differs between two nested dicts."""
    old, new = dict(_flat(before)), dict(_flat(after))
    out = []
    for k in sorted(set(old) | set(new)):
        if old.get(k, "<unset>") != new.get(k, "<unset>"):
            out.append(f"{k} {old.get(k, '<unset>')!r} -> {new.get(k, '<unset>')!r}")
    return out


def newest_manifest(stage_dir: Path, exclude_key: str) -> dict | None:
    """The manifest of the most recently written entry under ``stage_dir`` (not the key
    about to be computed), or None."""
    found = [(p.stat().st_mtime, p) for p in stage_dir.glob(f"*/{MANIFEST}")
             if p.parent.name != exclude_key and not p.parent.name.startswith(".")]
    if not found:
        return None
    try:
        return json.loads(max(found)[1].read_text())
    except (OSError, ValueError):
        return None


def explain(previous: dict | None, config: Mapping, upstream: Mapping[str, str], code: str,
            versions: Mapping[str, str], shown: int | None = SHOWN) -> str:
    """One line: why a key differs from the ``previous`` entry's manifest; the first
    ``shown`` reasons named and the rest counted (None: every reason named)."""
    if previous is None:
        return "no earlier entry of this stage"
    before = {**previous.get("config", {}), **previous.get("key_extra", {})}
    reasons = [f"config {d}" for d in differences(before, config)]
    if "upstream" in previous:
        reasons += [f"upstream {u} changed" for u in sorted(set(upstream) | set(
            previous["upstream"])) if previous["upstream"].get(u) != upstream.get(u)]
    if previous.get("code") != code:
        reasons.append("the code that computes results changed")
    reasons += [f"library {d}" for d in differences(previous.get("versions", {}), versions)]
    if not reasons:
        return "its earlier entry was removed or damaged"
    if shown is None:
        return "; ".join(reasons)
    more = len(reasons) - shown
    return "; ".join(reasons[:shown]) + (f"; and {more} more (why --all names them)"
                                         if more > 0 else "")
