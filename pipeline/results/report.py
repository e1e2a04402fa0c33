"""The reproduction on one page: ``figures/index.html``, built from the written tables.

:func:`build_page` is pure: the results and claims frames (``results.csv``,
``claims.csv``), the deviations (``data/paper/deviations.yaml``), the robustness map
(``robustness.csv`` and its reading ``robustness.md``, or ``None``), the figures as image
sources (data URIs) and provenance dicts in, one self-contained HTML string out: CSS and
a few lines of JavaScript inline (sorting, filtering), nothing fetched from a network.
Every verdict is shown as a word in a coloured badge, never as a colour alone. Reading
the files and the provenance is :mod:`pipeline.results.report_io`'s.
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from pipeline.results.one_run import headline_note
from pipeline.results.report_assets import (
    CSS,
    FIGURES,
    HOST_JS,
    HOST_SECTION,
    JS,
    STAGE_FIGURE,
    VERDICT_CLASS,
    PaperFigure,
)
from pipeline.results.report_parts import (
    _norm,
    _true,
    anchor,
    badge,
    basis_tag,
    deviations_section,
    esc,
    num,
    provenance_section,
    robustness_section,
    text,
)
from pipeline.results.tables import consistent_count_line as consistent_count

CLAIM_ORDER = ("holds", "inconclusive", "contradicted")
ROW_ORDER = ("reproduced", "deviates", "inconclusive", "contradicted")
PHRASE = {"holds": "hold", "inconclusive": "are inconclusive",
          "contradicted": "are contradicted", "-": "take no verdict"}
TITLE = ("Towards Safe Control of Continuum Manipulator Using Shielded Multiagent "
         "Reinforcement Learning")
_STAGE_WORDS = (("shielding", "trajectory"), ("payload", "payload"), ("nitinol", "nitinol"),
                ("foam", "foam"), ("rod contact", "collision"), ("factor of 2", "tables"))


def claim_stages(row: Mapping) -> list[str]:
    """The stages a claim reads: claims.csv's ``stage`` column, else from its wording."""
    given = text(row.get("stage"))
    if given:
        return [s.strip() for s in given.split(",") if s.strip()]
    claim = text(row.get("claim"))
    head = claim.split(":", 1)[0]
    if ":" in claim and head.isidentifier() and head in STAGE_FIGURE:
        return [head]
    return [stage for word, stage in _STAGE_WORDS if word in claim.lower()][:1] or ["all"]


def claim_figure(row: Mapping, stages: list[str]) -> str | None:
    """The figure file a claim concerns: claims.csv's ``figure``, else by its stage."""
    given = text(row.get("figure")).strip()
    for f in FIGURES:
        if given and (given.startswith(f.file) or f.number is not None
                      and given in (f"Fig. {f.number}", str(f.number))):
            return f.file
    if given:
        return None
    if stages == ["payload"] and "point" in text(row.get("claim")):
        return "fig08_payload_point"
    return STAGE_FIGURE.get(stages[0]) if len(stages) == 1 else None


def verdict_counts(claims: pd.DataFrame) -> dict[str, int]:
    """Counted claims (``counted == "claim"``) by verdict."""
    counted = claims[claims["counted"].astype(str) == "claim"] if "counted" in claims else claims
    counts = counted["verdict"].astype(str).value_counts()
    return {v: int(counts.get(v, 0)) for v in (*CLAIM_ORDER, "-") if v != "-" or counts.get(v)}


def claim_ids(claims: pd.DataFrame) -> list[str]:
    """A unique anchor per claim row: ``claim-<id>`` (claims.csv's ``id``) or its number."""
    out: list[str] = []
    ids = claims["id"] if "id" in claims.columns else [None] * len(claims)
    for i, given in enumerate(ids):
        rid = "claim-" + (anchor(text(given)) or str(i + 1))
        out.append(rid if rid not in out else f"{rid}-{i + 1}")
    return out


def _select(table: str, key: str, label: str, values: list[str]) -> str:
    opts = "".join(f'<option value="{esc(v)}">{esc(v)}</option>' for v in values)
    return (f'<label>{esc(label)} <select data-table="{table}" data-key="{key}">'
            f'<option value="">all</option>{opts}</select></label>')


def _filters(table: str, selects: list[tuple[str, str, list[str]]]) -> str:
    """The selects above a table (key, label, values) and its count of rows shown."""
    return ('<div class="filters">' + "".join(_select(table, *s) for s in selects)
            + f'<span class="shown" id="{table}-shown"></span></div>')


