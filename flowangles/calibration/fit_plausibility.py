"""Is a converged calibration a result? The checks between "the iterations stopped" and
"success".

A Gauss-Newton run can converge on a model that cannot explain the data: a term left out
(gyro biases, a delay), a channel in the wrong unit, an instrument the model does not know.
Its symptoms are in the fit itself, and none of them may pass with a small std:

- a parameter held at a bound (the optimum lies outside the range the model allows);
- Theil's inequality coefficient ``U = rms(z - y) / (rms(z) + rms(y))`` of a channel near 1
  (the model output explains the channel no better than a constant);
- residuals far above the channel's own noise floor (white-noise level of the residual from
  its second differences, :func:`flowangles.estimation.imu_noise.floor_sigma`);
- an estimate no instrument takes (:data:`PHYSICAL_RANGES`: K beyond 0.02-0.2 /deg, delays
  beyond 0.3 s, ...): a swapped, flat or mis-scaled channel.

The thresholds were set on the ATTAS recordings of FVSysID test cases 33 and 22 (real
turbulence and model error: largest U 0.14, largest residual RMS / floor 25, on h, whose floor
is its quantization) and on the simulated campaigns (U below 0.02, ratios 1-2.5); the model
without gyro biases on the same recordings reaches U 0.32 and a ratio of 190 (theta) with
f_alpha at its bound. Proven on other data in ``tests/test_fit_plausibility.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.estimation.imu_noise import floor_sigma

__all__ = ["FLOOR_RATIO_LIMIT", "PHYSICAL_RANGES", "THEIL_LIMIT", "UNDETERMINED_STD", "FitProblem",
           "fit_problems", "fit_warnings"]

THEIL_LIMIT = 0.5
"""Theil's U above which a channel is not explained by the model [-]."""
FLOOR_RATIO_LIMIT = 60.0
"""Residual RMS over the residual's white-noise floor above which a channel holds far more
than noise [-]."""

UNDETERMINED_STD = 3.0
"""A parameter beyond its physical range by less than this many of its std is undetermined
(a warning), by more an implausible result (a failure)."""

PHYSICAL_RANGES = {
    "K_": (0.02, 0.2),          # [1/deg] five-hole probes: 0.05-0.1 (the paper's 0.079)
    "f_": (0.7, 1.3),           # [-] vane scale factors
    "tau_": (-0.3, 0.3),        # [s] recording delays
    "bias_pd": (-2000.0, 2000.0),    # [Pa] zero shifts of difference pressures
    "bias_a": (-0.2, 0.2),      # [m/s^2] accelerometer biases (and [rad] vane biases: 11 deg)
    "bias_p": (-0.02, 0.02), "bias_q": (-0.02, 0.02), "bias_r": (-0.02, 0.02),  # [rad/s]
    "scale_": (-0.05, 0.05),    # [-] IMU scale factors
}
"""Values no instrument of a flight-test aircraft takes: a result beyond is a symptom (a
channel swapped, flat or in the wrong unit), never a calibration. Longest prefix wins."""

_HINT = ("a term the data need is left out of the model (run `flowangles diagnose` to find "
         "it) or a channel's unit or mapping is wrong")


