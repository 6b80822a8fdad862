"""The channels of a maneuver and the fitted outputs, checked and prepared for the FPR model.

Arrays in, arrays out, no estimation: the three-vectors of the geometry (:func:`vector3`),
which outputs are fitted and whether the flow angles come from vanes (:func:`select_outputs`),
the default parameters that act on the fitted outputs (:func:`default_estimate`), a maneuver's
channels as float arrays of one length (:func:`check_maneuver`), the noseboom's static
position error undone in ``pdyn = ptot - pst_nb`` (:func:`correct_pdyn`, paper Eq. 1-2 via
:mod:`flyby.physics.airdata`), the basic static system's ``h`` and ``vtas`` made those of the
c.g. (:func:`correct_static`: its position error, its ports' height against the c.g., pressure
against geometric height) and the Mach number of each sample (:func:`mach_of`). Shared by the
calibration (:mod:`flowangles.calibration`) and the diagnosis' effect models. Every bad input
raises a ValueError that names the maneuver, the channel or the option and what was received.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from flowangles.model.fpr_layout import NEEDS, OUTPUTS, uses_vanes

__all__ = ["NO_CORRECTIONS", "AirDataCorrections", "channel_array", "check_maneuver",
           "correct_pdyn", "correct_static", "default_estimate", "mach_of", "select_outputs",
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


def channel_array(name: str, column, values) -> np.ndarray:
    """Channel `column` of maneuver `name` as a float array (a list, an array, a pandas
    Series), else ValueError naming both and what was received."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"maneuver {name!r}: channel {column!r} must be numbers, got "
                         f"{type(values).__name__} ({exc})") from None


def check_maneuver(name: str, ch: Mapping, needed: Sequence[str], min_duration: float) -> dict:
    """The channels of maneuver `name` as float arrays, checked for the calibration.

    `ch`: a mapping of channel name to 1-D values, or a pandas DataFrame (its columns)."""
    if "t" not in ch:
        raise ValueError(f"maneuver {name!r} lacks channel 't' (time), needed by calibrate")
    t = channel_array(name, "t", ch["t"])
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"maneuver {name!r}: channel 't' must be finite and strictly increasing")
    if t.size < 20 or t[-1] - t[0] < min_duration:
        raise ValueError(f"maneuver {name!r} is too short: {t.size} samples over "
                         f"{t[-1] - t[0]:.2f} s (need >= 20 samples and {min_duration:g} s)")
    out = {}
    for c, v in ch.items():
        a = channel_array(name, c, v)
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


