"""The whole fit: separable estimates first, then the statics, then the held-back check.

:func:`calibrate` turns an identification log (:func:`run_excitation`) into a
:class:`Calibration` whose ``params`` are ``make_plant("twin", **params)`` keywords.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from madqn.calibration import separable as sep
from madqn.calibration.excitation import LOG_COLUMNS
from madqn.calibration.separable import CUT_SHORT, FitError
from madqn.calibration.statics import FITTED, fit_statics, hold_means, payload_sag_mm
from madqn.plant import make_plant

REQUIRED = ("rod_d_mm", "backlash_mm", "noise_mm", "delay_steps")
MAX_ROD_REL_SD = 0.04  # refuse a stiffness pinned worse than this (relative, 1 sigma)
# a sag between payloads under this many times the tracker noise (one sample's spread)
# cannot be told from it: the rod's stiffness is then not measured, whatever the fit says
MIN_SAG_NOISE = 2.0
# optional statics parameters count as identified below these 1-sigma uncertainties
IDENTIFIED_SD = {"k_cable_N_per_mm": 0.25}
RELATIVE = ("k_cable_N_per_mm",)
# pretension and capstan friction trade off in the tip response (more pretension with more
# friction gives nearly the same statics): fitted and applied as effective values only
TRADED_OFF = ("pretension_N", "capstan_mu")
TRADED_OFF_WHY = ("an effective value: pretension and capstan friction trade off in the tip "
                  "response; the local 1-sigma understates the spread along that valley")
SETTLE_EXTRA = 2  # samples dropped per hold beyond the delay (capstan factor settling)


@dataclass
class Calibration:
    """Fitted twin parameters and how well the log pins them.

    params: twin keyword -> value, the twin's keywords to apply. sd: 1-sigma uncertainty per
    entry of ``params`` (0 for the exact integer ``delay_steps``). not_identified: name ->
    why it is left at the twin's default. effective: name -> why its value in ``params``
    reproduces the tip response but is no measurement. offset_mm (3,): the tracker's
    registration offset this session (its rms is ``bias_mm``). heldback: the held-back
    steps (segment, step, measured and fitted tip, mm). heldback_rms_mm: per-axis rms of
    measured - fitted there. diagnostics: counts, chi-square, delay lag energies, correlations.
    """

    params: dict[str, float | int]
    sd: dict[str, float]
    not_identified: dict[str, str]
    effective: dict[str, str]
    offset_mm: np.ndarray
    heldback: pd.DataFrame
    heldback_rms_mm: float
    diagnostics: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON/YAML-able: ``params``, ``uncertainty``, ``not_identified``, ``effective``,
        ``heldback_rms_mm``,
        ``offset_mm`` and ``diagnostics``."""
        return {"params": {k: (int(v) if k == "delay_steps" else float(v))
                           for k, v in self.params.items()},
                "uncertainty": {k: float(v) for k, v in self.sd.items()},
                "not_identified": dict(self.not_identified),
                "effective": dict(self.effective),
                "heldback_rms_mm": float(self.heldback_rms_mm),
                "offset_mm": [float(v) for v in self.offset_mm],
                "diagnostics": self.diagnostics}


def check_log(log: pd.DataFrame) -> pd.DataFrame:
    """The log's :data:`LOG_COLUMNS`, or :class:`FitError` naming what is missing or empty."""
    missing = [c for c in LOG_COLUMNS if c not in log.columns]
    if missing:
        raise FitError(f"calibration log lacks columns {', '.join(missing)}",
                       "this is not an identification log: record one with stage=calibrate "
                       "(madqn.calibration.run_excitation)")
    if not len(log):
        raise FitError("calibration log is empty", "the run recorded no step: " + CUT_SHORT)
    out = log[list(LOG_COLUMNS)].copy()
    out["hold"] = out["hold"].astype(int)
    out["phase"] = out["phase"].astype(str)
    return out