@dataclass(frozen=True)
class FitProblem:
    """One reason a converged fit is not a success.

    Attributes
    ----------
    kind : {"at_bound", "theil", "residual_floor", "implausible"}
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
    """The plausibility problems of a calibration (:class:`~flowangles.calibration.calibrator.
    CalibrationResult`): parameters at a bound, channels with Theil's U above
    :data:`THEIL_LIMIT`, residuals above :data:`FLOOR_RATIO_LIMIT` times their noise floor.
    Empty when the fit is plausible."""
    est = result.estimation
    out = []
    for i, name in enumerate(est.names):
        if est.at_bound[i] and name in result.estimated and not _undetermined_at_bound(
                name, float(est.params[i]), float(est.std[i])):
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
    bounded = {p.name for p in out if p.kind == "at_bound"}
    for name, value, std, rng in _outside_range(result):
        if name not in bounded and not _within(value, std, rng):
            out.append(FitProblem(
                "implausible", name, value,
                f"{name} = {value:.6g} +- {std:.2g} lies outside what an instrument takes "
                f"({rng[0]:g} to {rng[1]:g}) by more than {UNDETERMINED_STD:g} std: a channel "
                "swapped, flat or in the wrong unit (pda for pdb, pdyn zero, az in g), not a "
                "calibration"))
    return tuple(out)


def fit_warnings(result) -> tuple[FitProblem, ...]:
    """What a plausible calibration should still say: a parameter outside its physical range
    by less than :data:`UNDETERMINED_STD` of its std is not a wrong channel but a parameter
    the maneuvers hardly determine (e.g. ``tau_q`` from short maneuvers at constant dynamic
    pressure): hold it, or fly a maneuver that excites it."""
    est = result.estimation
    bounded = {name for i, name in enumerate(est.names) if est.at_bound[i]}
    loose = tuple(FitProblem(
        "undetermined", name, float(est.params[i]),
        f"{name} = {est.params[i]:.6g} +- {est.std[i]:.2g} went to a bound of its range, but "
        f"its std reaches back into what an instrument takes: the maneuvers hardly determine "
        f"{name}; hold it (--fixed) or fly a maneuver that excites it")
        for i, name in enumerate(est.names) if est.at_bound[i] and name in result.estimated
        and _undetermined_at_bound(name, float(est.params[i]), float(est.std[i])))
    excess = colour_excess(result)
    coloured = () if not excess > TURBULENT_COLOUR else (FitProblem(
        "coloured_residuals", "std", excess,
        f"the residuals are {excess:.0f} times more coloured than the IMU noise makes (median "
        f"Morelli-Klein / IMU-propagated std; calm air gives up to 2): turbulence or "
        f"unmodelled dynamics. In simulated light turbulence the stated std understated the "
        f"errors of K_alpha, tau_alpha and K_beta {TURBULENCE_UNDERSTATEMENT} times: read "
        f"them as lower bounds, and calibrate on maneuvers flown in calm air"),)
    return coloured + loose + tuple(FitProblem(
        "undetermined", name, value,
        f"{name} = {value:.6g} +- {std:.2g} is outside what an instrument takes "
        f"({rng[0]:g} to {rng[1]:g}) but within {UNDETERMINED_STD:g} std of it: the maneuvers "
        f"hardly determine {name}; hold it (--fixed) or fly a maneuver that excites it")
        for name, value, std, rng in _outside_range(result)
        if name not in bounded and _within(value, std, rng))


TURBULENT_COLOUR = 10.0
"""Median over the parameters of the Morelli-Klein std over the IMU-propagated one above
which the residuals are far more coloured than the sensors' noise makes: turbulence or
unmodelled dynamics. Calm air on the 6-DOF simulator: 0.58-1.74 (100 seeds); the ATTAS
recordings of FVSysID test case 33: 5.7; light Dryden turbulence: 18-46 (30 seeds)."""

TURBULENCE_UNDERSTATEMENT = "3-5"
"""How much the stated std understated the errors of K_alpha, tau_alpha and K_beta in light
turbulence (RMS z 4.9, 3.7, 3.2 over seeds 600-629 of the small simulated campaign,
`benchmarks/calibration_honest_std.py --turbulence light`)."""


def colour_excess(result) -> float:
    """Median over the estimated parameters of ``std_MK / std_IMU`` (NaN without both)."""
    est = result.estimation
    parts = getattr(est, "std_parts", None) or {}
    if "residual_colour" not in parts or "input_noise" not in parts:
        return float("nan")
    idx = [est.names.index(n) for n in result.estimated]
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.asarray(parts["residual_colour"])[idx] / np.asarray(parts["input_noise"])[idx]
    r = r[np.isfinite(r)]
    return float(np.median(r)) if r.size else float("nan")


def _undetermined_at_bound(name: str, value: float, std: float) -> bool:
    """A parameter at its bound whose std reaches into its physical range: undetermined."""
    rng = _physical_range(name)
    return rng is not None and np.isfinite(std) and _within(value, std, rng)


def _outside_range(result):
    est = result.estimation
    for i, name in enumerate(est.names):
        rng = _physical_range(name)
        if name in result.estimated and rng is not None and not (
                rng[0] <= est.params[i] <= rng[1]):
            yield name, float(est.params[i]), float(est.std[i]), rng


def _within(value: float, std: float, rng: tuple[float, float]) -> bool:
    """Whether `value` is within UNDETERMINED_STD std of the range (a finite std)."""
    reach = UNDETERMINED_STD * std if np.isfinite(std) else 0.0
    return rng[0] - reach <= value <= rng[1] + reach


def _physical_range(name: str) -> tuple[float, float] | None:
    best = None
    for prefix, rng in PHYSICAL_RANGES.items():
        if name.startswith(prefix) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, rng)
    return None if best is None else best[1]
