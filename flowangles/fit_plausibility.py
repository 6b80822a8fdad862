"""Is a converged calibration a result? The checks between "the iterations stopped" and
"success".

A Gauss-Newton run can converge on a model that cannot explain the data: a term left out
(gyro biases, a delay), a channel in the wrong unit, an instrument the model does not know.
Its symptoms are in the fit itself, and none of them may pass with a small std:

- a parameter held at a bound (the optimum lies outside the range the model allows);
- Theil's inequality coefficient ``U = rms(z - y) / (rms(z) + rms(y))`` of a channel near 1
  (the model output explains the channel no better than a constant);
- residuals far above the channel's own noise floor (white-noise level of the residual from
  its second differences, :func:`flowangles.imu_noise.floor_sigma`).

The thresholds were set on the ATTAS recordings of FVSysID test cases 33 and 22 (real
turbulence and model error: largest U 0.14, largest residual RMS / floor 25, on h, whose floor
is its quantization) and on the simulated campaigns (U below 0.02, ratios 1-2.5); the model
without gyro biases on the same recordings reaches U 0.32 and a ratio of 190 (theta) with
f_alpha at its bound. Proven on other data in ``tests/test_fit_plausibility.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.imu_noise import floor_sigma

__all__ = ["FLOOR_RATIO_LIMIT", "THEIL_LIMIT", "FitProblem", "fit_problems"]

THEIL_LIMIT = 0.5
"""Theil's U above which a channel is not explained by the model [-]."""
FLOOR_RATIO_LIMIT = 60.0
"""Residual RMS over the residual's white-noise floor above which a channel holds far more
than noise [-]."""

_HINT = ("a term the data need is left out of the model (run `flowangles diagnose` to find "
         "it) or a channel's unit or mapping is wrong")


@dataclass(frozen=True)
class FitProblem:
    """One reason a converged fit is not a success.

    Attributes
    ----------
    kind : {"at_bound", "theil", "residual_floor"}
    name : str
        The parameter or the output channel.
    value : float
        The parameter's value, Theil's U, or the ratio of residual RMS to its floor.
    message : str
        One sentence for the console and ``estimates.json``.
    """

    kind: str
    name: str
    value: float
    message: str

    def to_dict(self) -> dict:
        return {"kind": self.kind, "name": self.name, "value": float(self.value),
                "message": self.message}


def fit_problems(result) -> tuple[FitProblem, ...]:
    """The plausibility problems of a calibration (:class:`~flowangles.calibration.
    CalibrationResult`): parameters at a bound, channels with Theil's U above
    :data:`THEIL_LIMIT`, residuals above :data:`FLOOR_RATIO_LIMIT` times their noise floor.
    Empty when the fit is plausible."""
    est = result.estimation
    out = []
    for i, name in enumerate(est.names):
        if est.at_bound[i] and name in result.estimated:
            out.append(FitProblem(
                "at_bound", name, float(est.params[i]),
                f"{name} = {est.params[i]:.6g} is held at a bound of its range: the data "
                f"want it beyond; likely {_HINT}"))
    for j, c in enumerate(result.outputs):
        u = float(est.theil[j])
        if np.isfinite(u) and u > THEIL_LIMIT:
            out.append(FitProblem(
                "theil", c, u, f"channel {c}: Theil's U = {u:.2f} (above {THEIL_LIMIT:g}): "
                f"the model does not explain it; likely {_HINT}"))
        floors = [floor_sigma(est.residuals[a:b, j]) for a, b in result.segments]
        floor = float(np.sqrt(np.mean(np.square(floors))))
        ratio = float(est.rms[j]) / floor if floor > 0 else np.nan   # 0: an exact fit
        if np.isfinite(ratio) and ratio > FLOOR_RATIO_LIMIT:
            out.append(FitProblem(
                "residual_floor", c, ratio,
                f"channel {c}: residual RMS {est.rms[j]:.3g} is {ratio:.0f} times its noise "
                f"floor (limit {FLOOR_RATIO_LIMIT:g}): the residuals are not noise; likely "
                f"{_HINT}"))
    return tuple(out)
