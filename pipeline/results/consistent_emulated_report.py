"""The report of readings item 22 (``figures/consistent_emulated.md`` and ``.csv``): the
emulators' check, length scales and Sobol indices, the default twin's implausibility, the
simulator runs' own, and each wave's region per rho. Called by
:mod:`pipeline.results.consistent_emulated`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.results import emulator as em
from pipeline.results import implausibility as imp
from pipeline.results import sobol

SOBOL_M = 12  # 2^12 base rows: 2^12 (d + 2) emulator means per observation


def _f(v: float, fmt: str = ".3g") -> str:
    return "-" if not np.isfinite(v) else format(v, fmt)


def _item21_waves(path: Path) -> np.ndarray:
    return np.array([json.loads(line)["wave"] for line in path.read_text().splitlines()
                     if line.strip()])


TITLE = "the consistent twins by emulators"  # the members' headline and section


INTERIOR_I = 1.5  # readings item 23: a kept run as close as this on every observation
INTERIOR_RANGE = (5, 95)  # percentiles of the kept runs each number must lie between


def interior(s, rms: list[np.ndarray], keep: np.ndarray, i_run: np.ndarray,
             label: str) -> str:
    """Readings item 23's test, "the paper's numbers lie inside the family", over the runs
    ``keep`` (p,) selects: each of the four numbers and each robot's square/circle ratio
    inside the 5-95 % range of those runs' seed means, and one of them with every I at
    most 1.5."""
    means = np.column_stack([r.mean(axis=1) for r in rms])[keep]
    quantities = [(ob, means[:, j], s.z[j]) for j, ob in enumerate(s.ids)]
    for a, b in s.pairs:
        sq, ci = (b, a) if "square" in s.ids[b] else (a, b)
        quantities.append((f"{s.ids[sq].split('_')[0]} square/circle",
                           means[:, sq] / means[:, ci], s.z[sq] / s.z[ci]))
    if not keep.any():
        return f"The paper's numbers inside the family, {label}: no run kept."
    parts, inside = [], True
    for name, values, z in quantities:
        lo, hi = np.percentile(values, INTERIOR_RANGE)
        ok = bool(lo <= z <= hi)
        inside &= ok
        parts.append(f"{name} {z:.2f} {'in' if ok else 'outside'} [{lo:.2f}, {hi:.2f}]")
    close = int(np.all(i_run[keep] <= INTERIOR_I, axis=1).sum())
    inside &= close > 0
    return (f"The paper's numbers inside the family (readings item 23), {label} "
            f"({int(keep.sum())} runs): {'yes' if inside else 'no'}; " + ", ".join(parts)
            + f"; runs with every I at most {INTERIOR_I:g}: {close}.")


def headline(s, source: np.ndarray, waves: list, i_twin: np.ndarray, pass_twin: dict,
             claims: pd.DataFrame | None, interiors: list[str] = ()) -> list[str]:
    """The report's headline lines (the README quotes them): the region the last wave
    left, the verdict over the members (when any has run), the default twin's measures."""
    from pipeline.results.tables import consistent_count_line

    last = waves[-1]
    f0, lo, hi = last.fractions["union"]
    per_rho = ", ".join(f"{k.removeprefix('rho=')}: {v[0]:.2g}"
                        for k, v in last.fractions.items() if k != "union")
    kept = last.unit[last.result.kept]
    spans = imp.interval_span(kept) if len(kept) else np.full(len(s.inputs), np.nan)
    said = {r: [inp.name for inp, sp in zip(s.inputs, spans, strict=True)
                if imp.reads(sp) == r] for r in ("narrowed", "pinned")}
    stop = last.stop or "not stopped"
    n_waves = len(waves)
    lines = [f"With emulators (readings item 22): {int((source > 0).sum())} runs of its own "
             f"in {n_waves} wave{'s' * (n_waves != 1)} beside item 21's "
             f"{int((source == 0).sum())} ({stop}); "
             f"the region left is {f0:.2g} of the prior [{lo:.2g}, {hi:.2g}] at some rho "
             f"(rho {per_rho}); narrowed: {', '.join(said['narrowed']) or 'none'}; pinned: "
             f"{', '.join(said['pinned']) or 'none'}."]
    lines += list(interiors)
    count = consistent_count_line(claims, TITLE) if claims is not None else None
    if count:
        lines.append(count)
    worst = int(np.argmax(i_twin[0]))
    out = [f"{r:g}" for r in imp.RHOS if not pass_twin[r][0]]
    pair = ("ruled out at every rho" if len(out) == len(imp.RHOS) else
            f"ruled out at rho {', '.join(out)} only" if out else "passing at every rho")
    lines.append(f"The default twin: I_max {i_twin[0, worst]:.2f} on {s.ids[worst]} (the cut "
                 f"is {imp.CUT:g}); by the pair measure (cut {imp.JOINT_CUT:.2f}) {pair}.")
    return lines