def _header(cols: list[str]) -> str:
    return "<thead><tr>" + "".join(f'<th class="sort">{esc(c)}</th>' for c in cols) + \
        "</tr></thead>"


def _long(value: object, limit: int = 90) -> str:
    """A long text cell: its start, the rest behind a click (all of it when printed)."""
    s = _norm(value)
    if len(s) <= limit:
        return esc(s)
    return f"<details><summary>{esc(s[:limit])}...</summary>{esc(s)}</details>"


def _deviation_cell(value: object, dev_ids: Mapping[str, str]) -> str:
    """A link to the listed deviation (its text on hover), or the text if none matches."""
    s = _norm(value)
    ref = dev_ids.get(s)
    if not s or not ref:
        return _long(s, 60)
    return f'<a href="#{ref}" title="{esc(s)}">deviation {ref.split("-")[-1]}</a>'


def _ordered(values, order) -> list[str]:
    present = list(dict.fromkeys(str(v) for v in values))
    return [v for v in order if v in present] + [v for v in present if v not in order]


def claims_section(claims: pd.DataFrame, dev_ids: Mapping[str, str]) -> str:
    """Every row of claims.csv, with its verdict, interval, stage, figure and deviation."""
    quoted = "quote" in claims.columns
    cols = ["claim", "verdict", "effect", "95% CI", "seeds", "counted", "stage", "figure",
            *(["paper"] if quoted else []), "detail", "deviation"]
    rows, stages_seen = [], []
    for rid, r in zip(claim_ids(claims), claims.to_dict("records"), strict=True):
        stages = claim_stages(r)
        stages_seen += stages
        fig = claim_figure(r, stages)
        fig_cell = (f'<a href="#fig-{anchor(fig)}">{esc(fig)}</a>' if fig
                    else esc(r.get("figure")))
        lo, hi = r.get("margin_low"), r.get("margin_high")
        ci = "-" if lo is None or lo != lo else f"[{num(lo)}, {num(hi)}]"
        seeds = text(r.get("n_seeds"))
        paper = ""
        if quoted:
            sec = text(r.get("section"))
            paper = (f'<td><span class="quote">{esc(_norm(r.get("quote")))}</span>'
                     + (f" (Sec. {esc(sec)})" if sec and sec != "-" else "") + "</td>")
        rows.append(
            f'<tr id="{rid}" data-verdict="{esc(r.get("verdict"))}" '
            f'data-counted="{esc(text(r.get("counted")) or "claim")}" '
            f'data-stage="{esc(" ".join(stages))}">'
            f'<td>{esc(r.get("claim"))}</td>'
            f'<td data-sort="{esc(r.get("verdict"))}">{badge(r.get("verdict"))}{basis_tag(r)}</td>'
            f'<td class="num" data-sort="{esc(r.get("effect"))}">{num(r.get("effect"))}</td>'
            f'<td class="num">{ci}</td><td class="num">{esc(seeds.split(".")[0])}</td>'
            f'<td>{esc(text(r.get("counted")) or "claim")}</td><td>{esc(", ".join(stages))}</td>'
            f"<td>{fig_cell}</td>{paper}<td>{_long(r.get('detail'))}</td>"
            f"<td>{_deviation_cell(r.get('deviation'), dev_ids)}</td></tr>")
    filters = _filters("claims-table", [
        ("verdict", "verdict", _ordered(claims["verdict"], CLAIM_ORDER)),
        ("stage", "experiment", sorted(set(stages_seen))),
        ("counted", "counted", _ordered(claims.get("counted", ["claim"]), ("claim",)))])
    return (f'<section id="claims"><h2>The paper\'s statements ({len(claims)} rows)</h2>'
            "<p>One row per row of <code>claims.csv</code>. The verdict judges the 95 % "
            "t-interval over seeds of the per-seed margin (the effect; positive when the "
            "statement holds); rows <code>counted</code> as <i>sensitivity</i> (a second "
            "reading) or <i>summary</i> are shown beside the counted claims. Click a header "
            "to sort.</p>"
            f'{filters}<table id="claims-table">{_header(cols)}<tbody>{"".join(rows)}'
            "</tbody></table>"
            "</section>")


