"""History matching with emulators (docs/readings.md item 22) from the committed runs.

``python -m pipeline.results.consistent_emulated report`` fits one emulator per
observation to the simulator runs of ``data/results/consistent_points.jsonl`` (item 21's
500 points and, once they exist, this reading's own waves' runs in
``data/results/consistent_emulated_points.jsonl``, same format), reports their
leave-one-out check, length scales and Sobol indices, the default twin's implausibility
(its KMOC runs in ``data/results/per_seed.csv``) and the region each wave leaves at rho =
0, 0.5, 0.9, and writes ``figures/consistent_emulated.md`` and ``.csv``.
``... design`` prints the next wave's design points as JSON lines (``wave``, ``index``,
``values`` by input name), ``... members`` the members (``member``, ``values``) once
this reading's runs exist. Reads files only: nothing of ``pipeline.stages``. The
pipeline runs the waves and members (``make consistent-emulated``) through
:mod:`pipeline.results.consistent_emulated_run`, which calls :func:`match` and
:func:`members` with the config's sizes.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from threadpoolctl import threadpool_limits

from madqn import history_match as hm
from pipeline.results import emulator as em
from pipeline.results import implausibility as imp
from pipeline.results.consistent_emulated_report import write

ROOT = Path(__file__).resolve().parents[2]
INPUTS = ROOT / "conf/consistent/default.yaml"
OBSERVATIONS = ROOT / "data/paper/observations.yaml"
POINTS = ROOT / "data/results/consistent_points.jsonl"
OWN_POINTS = ROOT / "data/results/consistent_emulated_points.jsonl"
PER_SEED = ROOT / "data/results/per_seed.csv"
OUT = ROOT / "figures/consistent_emulated"
MAX_WAVES = 5
N_DESIGN = 100
N_MEMBERS = 8
MATTERS = 0.05  # a total Sobol index at least this: the input moves the observation


@dataclass
class Setup:
    """The inputs, the observations (ids, z (k,), var_obs, var_disc (k,) in mm, mm^2, each
    one's stage and condition) and each robot's pair of observation indices."""

    inputs: list[hm.Input]
    ids: list[str]
    z: np.ndarray
    var_obs: np.ndarray
    var_disc: np.ndarray
    where: list[tuple[str, str]]
    pairs: list[tuple[int, int]]


def setup(inputs: list[hm.Input] | None = None, obs: list[dict] | None = None) -> Setup:
    """The inputs' ranges and the observations (item 21's files, unchanged, when None; the
    pipeline passes its config's)."""
    if inputs is None:
        spec = yaml.safe_load(INPUTS.read_text())["inputs"]
        inputs = [hm.Input(n, float(s["low"]), float(s["high"]), bool(s.get("log", False)),
                           str(s.get("unit", "-"))) for n, s in spec.items()]
    if obs is None:
        obs = yaml.safe_load(OBSERVATIONS.read_text())["observations"]
    z = np.array([float(o["z_mm"]) for o in obs])
    where = [(o["stage"], o["condition"].split()[0]) for o in obs]
    stages = list(dict.fromkeys(s for s, _ in where))
    pairs = [tuple(j for j, (s, _) in enumerate(where) if s == st) for st in stages]
    if any(len(p) != 2 for p in pairs):
        raise ValueError(f"each robot needs two paths, got {pairs}")
    return Setup(inputs, [o["id"] for o in obs], z,
                 (np.array([float(o["sd_obs_frac"]) for o in obs]) * z) ** 2,
                 (np.array([float(o["sd_disc_frac"]) for o in obs]) * z) ** 2,
                 where, [tuple(p) for p in pairs])


def load_runs(s: Setup, paths: tuple[Path, ...] = (POINTS, OWN_POINTS)
              ) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Every committed run: unit inputs (p, d), per-seed RMS per observation [(p, n)], and
    each run's source ((p,): 0 item 21's points, w this reading's wave w)."""
    rows = []
    for k, path in enumerate(paths):
        if path.exists():
            for line in path.read_text().splitlines():
                if line.strip():
                    r = json.loads(line)
                    rows.append((r, 0 if k == 0 else int(r["wave"])))
    x = np.column_stack([inp.unscale(np.array([r["values"][inp.name] for r, _ in rows]))
                         for inp in s.inputs])
    rms = [np.array([r["rms_mm"][i] for r, _ in rows], dtype=float) for i in s.ids]
    return x, rms, np.array([w for _, w in rows])


def default_twin(s: Setup) -> list[np.ndarray]:
    """The default twin's per-seed KMOC RMS [(1, n)] per observation (per_seed.csv)."""
    d = pd.read_csv(PER_SEED)
    d = d[(d["kind"] == "row") & (d["metric"] == "rms")]
    out = []
    for stage, cond in s.where:
        v = d[(d["experiment"] == stage) & (d["condition"] == cond)].sort_values("seed")
        if v.empty or v["config_hash"].nunique() != 1:
            raise ValueError(f"per_seed.csv: need one run of {stage} {cond}")
        out.append(v["value"].to_numpy(float)[None])
    return out


@dataclass
class Wave:
    """One wave of item 22: its emulators, the runs they were fitted to, LOO errors per
    observation, the candidates (unit (q, d)) and their screening, the drawn count, the
    fraction of the previous region kept, the region's fraction of the prior (point, low,
    high) per rho and for the union, the design (indices into the candidates), the stop."""

    number: int
    emus: list[em.Emulator]
    n_fit: int
    loo: list[np.ndarray]
    accepted: np.ndarray
    unit: np.ndarray
    result: imp.Screen
    drawn: int
    fractions: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    design: np.ndarray = field(default_factory=lambda: np.array([], int))
    stop: str = ""


def predict(emus: list[em.Emulator], unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The emulators' mean and variance (q, k) in mm and mm^2."""
    pred = [e.predict_mm(unit) for e in emus]
    return np.column_stack([p[0] for p in pred]), np.column_stack([p[1] for p in pred])


def _region(s: Setup, seeds: imp.SeedModel, before: list[Wave]):
    """The region ``before``'s waves left, as a mask function of unit points (q, d)."""
    def in_region(u: np.ndarray) -> np.ndarray:
        ok = np.ones(len(u), bool)
        for old in before:
            mean, var = predict(old.emus, u[ok])
            sub = imp.screen(s.z, mean, var, seeds, s.var_obs, s.var_disc, s.pairs,
                             old.accepted)
            ok[np.flatnonzero(ok)[~sub.kept]] = False
        return ok
    return in_region


def match(s: Setup, x: np.ndarray, rms: list[np.ndarray], source: np.ndarray,
          until: int | None = None, n_design: int = N_DESIGN, max_waves: int = MAX_WAVES,
          shrink_stop: float = imp.SHRINK_STOP) -> list[Wave]:
    """Item 22's waves as far as the runs reach (wave w needs the runs of the waves before
    it), or through wave ``until``; ``n_design`` runs a wave, at most ``max_waves`` waves
    (the rule's 100 and 5; the pipeline's test sizes set fewer)."""
    seeds = imp.seed_model(rms, s.pairs)
    waves: list[Wave] = []
    last = max_waves if until is None else min(until, max_waves)
    for w in range(1, last + 1):
        if w > 1 and (waves[-1].stop or not np.any(source == w - 1)):
            break

        in_region = _region(s, seeds, list(waves))
        avail = source < w  # item 21's runs and this reading's waves before w
        use = avail & in_region(x) if waves else avail
        if use.sum() < N_DESIGN:
            use = avail
        emus = [em.fit(x[use], r[use]) for r in rms]
        loo = [e.loo() for e in emus]
        accepted = np.array([em.loo_fraction(e) >= em.LOO_ACCEPT for e in loo])
        unit, drawn = imp.candidates(x.shape[1], w, in_region if waves else None)
        mean, var = predict(emus, unit)
        res = imp.screen(s.z, mean, var, seeds, s.var_obs, s.var_disc, s.pairs, accepted)
        wave = Wave(w, emus, int(use.sum()), loo, accepted, unit, res, drawn)
        scale = len(unit) / drawn  # the previous region's share of the prior
        for rho in imp.RHOS:
            wave.fractions[f"rho={rho:g}"] = tuple(
                scale * float(m[rho].mean()) for m in (res.passes, res.passes_lo,
                                                       res.passes_hi))
        wave.fractions["union"] = tuple(scale * float(m.mean()) for m in
                                        (res.kept, res.kept_lo, res.kept_hi))
        wave.design = imp.spread_design(unit, res.kept, n_design, w)
        wave.stop = imp.stop_reason(w, float(res.kept.mean()), res.var_ratio[res.kept],
                                    max_waves, shrink_stop)
        waves.append(wave)
    return waves


def design_lines(s: Setup, wave: Wave) -> list[str]:
    """The wave's design as JSON lines: wave, index, values (by input name)."""
    values = hm.to_values(s.inputs, wave.unit[wave.design])
    return [json.dumps({"wave": wave.number, "index": i,
                        "values": {inp.name: float(v[j]) for j, inp in enumerate(s.inputs)}})
            for i, v in enumerate(values)]


def members(s: Setup, x: np.ndarray, rms: list[np.ndarray], source: np.ndarray,
            waves: list[Wave], n_members: int = N_MEMBERS) -> np.ndarray:
    """Indices (into the runs) of item 22's members: of this reading's own runs inside the
    region the waves left that pass both measures with their own seeds at some rho, at
    least ``n_members`` by item 21's maximin (all when fewer; none before any such run)."""
    own = np.flatnonzero(source > 0)
    if not len(own) or not waves:
        return own[:0]
    seeds = imp.seed_model(rms, s.pairs)
    inside = _region(s, seeds, waves)(x[own])
    _, _, passes = imp.run_implausibility(s.z, [r[own] for r in rms], s.var_obs,
                                          s.var_disc, s.pairs)
    ok = inside & np.any([passes[r] for r in imp.RHOS], axis=0)
    confirmed = own[ok]
    return confirmed[hm.maximin(x[confirmed], n_members)] if len(confirmed) else confirmed


def main(argv: list[str] | None = None) -> str:
    """``report`` (default) or ``design``; see the module docstring."""
    ap = argparse.ArgumentParser(prog="python -m pipeline.results.consistent_emulated")
    ap.add_argument("command", nargs="?", default="report",
                    choices=("report", "design", "members"))
    ap.add_argument("--out", default=str(OUT), help="report: the outputs' path stem")
    args = ap.parse_args(argv)
    t0 = time.time()
    with threadpool_limits(1):  # one core, and the same reductions on every host
        s = setup()
        x, rms, source = load_runs(s)
        waves = match(s, x, rms, source)
        if args.command == "design":
            last = waves[-1]
            # a stopped wave's design runs too: its runs confirm the members
            done = np.any(source == last.number)
            return "" if done else "\n".join(design_lines(s, last))
        if args.command == "members":
            chosen = members(s, x, rms, source, waves)
            values = hm.to_values(s.inputs, x[chosen]) if len(chosen) else []
            return "\n".join(json.dumps({"member": f"e{k + 1:02d}", "values": {
                inp.name: float(v[j]) for j, inp in enumerate(s.inputs)}})
                for k, v in enumerate(values))
        summary = write(s, x, rms, source, waves, default_twin(s), Path(args.out), POINTS)
    return f"{summary} ({time.time() - t0:.0f} s)"


if __name__ == "__main__":
    out = main(sys.argv[1:])
    if out:
        print(out)