def write(s, x: np.ndarray, rms: list[np.ndarray], source: np.ndarray, waves: list,
          twin: list[np.ndarray], out: Path, points: Path,
          claims: pd.DataFrame | None = None) -> str:
    """Write the report's markdown and csv at ``out`` (.md, .csv); return its summary.

    s: the match's Setup; x (p, d), rms [(p, n)], source (p,) the committed runs; waves
    the match's waves; twin [(1, n)] the default twin's per-seed RMS per observation;
    points item 21's points file (its waves); claims the default twin's statements with
    the verdict over this reading's members (None before any has run).
    """
    from pipeline.results.tables import consistent_lines

    names = [inp.name for inp in s.inputs]
    rows: list[dict] = []

    def row(section: str, quantity: str, value: float, observation: str = "",
            input_: str = "", rho: str = "", wave: int | str = "") -> None:
        rows.append({"section": section, "wave": wave, "observation": observation,
                     "input": input_, "rho": rho, "quantity": quantity,
                     "value": float(value)})

    seeds = imp.seed_model(rms, s.pairs)
    md = ["# The consistent twins by emulators: history matching, readings item 22", "",
          "docs/readings.md item 22 (item 21's observations, tolerances and inputs; its "
          "results stay in figures/consistent.md as item 21's reading). A point is ruled "
          f"out when it fails at every rho of {', '.join(f'{r:g}' for r in imp.RHOS)}: "
          f"failing means some observation's I > {imp.CUT:g} or some robot's M > "
          f"{imp.JOINT_CUT:.2f} (chi-squared {imp.JOINT_QUANTILE}, 2 dof). "
          f"Runs: {len(x)} ({int((source == 0).sum())} of item 21's points, "
          f"{int((source > 0).sum())} of this reading's waves); {rms[0].shape[1]} seeds "
          "each. No simulator run was made for this report.", ""]

    # the default twin, from its own seeds; the runs' own measures
    i_tw, m_tw, pass_tw = imp.run_implausibility(s.z, twin, s.var_obs, s.var_disc, s.pairs)
    i_run, _, pass_run = imp.run_implausibility(s.z, rms, s.var_obs, s.var_disc, s.pairs)
    uni = np.all(i_run <= imp.CUT, axis=1)
    confirmed = (source > 0) & np.any([pass_run[r] for r in imp.RHOS], axis=0)
    interiors = [interior(s, rms, (source == 0) & uni, i_run, "item 21's kept points"),
                 interior(s, rms, confirmed, i_run, "item 22's confirmed runs")]
    md += ["## Headline", "", *(f"- {line}" for line in headline(
        s, source, waves, i_tw, pass_tw, claims, interiors)), ""]
    worst = int(np.argmax(i_tw[0]))
    md += ["## The default twin", "",
           "Its KMOC runs (data/results/per_seed.csv, 5 seeds), item 21's I and the pair's M:",
           "", "| observation | z mm | twin mm | I |", "|---|---|---|---|"]
    for j, ob in enumerate(s.ids):
        md.append(f"| {ob} | {s.z[j]:.2f} | {twin[j].mean():.3f} | {i_tw[0, j]:.2f} |")
        row("default_twin", "I", i_tw[0, j], ob)
    row("default_twin", "I_max", i_tw[0, worst], s.ids[worst])
    md += ["", f"I_max {i_tw[0, worst]:.2f} on {s.ids[worst]}."]
    for rho in imp.RHOS:
        ms = ", ".join(f"{s.ids[a].split('_')[0]} M {m_tw[rho][0, p]:.1f}"
                       for p, (a, _) in enumerate(s.pairs))
        md.append(f"- rho {rho:g}: {ms}; "
                  f"{'passes' if pass_tw[rho][0] else 'ruled out'}")
        for p, (a, _) in enumerate(s.pairs):
            row("default_twin", "M", m_tw[rho][0, p], s.ids[a].split("_")[0], rho=f"{rho:g}")
    md.append("")

    # the simulator runs' own measures
    w21 = _item21_waves(points)
    first = np.zeros(len(x), bool)
    first[:len(w21)] = w21 == 1
    md += ["## The simulator runs judged with their own seeds", "",
           "| runs | item 21's cut (I <= 3) | " + " | ".join(f"both, rho {r:g}" for r in
                                                         imp.RHOS) + " | both, some rho |",
           "|---|---|" + "---|" * (len(imp.RHOS) + 1)]
    for label, sel in (("all", np.ones(len(x), bool)), ("item 21's wave 1 (prior)", first)):
        anyrho = np.any([pass_run[r][sel] for r in imp.RHOS], axis=0)
        md.append(f"| {label}: {int(sel.sum())} | {int(uni[sel].sum())} | "
                  + " | ".join(str(int(pass_run[r][sel].sum())) for r in imp.RHOS)
                  + f" | {int(anyrho.sum())} |")
        key = "all" if label == "all" else "item21_wave1"
        row("runs", f"{key}_pass_univariate", uni[sel].sum())
        for r in imp.RHOS:
            row("runs", f"{key}_pass_both", pass_run[r][sel].sum(), rho=f"{r:g}")
    md += ["", "Seeds: relative sd per observation "
           + ", ".join(f"{ob} {np.sqrt(c):.3f}" for ob, c in zip(s.ids, seeds.cv2, strict=True))
           + "; correlation over seeds of a robot's two paths "
           + ", ".join(f"{s.ids[a].split('_')[0]} {c:.2f}" for (a, _), c
                       in zip(s.pairs, seeds.corr, strict=True)) + ".", ""]

    for wave in waves:
        md += _wave_section(s, wave, names, row)

    # what moves the observations: the last wave's emulators over the prior
    last = waves[-1]
    md += ["## What moves the observations", "",
           f"Wave {last.number}'s emulators: length scales l (unit ranges; "
           f"{em.LENGTH_BOUNDS[1]:g} is inert) and Sobol indices over the prior of the "
           f"emulator's mean (first order S, total T; 2^{SOBOL_M} base rows). An input "
           f"matters when T >= {0.05:g}. Inputs where no observation's T reaches 0.01 "
           "are left out of the table (in the csv).", "",
           "| input | " + " | ".join(f"{ob} l / S / T" for ob in s.ids) + " |",
           "|---|" + "---|" * len(s.ids)]
    table = np.zeros((len(names), len(s.ids), 5))
    for j, (ob, e) in enumerate(zip(s.ids, last.emus, strict=True)):
        first_o, total = sobol.indices(e.mean_mm, len(names), SOBOL_M)
        first_log, total_log = sobol.indices(e.mean_log, len(names), SOBOL_M)
        table[:, j] = np.column_stack([e.length_scales, first_o, total, first_log,
                                       total_log])
        for i, n in enumerate(names):
            for q, v in zip(("length_scale", "sobol_first", "sobol_total", "sobol_first_log",
                             "sobol_total_log"), table[i, j], strict=True):
                row("sensitivity", q, v, ob, n, wave=last.number)
    order = np.argsort(-table[:, :, 2].max(axis=1), kind="stable")
    for i in order:
        if table[i, :, 2].max() < 0.01:
            continue
        md.append(f"| {names[i]} | " + " | ".join(
            f"{_f(table[i, j, 0])} / {table[i, j, 1]:.2f} / {table[i, j, 2]:.2f}"
            for j in range(len(s.ids))) + " |")
    md.append("")
    for j, ob in enumerate(s.ids):
        top = [names[i] for i in np.argsort(-table[:, j, 2]) if table[i, j, 2] >= 0.05]
        md.append(f"- {ob}: " + (", ".join(f"{n} (T {table[names.index(n), j, 2]:.2f})"
                                         for n in top) or "no input reaches T 0.05"))
    md += ["", "Second reading (added after the first report had been seen; deciding nothing): "
           "the same indices of the emulator's mean of log m, which weigh a relative change "
           "alike wherever the RMS is (the indices in mm weigh most the runs with a soft cable, "
           "whose RMS is the largest). Inputs with total index of log m "
           "at least 0.05:", ""]
    for j, ob in enumerate(s.ids):
        top = [i for i in np.argsort(-table[:, j, 4]) if table[i, j, 4] >= 0.05]
        md.append(f"- {ob}: " + (", ".join(f"{names[i]} (S {table[i, j, 3]:.2f}, T "
                                         f"{table[i, j, 4]:.2f})" for i in top)
                                 or "no input reaches T 0.05"))
    md.append("")
    if claims is not None:
        md += consistent_lines(claims, TITLE, "this reading (its members e01, ...)")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".md").write_text("\n".join(md))
    pd.DataFrame(rows).to_csv(out.with_suffix(".csv"), index=False, float_format="%.6g")
    frac = last.fractions["union"]
    return (f"wrote {out.with_suffix('.md')}: default twin I_max {i_tw[0, worst]:.2f} "
            f"({s.ids[worst]}); wave {last.number} region {frac[0]:.3g} of the prior "
            f"[{frac[1]:.3g}, {frac[2]:.3g}]")


