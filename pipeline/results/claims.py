"""The paper's statements (data/paper/claims.yaml), checked on stage summaries: each row
with its seed-mean check (``passed``) and its verdict over seeds (docs/readings.md items
12, 13 and 15, :mod:`pipeline.results.verdict`).

``claim_records(summaries, rows)`` checks every entry of claims.yaml (one row per item of
its ``each``, and a ``sensitivity`` row per second reading); ``claims_frame`` tabulates
them (:data:`CLAIM_COLUMNS`). The measures are :mod:`pipeline.results.claim_checks`.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any, NamedTuple

import pandas as pd
import yaml

from pipeline.results.claim_checks import CHECKS, Outcome, factor_two, significance
from pipeline.results.paper import DATA_DIR, load_deviations
from pipeline.results.stage_frames import Summary
from pipeline.results.verdict import NO_VERDICT, ClaimVerdict

__all__ = ["CLAIMS_PATH", "CLAIM_COLUMNS", "NO_VERDICT_COUNTED", "Claim", "claim_records",
           "claims", "claims_frame", "load_statements", "withheld"]

CLAIMS_PATH = DATA_DIR / "claims.yaml"
CLAIM_COLUMNS = ["id", "claim", "passed", "detail", "verdict", "effect", "margin_low",
                 "margin_high", "n_seeds", "counted", "significant", "relative_effect",
                 "rule", "section", "figure", "stage", "quote", "deviation", "kmoc",
                 "reading_of"]
RULES = ("margin", "within", "exact", "summary")
# counted: ``claim`` (the headline), ``summary`` (beside it), ``no_verdict`` (a statement whose
# measure is shown but cannot be judged here: readings item 10); readings are ``sensitivity``
COUNTED = ("claim", "summary", "no_verdict")
NO_VERDICT_COUNTED = "no_verdict"
KMOC_READINGS = ("2d", "open")  # claims.yaml ``kmoc`` (readings items 14, 16)


class Claim(NamedTuple):
    """A row of the claims table: the seed-mean check ``passed`` and its ``judged`` verdict
    over seeds; ``counted``: ``claim`` (in the headline), ``sensitivity`` (a second reading
    of a statement) or ``summary`` (reported beside the headline); ``per_seed``: what the
    verdict rests on (arm -> values by seed); ``source``: the claims.yaml fields."""

    claim: str
    passed: bool
    detail: str
    judged: ClaimVerdict = ClaimVerdict(NO_VERDICT)
    counted: str = "claim"
    per_seed: dict[str, pd.Series] | None = None
    source: Mapping[str, Any] | None = None

    def significant(self) -> ClaimVerdict:
        """The "significantly" of its statement, judged (readings item 12)."""
        smallest = (self.source or {}).get("significant")
        arms = {k: v.to_numpy(dtype=float) for k, v in (self.per_seed or {}).items()}
        return significance(arms, None if smallest in (None, "") else float(smallest))


class Statement(NamedTuple):
    """One row to check: its claims.yaml entry's fields with ``{fields}`` filled in."""

    claim: str
    check: str
    args: dict
    counted: str
    fields: dict


def _fill(value: Any, item: Mapping[str, Any]) -> Any:
    if isinstance(value, str):
        return value.format(**item)
    if isinstance(value, dict):
        return {k: _fill(v, item) for k, v in value.items()}
    if isinstance(value, list):
        return [_fill(v, item) for v in value]
    return value


def _validate(entry: Mapping[str, Any], where: str) -> None:
    for key in ("claim", "rule", "check"):
        if key not in entry:
            raise ValueError(f"{where}: claims.yaml entry needs {key!r}")
    if entry["rule"] not in RULES:
        raise ValueError(f"{where}: rule {entry['rule']!r} is not one of {RULES}")
    if entry["check"] not in CHECKS and entry["check"] != "factor_two":
        raise ValueError(f"{where}: check {entry['check']!r} is not one of {sorted(CHECKS)}")
    if entry.get("counted", "claim") not in COUNTED:
        raise ValueError(f"{where}: counted {entry['counted']!r} is not one of {COUNTED}")
    if entry.get("kmoc", KMOC_READINGS[0]) not in KMOC_READINGS:
        raise ValueError(f"{where}: kmoc {entry['kmoc']!r} is not one of {KMOC_READINGS}")


