"""Calibrate the twin to the configured robot (docs/calibration.md).

Runs the identification experiment (:mod:`madqn.calibration`) on ``plant`` (twin, remote,
...) at the payloads ``payload.payloads_g``, logs it to ``run.mcap`` like every stage (or,
with ``source=recorded``, reads ``<source.dir>/calibrate/run.mcap``), fits, and writes
``calibration.yaml`` (twin keywords -> values, uncertainties alongside), ``report.md`` and
``heldback.png``. The last line on stdout is ``calibration: PATH``;
``robot.calibration=PATH`` then runs any stage on the twin with those values.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import numpy as np
import yaml
from omegaconf import DictConfig, OmegaConf

from madqn.calibration import Calibration, Excitation, FitError, calibrate, run_excitation
from pipeline.engine.context import StageContext
from pipeline.engine.plants import EFFECT_KEYS, make_plants

CONFIG = ("seed", "robot", "plant", "effects", "scene.gravity", "payload.payloads_g", "source")


def upstream(cfg) -> list[str]:
    return []


def recorded_log(cfg: DictConfig) -> Path:
    """``<source.dir>/calibrate/run.mcap``: in a subdirectory, so the figures' recorded set
    (``<source.dir>/*.mcap``, data stages only) does not pick it up."""
    return Path(cfg.source.dir) / "calibrate" / "run.mcap"


def key_extra(cfg) -> dict:
    """A recording keys by its bytes (no robot is asked); a robot is measured afresh on
    every run."""
    if cfg.source.kind == "recorded":
        f = recorded_log(cfg)
        return {"recording": hashlib.sha256(f.read_bytes()).hexdigest()[:16] if f.exists()
                else "missing", "served_robot": None}
    if cfg.plant.kind == "remote":
        return {"session": time.time_ns()}
    return {}


def base_params(cfg: DictConfig) -> dict:
    """The robot's twin keywords that the fit keeps (geometry, gravity)."""
    from madqn.calibration.statics import FITTED

    base = {k: v for k, v in OmegaConf.to_container(cfg.robot.params).items()
            if k not in FITTED and k not in EFFECT_KEYS}
    if cfg.scene.gravity is not None:
        base["gravity"] = tuple(cfg.scene.gravity)
    return base


def compute(ctx: StageContext) -> dict:
    cfg = ctx.cfg
    design = Excitation(payloads_g=tuple(float(g) for g in cfg.payload.payloads_g),
                        seed=int(cfg.seed))
    if cfg.source.kind == "recorded":
        from madqn.record import read_steps

        log = read_steps(recorded_log(cfg))
    else:
        ctx.meta["robot_time_s"] = design.robot_time_s()
        rec = ctx.recorder(condition="calibration")
        seed = int(cfg.seed)

        def on_step(row: dict, obs) -> None:
            rec.on_step({**row, "seed": seed, "episode": row["segment"]}, obs)

        log = run_excitation(lambda g: make_plants(cfg, 1, payload_g=g)[0], design, on_step)
    t0 = time.time()
    try:
        cal = calibrate(log, base_params(cfg))
    except FitError as exc:
        if cfg.source.kind != "recorded":  # the cache keeps the failed run's log there
            kept = Path(cfg.cache.dir) / ctx.name / f"{ctx.key}.failed.mcap"
            exc.advice += (f"; the run's log is {kept}: copy it to DIR/calibrate/run.mcap "
                           "and refit with source=recorded source.dir=DIR (docs/calibration.md)")
        raise
    fit_s = time.time() - t0
    out = cal.to_dict()
    diagnostics = out.pop("diagnostics")
    out.update(robot=str(cfg.robot.name), plant=str(cfg.plant.kind))
    (ctx.workdir / "calibration.yaml").write_text(yaml.safe_dump(out, sort_keys=False))
    heldback_figure(cal, ctx.workdir / "heldback.png")
    (ctx.workdir / "report.md").write_text(report(cal, diagnostics, fit_s))
    return {}


def report(cal: Calibration, diagnostics: dict, fit_s: float) -> str:
    """Markdown: the parameter table, the held-back residual and the fit's diagnostics."""
    lines = ["# Twin calibration", "", "| parameter | value | 1-sigma |", "|---|---|---|"]
    for k, v in cal.params.items():
        note = " (effective)" if k in cal.effective else ""
        lines.append(f"| {k} | {v:.4g}{note} | {cal.sd[k]:.2g} |")
    for k, why in cal.not_identified.items():
        lines.append(f"| {k} | not identified | {why} |")
    lines += [f"\n(effective): {why}." for why in sorted(set(cal.effective.values()))]
    lines += ["", f"Held-back residual (rms per axis, measured - fitted): "
              f"{cal.heldback_rms_mm:.3f} mm (the tracker noise alone gives "
              f"{cal.params['noise_mm']:.3f} mm).",
              f"Registration offset this session: {np.round(cal.offset_mm, 3).tolist()} mm.",
              f"Fit time: {fit_s:.1f} s.", "", "## Diagnostics", "", "```",
              yaml.safe_dump(diagnostics, sort_keys=False).rstrip(), "```", ""]
    return "\n".join(lines)


def heldback_figure(cal: Calibration, path: Path) -> Path:
    """Measured vs fitted tip x and y (mm) over the held-back steps, segment after segment."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h = cal.heldback
    fig = Figure(figsize=(7.16, 3.6), dpi=150)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    k = np.arange(len(h))
    for ax, c in zip(axes, "xy", strict=True):
        ax.plot(k, h[f"measured_{c}_mm"], ".", ms=2, color="0.4", label="measured")
        ax.plot(k, h[f"fitted_{c}_mm"], "-", lw=1, color="tab:blue", label="fitted twin")
        ax.set_ylabel(f"tip {c} (mm)")
        ax.grid(alpha=0.3)
    for g, first in h.groupby("payload_g").head(1)[["payload_g"]].itertuples():
        axes[0].annotate(f"{first:g} g", (g, axes[0].get_ylim()[1]), fontsize=7, va="top")
    axes[0].legend(loc="lower right", fontsize=7)
    axes[1].set_xlabel("held-back step")
    axes[0].set_title(f"held-back steps: rms {cal.heldback_rms_mm:.3f} mm per axis", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    return path


def publish(entry, cfg) -> list[Path]:
    """Print where the calibration is (the last line of stdout)."""
    print(f"calibration: {(entry.path / 'calibration.yaml').resolve()}", flush=True)
    return []