def _wave_section(s, wave, names: list[str], row) -> list[str]:
    """The markdown of one wave: emulators' check, the region per rho, the inputs' spans."""
    res = wave.result
    md = [f"## Wave {wave.number}", "",
          f"Emulators fitted to {wave.n_fit} runs; leave-one-out standardised errors on "
          f"log m (accepted when at least {em.LOO_ACCEPT:g} lie inside +-2):", "",
          "| observation | inside +-2 | accepted | largest abs error | white noise |",
          "|---|---|---|---|---|"]
    for j, ob in enumerate(s.ids):
        frac = em.loo_fraction(wave.loo[j])
        md.append(f"| {ob} | {frac:.3f} | {'yes' if wave.accepted[j] else 'no'} | "
                  f"{np.max(np.abs(wave.loo[j])):.2f} | {wave.emus[j].white:.2g} |")
        row("emulator", "loo_inside_2", frac, ob, wave=wave.number)
        row("emulator", "accepted", wave.accepted[j], ob, wave=wave.number)
    n_kept = int(res.kept.sum())
    md += ["", f"Screened {len(wave.unit)} candidates (of {wave.drawn} prior points drawn); "
           f"kept {n_kept} (at some rho). The region's fraction of the prior, with the "
           "interval from the emulators' +-2 sd:", "",
           "| rho | fraction | interval | kept candidates |", "|---|---|---|---|"]
    for key, (f0, lo, hi) in wave.fractions.items():
        count = int(res.kept.sum() if key == "union" else res.passes[float(key[4:])].sum())
        md.append(f"| {key.replace('rho=', '') if key != 'union' else 'some rho (the rule)'}"
                  f" | {f0:.4g} | {lo:.4g}-{hi:.4g} | {count} |")
        for q, v in zip(("fraction", "fraction_low", "fraction_high"), (f0, lo, hi),
                        strict=True):
            row("region", q, v, rho=key, wave=wave.number)
    med = (np.median(res.var_ratio[res.kept], axis=0) if n_kept
           else np.full(len(s.ids), np.nan))
    md += ["", "Median over the kept of var_em / (s^2 + var_obs + var_disc): "
           + ", ".join(f"{ob} {_f(v)}" for ob, v in zip(s.ids, med, strict=True)) + ".",
           f"Stop: {wave.stop or 'go on (the design below is the next runs)'}. "
           f"Design: {len(wave.design)} kept candidates by maximin over subsets "
           "(`python -m pipeline.results.consistent_emulated design`).", "",
           "The kept candidates' central 95 % interval per input, as a share of its range "
           f"(narrowed under {imp.NARROW:g}, pinned under {imp.PIN:g}):", "",
           "| input | " + " | ".join(f"rho {r:g}" for r in imp.RHOS) + " | some rho | reads |",
           "|---|" + "---|" * (len(imp.RHOS) + 2)]
    spans = {r: imp.interval_span(wave.unit[res.passes[r]]) for r in imp.RHOS}
    spans["union"] = imp.interval_span(wave.unit[res.kept])
    for i, n in enumerate(names):
        md.append(f"| {n} | " + " | ".join(_f(spans[r][i], ".2f") for r in imp.RHOS)
                  + f" | {_f(spans['union'][i], '.2f')} | {imp.reads(spans['union'][i])} |")
        for r, sp in spans.items():
            row("span", "interval_95_share", sp[i], input_=n,
                rho=r if r == "union" else f"{r:g}", wave=wave.number)
    return md + [""]