@lru_cache(maxsize=4)
def _load(path: str) -> tuple[Statement, ...]:
    entries = yaml.safe_load(Path(path).read_text())["claims"]
    out = []
    for entry in entries:
        _validate(entry, entry.get("id", "?"))
        shared = {k: entry.get(k, "") for k in ("id", "quote", "section", "figure", "stage",
                                                "significant")}
        for item in entry.get("each") or [{}]:
            item = {k: (f"{v:g}" if isinstance(v, float) else v) for k, v in item.items()}
            rows = [(entry, entry.get("counted", "claim"))]
            rows += [(r, "sensitivity") for r in entry.get("readings") or []]
            primary = _fill(entry["claim"], item)
            for spec, counted in rows:
                _validate(spec, f"{entry.get('id', '?')} reading")
                fields = {**shared, "measure": spec.get("measure", ""), "rule": spec["rule"],
                          "withheld": entry.get("counted") == NO_VERDICT_COUNTED,
                          "kmoc": spec.get("kmoc", ""),
                          "reading_of": primary if counted == "sensitivity" else ""}
                out.append(Statement(_fill(spec["claim"], item), spec["check"],
                                     _fill(dict(spec.get("args") or {}), item), counted,
                                     fields))
    names = [s.claim for s in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: two rows share a claim name")
    return tuple(out)


def load_statements(path: str | Path = CLAIMS_PATH) -> tuple[Statement, ...]:
    """Every row claims.yaml asks for, in its order (entries expanded over ``each``, each
    followed by its second readings)."""
    return _load(str(path))


def withheld(judged: ClaimVerdict, counted: str,
             fields: Mapping[str, Any] | None = None) -> ClaimVerdict:
    """``judged`` with its verdict taken away where the row takes none (counted
    ``no_verdict``, or a second reading of such a statement): the effect and the seeds
    stay, for the table to show."""
    if counted != NO_VERDICT_COUNTED and not (fields or {}).get("withheld"):
        return judged
    return ClaimVerdict(NO_VERDICT, judged.effect, n=judged.n)


def _record(statement: Statement, outcome: Outcome) -> Claim:
    return Claim(statement.claim, outcome.passed, outcome.detail,
                 withheld(outcome.judged, statement.counted, statement.fields),
                 statement.counted,
                 outcome.per_seed, statement.fields)


def claim_records(summaries: Mapping[str, Summary], rows: pd.DataFrame,
                  path: str | Path = CLAIMS_PATH) -> list[Claim]:
    """Every row of claims.yaml checked on ``summaries`` (the factor-of-two rows on the
    reproduced ``rows``); a row whose data is missing is not passed and says so."""
    found = []
    for st in load_statements(path):
        if st.check == "factor_two":
            found += factor_claims(rows, st)
            continue
        found.append(_record(st, CHECKS[st.check](summaries, rows, **st.args)))
    return found


def factor_claims(rows: pd.DataFrame, statement: Statement | None = None) -> list[Claim]:
    """The factor-of-two summary on the reproduced rows: all of them, then with the
    listed deviations aside (two rows, not counted)."""
    statement = statement or next(s for s in load_statements() if s.check == "factor_two")
    return [_record(statement._replace(claim=statement.claim + suffix),
                    factor_two(rows, aside))
            for aside, suffix in ((False, ""), (True, ", listed deviations aside"))]


def claims_frame(found: list[Claim], deviations: list[dict] | None = None) -> pd.DataFrame:
    """The claims table (:data:`CLAIM_COLUMNS`) of claim records."""
    def source(c: Claim, key: str) -> str:
        return str((c.source or {}).get(key, ""))

    def significant(c: Claim) -> dict:
        sig = c.significant()
        if sig.verdict == NO_VERDICT:
            return {"significant": "", "relative_effect": float("nan")}
        return {"significant": sig.verdict,
                "relative_effect": sig.effect + float(c.source["significant"])}

    return pd.DataFrame([{"id": source(c, "id"), "claim": c.claim, "passed": c.passed,
                          "detail": c.detail, "verdict": c.judged.verdict,
                          "effect": c.judged.effect, "margin_low": c.judged.low,
                          "margin_high": c.judged.high, "n_seeds": c.judged.n,
                          "counted": c.counted, **significant(c), "rule": source(c, "rule"),
                          "section": source(c, "section"), "figure": source(c, "figure"),
                          "stage": source(c, "stage"), "quote": source(c, "quote"),
                          "deviation": claim_deviation(c.claim, deviations),
                          "kmoc": source(c, "kmoc"), "reading_of": source(c, "reading_of")}
                         for c in found],
                        columns=CLAIM_COLUMNS)


def claims(summaries: Mapping[str, Summary], rows: pd.DataFrame,
           deviations: list[dict] | None = None) -> pd.DataFrame:
    """One row per claims.yaml row: its seed-mean check ``passed``, the detail, the
    verdict over seeds with the effect and its interval, what is counted, the deviation."""
    return claims_frame(claim_records(summaries, rows), deviations)


def claim_deviation(claim: str, deviations: list[dict] | None = None) -> str:
    """The reason a claim honestly does not hold, from entries ``{claim: <prefix>, reason}``
    of ``deviations.yaml`` ('' if none)."""
    for dev in load_deviations() if deviations is None else deviations:
        if "claim" in dev and claim.startswith(str(dev["claim"])):
            return str(dev.get("reason", "deviation"))
    return ""