def results_section(results: pd.DataFrame, dev_ids: Mapping[str, str]) -> str:
    """Every reported number against its reproduction (results.csv)."""
    cols = ["experiment", "condition", "metric", "reported", "reproduced", "95% CI", "seeds",
            "ratio", "ratio 95% CI", "verdict", "in 1-seed PI", "deviation"]
    rows = []
    for r in results.to_dict("records"):
        ratio_ci = ("-" if r.get("ratio_low") is None or r.get("ratio_low") != r.get("ratio_low")
                    else f"[{num(r.get('ratio_low'))}, {num(r.get('ratio_high'))}]")
        pi = r.get("reported_in_pi")
        pi = "-" if text(pi) in ("", "nan", "None") else ("yes" if _true(pi) else "no")
        rows.append(
            f'<tr data-verdict="{esc(r.get("verdict"))}" data-stage="{esc(r.get("experiment"))}">'
            + "".join(f"<td>{esc(r.get(k))}</td>" for k in ("experiment", "condition", "metric"))
            + "".join(f'<td class="num" data-sort="{esc(r.get(k))}">{num(r.get(k))}</td>'
                      for k in ("reported", "reproduced"))
            + f'<td class="num">[{num(r.get("ci_low"))}, {num(r.get("ci_high"))}]</td>'
            + f'<td class="num">{esc(text(r.get("n_seeds")).split(".")[0])}</td>'
            + f'<td class="num" data-sort="{esc(r.get("ratio"))}">{num(r.get("ratio"))}</td>'
            + f'<td class="num">{ratio_ci}</td>'
            + f'<td data-sort="{esc(r.get("verdict"))}">{badge(r.get("verdict"))}'
            + f"{basis_tag(r)}</td>"
            + f"<td>{pi}</td><td>{_deviation_cell(r.get('deviation'), dev_ids)}</td></tr>")
    filters = _filters("numbers-table", [
        ("verdict", "verdict", _ordered(results["verdict"], ROW_ORDER)),
        ("stage", "experiment", list(dict.fromkeys(results["experiment"].astype(str))))])
    return ('<section id="numbers"><h2>The reported numbers</h2>'
            "<p>Seed means with 95 % percentile bootstrap CIs; ratio = reproduced / reported, "
            "judged by its 95 % t-interval against the bands 0.8-1.25 (reproduced) and 0.5-2 "
            "(deviates); a straddled edge is inconclusive, and a reported 0 takes no ratio "
            "(-). <i>In 1-seed PI</i>: whether the reported value lies in the 95 % "
            "prediction interval of a single seed's value (the paper ran one robot).</p>"
            f'{filters}<table id="numbers-table">{_header(cols)}<tbody>{"".join(rows)}'
            "</tbody></table>"
            "</section>")


def figure_rows(fig: PaperFigure, results: pd.DataFrame) -> pd.DataFrame:
    """The results rows a figure supports."""
    if fig.experiment is None:
        return results.iloc[0:0]
    rows = results[results["experiment"].astype(str) == fig.experiment]
    cond = rows["condition"].astype(str)
    if fig.condition_prefix:
        rows = rows[cond.str.startswith(fig.condition_prefix)]
    if fig.exclude_prefix:
        rows = rows[~cond.str.startswith(fig.exclude_prefix)]
    return rows


def figures_section(figures: Mapping[str, str], results: pd.DataFrame,
                    claims: pd.DataFrame) -> str:
    """Each figure beside the paper's caption, the numbers it supports and its claims."""
    by_fig: dict[str, list[str]] = {}
    for rid, r in zip(claim_ids(claims), claims.to_dict("records"), strict=True):
        fig = claim_figure(r, claim_stages(r))
        if fig:
            by_fig.setdefault(fig, []).append(
                f'<li><a href="#{rid}">{esc(r.get("claim"))}</a> {badge(r.get("verdict"))}</li>')
    parts = ['<section id="figures"><h2>The figures</h2>']
    for fig in FIGURES:
        head = (f"Fig. {fig.number} of the paper" if fig.number else "Beyond the paper")
        img = (f'<img src="{esc(figures[fig.file])}" alt="{esc(fig.file)}: {esc(fig.title)}">'
               if fig.file in figures else f"<p>{esc(fig.file)}.png was not drawn.</p>")
        rows = figure_rows(fig, results)
        table = "".join(
            f"<tr><td>{esc(r['condition'])}</td><td>{esc(r['metric'])}</td>"
            f'<td class="num">{num(r["reported"])}</td><td class="num">{num(r["reproduced"])}'
            f"</td><td>{badge(r['verdict'])}</td></tr>" for r in rows.to_dict("records"))
        table = (f"<table><thead><tr><th>condition</th><th>metric</th><th>paper</th>"
                 f"<th>here</th><th>verdict</th></tr></thead><tbody>{table}</tbody></table>"
                 if table else "")
        claims_list = (f"<p>The statements it concerns:</p><ul>{''.join(by_fig[fig.file])}</ul>"
                       if fig.file in by_fig else "")
        parts.append(
            f'<figure id="fig-{anchor(fig.file)}"><h3>{esc(fig.file)}: {esc(fig.title)}</h3>'
            f'<div class="pair"><div>{img}</div><div><figcaption><b>{esc(head)}.</b> '
            f"{esc(fig.caption)}</figcaption>{table}{claims_list}</div></div></figure>")
    return "".join(parts) + "</section>"