def calibrate(log: pd.DataFrame, base: dict | None = None) -> Calibration:
    """Fit the twin to an identification log (one row per step, :data:`LOG_COLUMNS`).

    ``base``: twin keywords of the robot that are not fitted (geometry). Raises
    :class:`FitError` naming the parameter and the likely cause when the log cannot
    identify one of :data:`REQUIRED`.
    """
    segs = sep.segments(check_log(log))
    delay, energy = sep.delay(segs)
    d = int(delay.value)
    settle = d + SETTLE_EXTRA
    noise = sep.noise(segs, settle)
    backlash = sep.backlash(segs, d)
    drop = sep.dropout(segs)
    holds = hold_means(segs, d, backlash.value, settle)
    st = fit_statics(holds, noise.value, base)  # refuses too few payloads first
    sag_mm = payload_sag_mm(holds)
    if not sag_mm >= MIN_SAG_NOISE * noise.value:
        raise FitError(f"rod_d_mm: the tip moves {sag_mm:.3g} mm between the lightest and "
                       f"heaviest payload at the same pulls, under {MIN_SAG_NOISE:g}x the "
                       f"tracker noise ({noise.value:.3g} mm)", rod_advice(sag_mm, noise.value))
    rod_rel = st.sd["rod_d_mm"] / st.values["rod_d_mm"]
    if not rod_rel <= MAX_ROD_REL_SD:
        raise FitError(f"rod_d_mm: the holds pin it to +-{100 * rod_rel:.1f} % only "
                       f"({100 * MAX_ROD_REL_SD:g} % needed)", rod_advice(sag_mm, noise.value))
    params: dict[str, float | int] = {"delay_steps": d, "backlash_mm": backlash.value,
                                      "noise_mm": noise.value, "rod_d_mm": st.values["rod_d_mm"],
                                      "dropout_p": drop.value}
    sd = {"delay_steps": 0.0, "backlash_mm": backlash.sd, "noise_mm": noise.sd,
          "rod_d_mm": st.sd["rod_d_mm"], "dropout_p": drop.sd}
    not_identified: dict[str, str] = {}
    for k, limit in IDENTIFIED_SD.items():
        spread = st.sd[k] / st.values[k] if k in RELATIVE else st.sd[k]
        if spread <= limit:
            params[k], sd[k] = st.values[k], st.sd[k]
        else:
            not_identified[k] = (f"fitted {st.values[k]:.3g} +- {st.sd[k]:.2g}; the log does "
                                 "not pin it; the twin's default is kept")
    # applied, so the twin reproduces the tip response, but not claimed as measurements
    effective = {k: TRADED_OFF_WHY for k in TRADED_OFF}
    for k in TRADED_OFF:
        params[k], sd[k] = st.values[k], st.sd[k]
    # one registration per session: the spread of a single draw of three components
    params["bias_mm"] = float(np.sqrt(np.mean(st.offset_mm**2)))
    sd["bias_mm"] = float(params["bias_mm"] / np.sqrt(6) + np.mean(st.offset_sd_mm))
    held, rms = heldback(segs, replay(segs, {**(base or {}), **params}, st.offset_mm))
    diag = {"delay_lag_energy_mm2": [float(e) for e in energy], "delay": delay.note,
            "noise": noise.note, "backlash": backlash.note, "dropout": drop.note,
            "holds": int(len(holds.n)), "statics_chi2_red": st.chi2_red,
            "statics_correlation": {"names": list(FITTED),
                                    "matrix": np.round(st.correlation, 3).tolist()},
            "statics_fit": {k: [st.values[k], st.sd[k]] for k in FITTED},
            "offset_sd_mm": [float(v) for v in st.offset_sd_mm]}
    return Calibration(params, sd, not_identified, effective, st.offset_mm, held, rms, diag)


def rod_advice(sag_mm: float, noise_mm: float) -> str:
    """Why the holds cannot pin the rod's diameter: a tip that barely sags under the
    payload change (``sag_mm``, :func:`payload_sag_mm`), or holds too few or too noisy for
    the sag there is."""
    if not sag_mm >= MIN_SAG_NOISE * noise_mm:
        return ("a tip that does not sag under a payload cannot pin the rod's stiffness: check "
                "that the robot carries the payloads it is asked for (its Robot.configure, or "
                "the weight hung by hand), hang heavier ones (payload.payloads_g) and have "
                "gravity across the segment (scene.gravity)")
    return (f"the payload bends the tip {sag_mm:.3g} mm (noise {noise_mm:.3g} mm) but the "
            "holds are too few or too noisy for it: hold longer or at more bends")


def replay(segs: list[pd.DataFrame], params: dict, offset_mm: np.ndarray) -> list[np.ndarray]:
    """Noise-free tips (n, 3) mm of the twin with ``params`` (plus the offset) driven by each
    segment's commands from a reset, one array per segment."""
    quiet = {**params, "noise_mm": 0.0, "bias_mm": 0.0, "dropout_p": 0.0}
    out = []
    for seg in segs:
        plant = make_plant("twin", payload_g=float(seg["payload_g"].iloc[0]), **quiet)
        plant.reset(seed=0)
        out.append(np.array([plant.step(q - plant.q_mm).true_tip_mm
                             for q in seg[sep.Q].to_numpy()]) + offset_mm)
    return out


def heldback(segs: list[pd.DataFrame], fitted: list[np.ndarray]) -> tuple[pd.DataFrame, float]:
    """The held-back ``check`` steps (measured and fitted tips) and the per-axis rms of
    measured - fitted there (mm)."""
    frames = []
    for seg, tips in zip(segs, fitted, strict=True):
        check = (seg["phase"].to_numpy() == "check") & ~sep.held_samples(seg)
        if not check.any():
            continue
        frame = seg.loc[check, ["segment", "payload_g", "step"]].copy()
        for i, c in enumerate("xyz"):
            frame[f"measured_{c}_mm"] = seg[sep.TIP[i]].to_numpy()[check]
            frame[f"fitted_{c}_mm"] = tips[check, i]
        frames.append(frame)
    if not frames:
        raise FitError("calibration log has no held-back steps (phase 'check')", CUT_SHORT)
    out = pd.concat(frames, ignore_index=True)
    err = np.concatenate([out[f"measured_{c}_mm"] - out[f"fitted_{c}_mm"] for c in "xyz"])
    return out, float(np.sqrt(np.mean(err**2)))
