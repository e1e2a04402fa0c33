"""Calibrate the hardware twin to a robot: a designed excitation through ``Plant`` and a fit.

    log = run_excitation(lambda g: make_plant("remote", port=port, payload_g=g))
    cal = calibrate(log)
    twin = make_plant("twin", **cal.params)

See docs/calibration.md for the experiment, what it identifies and what it cannot.
"""

from madqn.calibration.excitation import LOG_COLUMNS, Excitation, run_excitation, set_payload
from madqn.calibration.fit import REQUIRED, Calibration, calibrate
from madqn.calibration.separable import FitError

__all__ = ["LOG_COLUMNS", "REQUIRED", "Calibration", "Excitation", "FitError", "calibrate",
           "run_excitation", "set_payload"]
