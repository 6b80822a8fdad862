"""The channels of a maneuver and the fitted outputs, checked and prepared for the FPR model.

Arrays in, arrays out, no estimation: the three-vectors of the geometry (:func:`vector3`),
which outputs are fitted and whether the flow angles come from vanes (:func:`select_outputs`),
the default parameters that act on the fitted outputs (:func:`default_estimate`), a maneuver's
channels as float arrays of one length (:func:`check_maneuver`), the noseboom's static
position error undone in ``pdyn = ptot - pst_nb`` (:func:`correct_pdyn`, paper Eq. 1-2 via
:mod:`flyby.physics.airdata`) and the Mach number of each sample (:func:`mach_of`). Shared by the
calibration (:mod:`flowangles.calibration`) and the diagnosis' effect models. Every bad input
raises a ValueError that names the maneuver, the channel or the option and what was received.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from flowangles.model.fpr_layout import NEEDS, OUTPUTS, uses_vanes

__all__ = ["check_maneuver", "correct_pdyn", "default_estimate", "mach_of", "select_outputs",
           "vector3"]


def vector3(name: str, v) -> np.ndarray:
    """`v` as 3 finite numbers [m], else ValueError naming `name`."""
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers [m], got {v!r}")
    return a


def default_estimate(defaults: Sequence[str], outputs: Sequence[str]) -> tuple[str, ...]:
    """`defaults` without the parameters whose output channel is not fitted (a campaign with
    an angle-of-attack vane alone gets no f_beta, bias_beta, tau_beta)."""
    outs = set(outputs)
    return tuple(p for p in defaults
                 if not NEEDS.get(p) or set(NEEDS[p].split("|")) & outs)


def select_outputs(recorded: set, outputs, gps: bool) -> tuple[bool, tuple]:
    """(vane variant?, the output channels to fit) from the recorded channels: every flow-angle
    sensor recorded (the probe's ``pda``, ``pdb`` and the vanes' ``alpha``, ``beta`` together
    when both are: a joint fit, the vanes at the probe's position)."""
    vane = uses_vanes(recorded)
    if outputs is None:
        outputs = tuple(c for c in OUTPUTS if c in recorded)
        if not gps:
            outputs = tuple(c for c in outputs if not c.startswith("gps_"))
    else:
        outputs = tuple(outputs)
        bad = [c for c in outputs if c not in OUTPUTS]
        if bad or not outputs:
            raise ValueError(f"outputs must be a non-empty subset of {OUTPUTS}, got {outputs!r}")
    if not {"pda", "pdb", "alpha", "beta"} & set(outputs):
        raise ValueError(f"outputs must include pda/pdb or alpha/beta (flow-angle "
                         f"calibration), got {outputs!r}; recorded: {sorted(recorded)}")
    return vane, outputs


def check_maneuver(name: str, ch: Mapping, needed: Sequence[str], min_duration: float) -> dict:
    """The channels of maneuver `name` as float arrays, checked for the calibration."""
    if "t" not in ch:
        raise ValueError(f"maneuver {name!r} lacks channel 't' (time), needed by calibrate")
    t = np.asarray(ch["t"], dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"maneuver {name!r}: channel 't' must be finite and strictly increasing")
    if t.size < 20 or t[-1] - t[0] < min_duration:
        raise ValueError(f"maneuver {name!r} is too short: {t.size} samples over "
                         f"{t[-1] - t[0]:.2f} s (need >= 20 samples and {min_duration:g} s)")
    out = {}
    for c, v in ch.items():
        a = np.asarray(v, dtype=float)
        if a.shape != t.shape:
            raise ValueError(f"maneuver {name!r}: channel {c!r} has shape {a.shape}, "
                             f"expected {t.shape} like 't'")
        out[c] = a
    for c in needed:
        if c not in out:
            raise ValueError(f"maneuver {name!r} lacks channel {c!r}, needed by calibrate "
                             "(flow-angle calibration, flight-path reconstruction)")
        if not np.all(np.isfinite(out[c])):
            raise ValueError(f"maneuver {name!r}: channel {c!r} has non-finite samples")
    if "vtas" not in out and not all(f"gps_v{x}" in out for x in "ned"):
        raise ValueError(f"maneuver {name!r} needs 'vtas' or 'gps_vn', 'gps_ve', 'gps_vd' "
                         "for the start value of the airspeed")
    return out


def correct_pdyn(name: str, ch: dict, coeffs) -> dict:
    """``pdyn + dp(vcas)``: undo the noseboom static position error in ``ptot - pst_nb``.

    ``dp = c0 + c1 V + c2 V^2`` [Pa], V the calibrated airspeed [m/s] of the corrected
    impact pressure (as ``flyby static`` fits it: V from ``ptot - p_ref``), found by fixed-point
    iteration ``qc = pdyn + dp(V(qc))`` (contraction ``dp'/(rho V)`` ~ 0.02; four steps reach
    1e-7 of qc). V of the recorded pdyn instead would leave a scale error of ~2.5e-4 on pdyn
    (1.6 Pa of 6 kPa with the simulator's dp), a floor on K that does not fall with the noise.
    """
    from flyby.physics.airdata import cas_from_impact_pressure

    c = np.asarray(coeffs, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"pst_nb_position_error must be 3 finite coefficients, got {coeffs!r}")
    if "pdyn" not in ch:
        return ch
    if np.any(ch["pdyn"] <= 0):
        raise ValueError(f"maneuver {name!r}: channel 'pdyn' must be positive for the position "
                         "error correction")
    pdyn = np.asarray(ch["pdyn"], dtype=float)
    qc = pdyn
    for _ in range(4):
        v = cas_from_impact_pressure(np.maximum(qc, 0.0))
        qc = pdyn + c[0] + c[1] * v + c[2] * v**2
    return {**ch, "pdyn": qc}


def mach_of(name: str, ch: Mapping, required: bool) -> np.ndarray:
    """Mach number of each sample: the recorded ``mach``, else from ``pdyn`` and ``pst`` (or
    ``pst_nb``); NaN if neither is there (ValueError if `required`)."""
    from flyby.physics.airdata import mach_from_impact_pressure

    n = len(ch["t"])
    if "mach" in ch:
        return np.asarray(ch["mach"], dtype=float)
    for p in ("pst", "pst_nb"):
        if "pdyn" in ch and p in ch and np.all(np.asarray(ch[p]) > 0):
            return np.asarray(mach_from_impact_pressure(np.maximum(ch["pdyn"], 0.0), ch[p]),
                              dtype=float)
    if required:
        raise ValueError(f"maneuver {name!r} lacks channel 'mach' (or 'pdyn' with 'pst'), "
                         "needed by mach_bands (K as a function of Mach, flow-angle "
                         "calibration)")
    return np.full(n, np.nan)
