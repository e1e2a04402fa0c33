"""Pieces of the report page (:mod:`pipeline.results.report`): escaping and formatting
cells, the verdict badge, and the sections that are not the results tables: the robustness
map as a grid, the deviations, the provenance. All pure: data in, HTML text out."""

from __future__ import annotations

import html
import math
import re
from collections.abc import Mapping

import pandas as pd

from pipeline.results.report_assets import VERDICT_CLASS
from pipeline.results.tables import fmt


def esc(value: object) -> str:
    """HTML-escaped text of a cell: '' for None and NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return html.escape(str(value), quote=True)


def text(value: object) -> str:
    """A cell's plain text ('' for None and NaN)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value)


def num(value: object) -> str:
    """A number with three significant digits, '-' for a missing one."""
    try:
        return fmt(float(value))
    except (TypeError, ValueError):
        return esc(value) or "-"


def badge(verdict: object) -> str:
    word = text(verdict) or "-"
    cls = VERDICT_CLASS.get(word, "")
    return f'<span class="v {cls}">{esc(word)}</span>'


def basis_tag(row: Mapping) -> str:
    """What a verdict rests on where it is not the run's own seeds (readings item 20)."""
    basis = text(row.get("basis"))
    return f' <small class="basis">{esc(basis)}</small>' if basis not in ("", "-") else ""


def anchor(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def _norm(s: object) -> str:
    return re.sub(r"\s+", " ", text(s)).strip()


def markdown(md: str) -> str:
    """The subset of Markdown robustness.md uses (headings, bullets, paragraphs, links,
    code, bold) as HTML, escaped first; links keep their text only."""
    out, items, para = [], [], []

    def inline(s: str) -> str:
        s = esc(s)
        s = re.sub(r"\[([^\]]+)\]\([^)]*\)", r"\1", s)
        s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
        return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)

    def flush() -> None:
        if para:
            out.append(f"<p>{inline(' '.join(para))}</p>")
            para.clear()
        if items:
            out.append("<ul>" + "".join(f"<li>{inline(i)}</li>" for i in items) + "</ul>")
            items.clear()

    for line in md.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            flush()
            out.append(f"<h3>{inline(stripped.lstrip('#').strip())}</h3>")
        elif stripped.startswith(("- ", "* ")):
            if para:
                flush()
            items.append(stripped[2:])
        elif not stripped:
            flush()
        elif items:
            items[-1] += " " + stripped
        else:
            para.append(stripped)
    flush()
    return "".join(out)


def _true(value: object) -> bool:
    return text(value).lower() in ("true", "1", "1.0", "yes")


def _kv(pairs: Mapping[str, object]) -> str:
    return '<table class="kv">' + "".join(
        f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>" for k, v in pairs.items()
        if text(v)) + "</table>"


def robustness_section(robustness: pd.DataFrame | None, reading: str | None,
                       prov: Mapping[str, object], image: str | None = None) -> str:
    """The map as a grid of claims by assumption values (margin on hover), its reading."""
    head = ('<section id="robustness"><h2>The robustness map: a separate run</h2>')
    if robustness is None or robustness.empty:
        return head + "<p>The robustness map: not run (no robustness.csv; <code>make " \
            "robustness</code> computes it).</p></section>"
    df = robustness.copy()
    df["level"] = df["level"].astype(str) if "level" in df else "value"
    default = df[df["level"] == "default"].drop_duplicates("claim")
    points = df[df["level"] != "default"][["assumption", "value"]].drop_duplicates()
    columns = [("default", "")] + [(a, v) for a, v in points.itertuples(index=False)]
    cells = {(r.claim, r.assumption, str(r.value)): r for r in df.itertuples(index=False)}
    cells.update({(r.claim, "default", ""): r for r in default.itertuples(index=False)})
    base = {r.claim: _true(r.holds) for r in default.itertuples(index=False)}
    heads = "".join(f'<th class="vert">{esc(a if a == "default" else f"{a} = {v}")}</th>'
                    for a, v in columns)
    body = []
    for claim in dict.fromkeys(df["claim"]):
        tds = []
        for a, v in columns:
            r = cells.get((claim, a, str(v)))
            if r is None:
                tds.append('<td title="not evaluated">.</td>')
                continue
            holds = _true(r.holds)
            flip = " flip" if claim in base and holds != base[claim] else ""
            where = "default" if a == "default" else f"{a} = {v}"
            tip = (f"{claim}; {where}: {'holds' if holds else 'fails'}, margin "
                   f"{'-' if r.margin != r.margin else f'{float(r.margin):+.3g}'}")
            tds.append(f'<td class="{"good" if holds else "bad"}{flip}" title="{esc(tip)}">'
                       f'{"&#10003;" if holds else "&#10007;"}</td>')
        body.append(f'<tr><td class="name">{esc(claim)}</td>{"".join(tds)}</tr>')
    n_points = 1 + len(points)
    info = {"points": f"{n_points} (the default and {len(points)} values of "
                      f"{df['assumption'].nunique()} assumptions), {len(base) or '-'} claims",
            **prov}
    img = (f'<img class="noprint" src="{esc(image)}" alt="fig_robustness" '
           'style="max-width:100%">' if image else "")
    return (head + "<p>Each assumption's range, one at a time with the rest at default, on "
            "reduced sizes: its default is the map's own reference, not the results above. "
            "&#10003; holds, &#10007; fails, outlined where it differs from the default; hover "
            "a cell for its margin (the signed distance from the claim's threshold, positive "
            "when it holds).</p>" + _kv(info)
            + f'<div style="overflow-x:auto"><table class="grid"><thead><tr><th>claim</th>'
            f"{heads}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"
            + (f'<div class="md">{markdown(reading)}</div>' if reading else "") + img
            + "</section>")