def correct_static(name: str, ch: dict, position_error=None, port_position_m=None,
                   geometric_height: bool = False) -> dict:
    """``h``, ``vtas`` (and ``pst``, ``mach``) of the c.g. from the basic static system.

    The air data computer's ``h`` (pressure altitude) and ``vtas`` come from the static
    pressure ``pst`` of the basic system's ports; the model (``h`` the c.g.'s geometric height,
    ``vtas`` its airspeed) needs them at the c.g. Each correction is made only where its datum
    is given, in this order:

    1. `position_error` ``(c0, c1, c2)``: ``pst - dp(vcas)``, ``dp = c0 + c1 V + c2 V^2`` [Pa]
       (``position_error.json``'s ``basic`` fit of ``flyby static``), V the calibrated
       airspeed of the air data computer's impact pressure;
    2. `port_position_m` ``(x, y, z)`` [m], the static ports from the c.g. in body axes: the
       hydrostatic ``p_cg = p_port - rho g0 d``, d how far the ports are below the c.g.
       through the recorded attitude (``d = -sin(theta) x + sin(phi) cos(theta) y +
       cos(phi) cos(theta) z``), ``rho = p / (R T)`` (T the recorded ``oat``, else ISA);
    3. `geometric_height`: the pressure altitude's increments made geometric,
       ``dh = dh_p T / T_std(h_p)`` (hydrostatics, ``dp = -rho g0 dh``; T the recorded
       ``oat``, required), integrated by the trapezoidal rule from the first sample.

    ``h`` moves by the pressure altitude of the corrected pressure minus that of ``pst``
    (its own datum, e.g. QNH, is kept); ``vtas`` by the ratio of the Mach numbers of the air
    data computer's impact pressure (from ``mach``, or ``vtas`` and T, with ``pst``) over the
    corrected and the recorded pressure (the impact pressure is taken as measured: the
    position error is that of the static pressure alone). ``pst`` and ``mach`` become the
    corrected ones. A maneuver without ``h`` and ``vtas`` is returned as it is.

    Raises
    ------
    ValueError
        Bad coefficients or port position (named as the arguments), no ``pst`` (nor ``h``),
        a non-positive pressure, no ``oat`` for `geometric_height`, or a ``mach``/``vtas``
        that is not positive where the airspeed is corrected; each naming the maneuver.
    """
    from flyby.physics.airdata import (
        cas_from_impact_pressure,
        impact_pressure_from_mach,
        mach_from_impact_pressure,
    )
    from flyby.physics.atmosphere import (
        G0,
        R_AIR,
        isa_pressure,
        isa_temperature,
        pressure_altitude,
        speed_of_sound,
    )

    if position_error is None and port_position_m is None and not geometric_height:
        return ch
    c = None
    if position_error is not None:
        c = np.asarray(position_error, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"pst_position_error must be 3 finite coefficients, got "
                             f"{position_error!r}")
    port = None if port_position_m is None else vector3("static_port_position_m",
                                                        port_position_m)
    if "h" not in ch and "vtas" not in ch:
        return ch
    if "pst" in ch:
        p_rec = np.asarray(ch["pst"], dtype=float)
    elif "h" in ch:
        p_rec = np.asarray(isa_pressure(np.asarray(ch["h"], dtype=float)), dtype=float)
    else:
        raise ValueError(f"maneuver {name!r} lacks channel 'pst' (or 'h'), needed to correct "
                         "'vtas' for the basic static system")
    if not np.all(np.isfinite(p_rec)) or np.any(p_rec <= 0):
        raise ValueError(f"maneuver {name!r}: channel 'pst' must be finite and positive for "
                         "the static pressure corrections")
    h_rec = pressure_altitude(p_rec)
    if "oat" in ch:
        temp = np.asarray(ch["oat"], dtype=float)
        if not np.all(np.isfinite(temp)) or np.any(temp <= 0):
            raise ValueError(f"maneuver {name!r}: channel 'oat' must be finite and positive "
                             "[K] for the static pressure corrections")
    elif geometric_height:
        raise ValueError(f"maneuver {name!r} lacks channel 'oat' (outside air temperature), "
                         "needed by geometric_height (pressure against geometric height)")
    else:
        temp = np.asarray(isa_temperature(h_rec), dtype=float)
    mach0 = None
    if "vtas" in ch:
        mach0 = (np.asarray(ch["mach"], dtype=float) if "mach" in ch else
                 np.asarray(ch["vtas"], dtype=float) / speed_of_sound(temp))
        if not np.all(np.isfinite(mach0)) or np.any(mach0 <= 0):
            raise ValueError(f"maneuver {name!r}: channel 'mach' (or 'vtas') must be finite "
                             "and positive to correct 'vtas' for the basic static system")
    p = p_rec
    if c is not None:
        if mach0 is None:
            raise ValueError(f"maneuver {name!r} lacks 'vtas' (or 'mach'): the basic position "
                             "error dp(vcas) needs the airspeed")
        v = cas_from_impact_pressure(impact_pressure_from_mach(mach0, p_rec))
        p = p - (c[0] + c[1] * v + c[2] * v**2)
    if port is not None:
        for a in ("phi", "theta"):
            if a not in ch:
                raise ValueError(f"maneuver {name!r} lacks channel {a!r}, needed by "
                                 "static_port_position_m (the ports' height through the "
                                 "attitude)")
        phi, theta = (np.asarray(ch[a], dtype=float) for a in ("phi", "theta"))
        down = (-np.sin(theta) * port[0] + np.sin(phi) * np.cos(theta) * port[1]
                + np.cos(phi) * np.cos(theta) * port[2])
        p = p - p / (R_AIR * temp) * G0 * down
    out = dict(ch)
    h_new = pressure_altitude(p)
    if geometric_height:
        ratio = temp / isa_temperature(h_new)
        steps = 0.5 * (ratio[1:] + ratio[:-1]) * np.diff(h_new)
        h_new = h_new[0] + np.concatenate(([0.0], np.cumsum(steps)))
    if "h" in ch:
        out["h"] = np.asarray(ch["h"], dtype=float) + (h_new - h_rec)
    if mach0 is not None:
        mach1 = mach_from_impact_pressure(impact_pressure_from_mach(mach0, p_rec), p)
        out["vtas"] = np.asarray(ch["vtas"], dtype=float) * (mach1 / mach0)
        if "mach" in ch:
            out["mach"] = mach1
    if "pst" in ch:
        out["pst"] = p
    return out


@dataclass(frozen=True)
class AirDataCorrections:
    """The corrections of the recorded air data a fit asks for, made in one order by
    :meth:`apply`: ``pdyn`` for the noseboom's position error (:func:`correct_pdyn`), then
    ``h`` and ``vtas`` (with ``pst``, ``mach``) to the c.g. for the basic system's position
    error, its ports' position and the temperature (:func:`correct_static`). Each only where
    its datum is given; :data:`NO_CORRECTIONS` leaves the channels as recorded.

    Attributes
    ----------
    pst_nb_position_error, pst_position_error : 3 floats or None
        ``c0, c1, c2`` of ``dp = c0 + c1 V + c2 V^2`` [Pa] of the noseboom and of the basic
        system (``position_error.json``'s ``noseboom`` and ``basic`` fits).
    static_port_position_m : 3 floats or None
        The basic system's static ports from the c.g., body axes [m].
    geometric_height : bool
        ``h`` made geometric through ``oat`` (pressure against geometric height).

    Examples
    --------
    >>> import numpy as np
    >>> ch = {"t": np.arange(3.0), "pdyn": np.full(3, 5000.0)}
    >>> fixed = AirDataCorrections(pst_nb_position_error=(10.0, 0.0, 0.0)).apply("m1", ch)
    >>> float(fixed["pdyn"][0])
    5010.0
    >>> NO_CORRECTIONS.apply("m1", ch) is ch
    True
    """

    pst_nb_position_error: Sequence[float] | None = None
    pst_position_error: Sequence[float] | None = None
    static_port_position_m: Sequence[float] | None = None
    geometric_height: bool = False

    def apply(self, name: str, ch: dict) -> dict:
        """The channels of maneuver `name` corrected (`ch` itself where nothing applies)."""
        if self.pst_nb_position_error is not None:
            ch = correct_pdyn(name, ch, self.pst_nb_position_error)
        return correct_static(name, ch, self.pst_position_error, self.static_port_position_m,
                              self.geometric_height)


#: The channels as recorded.
NO_CORRECTIONS = AirDataCorrections()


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