def build_page(results: pd.DataFrame, claims: pd.DataFrame, *,
               figures: Mapping[str, str] | None = None, deviations: list[Mapping] = (),
               robustness: pd.DataFrame | None = None, robustness_md: str | None = None,
               provenance: Mapping | None = None,
               robustness_provenance: Mapping | None = None,
               robustness_image: str | None = None, outliers: str = "") -> str:
    """The whole page as one HTML string (see the module docstring); ``outliers``: the
    section of the seeds that fail a path (:func:`pipeline.results.seed_outliers.
    html_section`)."""
    prov = dict(provenance or {})
    counts = verdict_counts(claims)
    total = sum(counts.values())
    n = pd.to_numeric(claims.get("n_seeds", pd.Series(dtype=float)), errors="coerce").max()
    seeds = prov.get("seeds") or (int(n) if n == n else "-")
    boxes = "".join(f'<div class="count {VERDICT_CLASS.get(v, "")}"><b>{n}</b>'
                    f'{esc("no verdict" if v == "-" else v)}</div>' for v, n in counts.items())
    row_counts = results["verdict"].astype(str).value_counts()
    rows_line = ", ".join(f"{int(row_counts.get(v, 0))} {v}" for v in ROW_ORDER)
    no_ratio = int(row_counts.get("-", 0))
    dev_html, dev_ids = deviations_section(list(deviations))
    verdict = (
        f'<section id="verdict"><p><b>Of the paper\'s {total} counted statements, '
        + ", ".join(f"{n} {PHRASE.get(v, v)}" for v, n in counts.items())
        + f"</b> on {esc(prov.get('plant', 'the twin'))}, over {esc(seeds)} seeds per stage "
        f"(commit <code data-host=\"commit\">{esc(prov.get('commit', 'unknown'))}</code>, "
        f"profile "
        f"{esc(prov.get('profile', '-'))}, config hash <code>{esc(prov.get('config_hash', '-'))}"
        f"</code>).</p><div class=\"verdict\">{boxes}</div><p>Of its {len(results)} reported "
        f"numbers: {rows_line}" + (f", {no_ratio} take no ratio" if no_ratio else "")
        + ". Sensitivity and summary rows of the statements are listed, not counted."
        + (f" {esc(note)}" if (note := headline_note(results, claims)) else "") + "</p>"
        + (f"<p><b>{esc(over)}</b> (readings item 21, <code>figures/consistent.md</code>)."
           "</p>" if (over := consistent_count(claims)) else "")
        + "</section>")
    nav = "".join(f'<a href="#{a}">{t}</a>' for a, t in (
        ("claims", "statements"), ("numbers", "numbers"), ("figures", "figures"),
        ("robustness", "robustness map"), ("deviations", "deviations"),
        ("host", "this host"), ("provenance", "provenance")))
    body = (verdict + claims_section(claims, dev_ids) + outliers
            + results_section(results, dev_ids)
            + figures_section(figures or {}, results, claims)
            + robustness_section(robustness, robustness_md, robustness_provenance or {},
                                 robustness_image)
            + dev_html + HOST_SECTION + provenance_section(prov))
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>Reproduction report: {esc(TITLE)}</title><style>{CSS}</style></head><body>"
            f"<h1>Reproduction report</h1><p class=\"sub\">{esc(TITLE)} (Ji et al., IEEE RA-L), "
            f"reproduced on {esc(prov.get('plant', 'the hardware twin'))}.</p>"
            f"<nav>{nav}</nav>{body}<script src=\"host.js\"></script><script>{JS}{HOST_JS}"
            "</script></body></html>\n")