def deviations_section(deviations: list[Mapping]) -> tuple[str, dict[str, str]]:
    """The listed deviations with anchors, and reason text -> anchor for the tables."""
    ids, items = {}, []
    for i, dev in enumerate(deviations, start=1):
        ref = f"deviation-{i}"
        ids[_norm(dev.get("reason"))] = ref
        what = (f"claim: {text(dev.get('claim'))}" if dev.get("claim") else
                " / ".join(text(dev.get(k)) or "*" for k in ("experiment", "condition",
                                                             "metric")))
        items.append(f'<li id="{ref}"><b>{i}. {esc(what)}</b>: {esc(_norm(dev.get("reason")))}'
                     "</li>")
    return ('<section id="deviations"><h2>Deviations</h2><p>What does not reproduce, and '
            "the reading or assumption it rests on (<code>data/paper/deviations.yaml</code>)."
            f"</p><ol style=\"list-style:none;padding:0\">{''.join(items)}</ol></section>", ids)


def provenance_section(prov: Mapping) -> str:
    """Commit, config, host, date, library versions; each stage's key and MCAP log."""
    scalars = {k: v for k, v in prov.items() if not isinstance(v, (dict, list))
               and k != "stages note"}
    versions = prov.get("versions") or {}
    stages = prov.get("stages") or []
    rows = "".join(
        f"<tr><td>{esc(s.get('stage'))}</td><td><code>{esc(s.get('key'))}</code></td>"
        f"<td>{esc(s.get('computed'))}</td><td><code>{esc(s.get('mcap'))}</code></td>"
        f"<td>{esc(s.get('note'))}</td></tr>" for s in stages)
    table = ("<table><thead><tr><th>stage</th><th>cache key</th><th>computed</th>"
             f"<th>MCAP log</th><th>note</th></tr></thead><tbody>{rows}</tbody></table>"
             if rows else "")
    note = text(prov.get("stages note")) or ("" if rows else "No stage entries recorded.")
    table += f"<p>{esc(note)}</p>" if note else ""
    return ('<section id="provenance"><h2>Provenance</h2>' + _kv(scalars)
            + "<h3>Library versions</h3>" + _kv(versions) + "<h3>Stages</h3>" + table
            + "<h3>Opening a stage's log in Foxglove</h3><p>Each stage's run is one MCAP file "
            "(above). In Foxglove choose <b>Open local file</b> and pick it; add a <b>3D</b> "
            "panel on <code>/scene</code> (backbone, tip, target, foam, rod) and a <b>Plot</b> "
            "panel on <code>/step.error_mm</code>, or <code>/step.action_pitch_mm</code> "
            "against <code>/step.chosen_pitch_mm</code> and <code>/step.boundary_pitch_mm</code>"
            " (the shield at work), or <code>/step.contact_N</code>. From Python: "
            "<code>madqn.record.read_steps(path)</code> (docs/mcap.md).</p></section>")
