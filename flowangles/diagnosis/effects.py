"""Catalog of the physical effects that a flow-angle calibration model may leave out.

Each :class:`Effect` states its parameters (unit, bounds, the value that switches it off), the
channels it acts on, its *signature* -- the sensitivity of the model outputs to its parameter,
which is what the score test of :mod:`flowangles.diagnosis.search` correlates with the residual --,
the maneuvers that excite it, its confusable partners (with the maneuver that separates them)
and one sentence of physics. :func:`candidates` instantiates the effects on the channels of a
campaign: one :class:`Candidate` per effect and channel (or body axis), with the names of its
parameters in the model of :mod:`flowangles.diagnosis.effect_models`.

Conventions (contract): a time delay ``tau > 0`` means the recording lags, ``y_rec(t) =
y(t - tau)``; a bias is what the sensor adds; a lever-arm error is declared minus true
position [m]; the static position error ``dp`` is ``pst_nb - p`` [Pa].
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from flowangles.model.fpr_layout import delay_name, uses_vanes

__all__ = ["CATALOG", "CHANNEL_UNITS", "PLAUSIBLE", "Candidate", "Effect", "EffectParameter",
           "candidates", "effect", "separating_maneuver"]


@dataclass(frozen=True)
class EffectParameter:
    """One parameter of an effect: ``name`` is a template with ``{channel}``/``{axis}``.

    ``lower``/``upper`` bound the estimator; ``plausible`` is the largest magnitude an
    instrument of a flight-test aircraft has (None: the bounds): a finding beyond it is a
    symptom of something else, not physics (see :data:`PLAUSIBLE`)."""

    name: str
    unit: str
    lower: float
    upper: float
    null: float = 0.0
    meaning: str = ""
    plausible: float | None = None


@dataclass(frozen=True)
class Effect:
    """A physical effect of the catalog.

    Attributes
    ----------
    name : str
        The contract's effect name (``time_delay``, ``lever_arm`` ...).
    parameters : tuple of EffectParameter
        Parameters of one instance (one channel or axis).
    channels : tuple of str
        Channels (or body axes ``x, y, z``; ``-`` for none) an instance may act on.
    acts_on : str
        The output channels whose model values change.
    signature : str
        The sensitivity ``dy/dtheta`` of the outputs at the null value (the score-test
        regressor), in formula.
    excited_by : str
        The maneuvers that make the signature large.
    confusable : tuple of str
        Effects whose signature can be nearly collinear on a given campaign.
    physics : str
        One plain sentence.
    level : str
        ``output`` (acts on the model outputs), ``input`` (on the measured inputs of the
        reconstruction), ``state`` (a parameter of the flight-path reconstruction), ``residual``
        (no deterministic term: turbulence).
    """

    name: str
    parameters: tuple[EffectParameter, ...]
    channels: tuple[str, ...]
    acts_on: str
    signature: str
    excited_by: str
    confusable: tuple[str, ...]
    physics: str
    level: str


PLAUSIBLE: dict[str, tuple[float, str]] = {
    "time_delay": (0.3, "recording delays are tens of milliseconds, pneumatic lines a few "
                        "tenths of a second at most"),
    "sensor_lag": (0.5, "a transducer's, a line's or a vane's time constant is below half a "
                        "second"),
    "gyro_bias": (0.01, "rate gyros of flight-test IMUs drift below 0.5 deg/s"),
    "accel_bias": (0.3, "accelerometer biases are below 0.03 g"),
    "scale_factor": (0.05, "IMU and air-data scale factors are within a few percent (1 g on "
                           "the ground bounds the accelerometers' to about 2 %)"),
    "misalignment": (0.09, "a probe mounted within 5 degrees of its declared axis"),
    "upwash": (0.3, "upwash ahead of a wing is below 30 % of the angle"),
    "cross_coupling": (0.5, "a vane on the side of the fuselage turns with the cross flow by "
                            "less than half the sideslip (the fuselage's crossflow about a "
                            "cylinder is at most twice the free stream)"),
    "position_error": (500.0, "noseboom static position errors are below 5 hPa"),
}
"""Effect -> (largest plausible magnitude of its parameter, in its unit; the physics that
bounds it). The diagnosis reports a finding beyond it as a symptom with its likely cause.
A lever-arm error is a mistake of the declared position, not of an instrument: only the
estimator's bounds hold it."""


def _p(name, unit, lower, upper, meaning, null=0.0) -> EffectParameter:
    return EffectParameter(name, unit, lower, upper, null, meaning)


_FLOW = ("pda", "pdb", "alpha", "beta")
CATALOG: dict[str, Effect] = {e.name: e for e in (
    Effect("time_delay", (_p("tau_{channel}", "s", -0.4, 0.4, "recording lag"),),
           _FLOW + ("pdyn", "vtas", "phi", "theta", "psi", "h", "gps_vn", "gps_ve", "gps_vd"),
           "the channel (pdyn: pda and pdb through Eq. 5)",
           "-dy/dt: the time derivative of the model output (delay operator, Eq. 9)",
           "dynamic maneuvers with fast inputs (3-2-1-1, doublets)",
           ("sensor_lag", "lever_arm"),
           "The recorder samples this channel later than the inertial data (pneumatic lines, "
           "filters, bus latency), so the recording is the signal of tau seconds ago.",
           "state"),
    Effect("sensor_lag", (_p("lag_{channel}", "s", 0.0, 1.0, "first-order time constant"),),
           ("pda", "pdb", "alpha", "beta", "vtas"), "the channel",
           "-dy/dt at T = 0 (as a delay); the gain loss (omega T)^2/2 tells them apart",
           "dynamic maneuvers with inputs faster than 1/T",
           ("time_delay",),
           "Pneumatic lines and the transducer's filter smooth the pressure like a first-order "
           "low-pass, y_k = a y_(k-1) + (1 - a) u_k with a = exp(-dt/T); a vane follows the "
           "flow with its own inertia and damping (T dy/dt = u - y, exact between samples).",
           "output"),
    Effect("lever_arm", (_p("lever_arm_{axis}", "m", -2.0, 2.0,
                            "probe position error, declared minus true"),),
           ("x", "y", "z"), "pda, pdb (alpha, beta): the local flow at the probe",
           "K pdyn d(angle)/dV_nb . (-omega x e_axis): the angle change of omega x dr",
           "pitch (x: pda via q), yaw (x: pdb via r) and roll (y, z: via p) rates",
           ("time_delay",),
           "The velocity at the probe is V + omega x r_nb; a wrong r_nb adds a rate-"
           "proportional angle error that looks like a small delay during rate inputs.",
           "output"),
    Effect("mach_dependence", (_p("mach_slope_{channel}", "1/deg", -0.5, 0.5,
                                  "dK/dMach (vanes: df/dMach [-])"),),
           _FLOW, "the channel",
           "(M - M_ref) pdyn angle_deg: the pressure part of Eq. 4 weighted by Mach",
           "maneuvers spread in Mach (several speeds and altitudes, accelerations)",
           ("position_error", "upwash"),
           "Compressibility changes the pressure distribution over the hemispherical head, "
           "so the probe's sensitivity K varies with Mach (the paper's Mach 0.6 analysis).",
           "output"),
    Effect("gyro_bias", (_p("bias_{axis}", "rad/s", -0.05, 0.05, "rate gyro bias"),),
           ("p", "q", "r"), "every output through the integrated attitude and velocity",
           "d y / d bias_p: integrated attitude drift (forward differences)",
           "long maneuvers, attitude outputs; the sideslip for the roll axis",
           ("accel_bias", "misalignment"),
           "A rate gyro that reads a constant too much makes the integrated attitude drift, "
           "and with it the gravity components of the reconstructed velocity.",
           "state"),
    Effect("accel_bias", (_p("bias_{axis}", "m/s^2", -1.0, 1.0, "accelerometer bias"),),
           ("ax", "ay", "az"), "every output through the integrated velocity",
           "d y / d bias_ax: a velocity ramp in the reconstruction",
           "every maneuver (long ones most)",
           ("gyro_bias", "wind"),
           "An accelerometer bias integrates into a velocity that grows linearly with time.",
           "state"),
    Effect("scale_factor", (_p("scale_{channel}", "-", -0.3, 0.3,
                               "scale factor error, measured = (1 + s) true"),),
           ("ax", "ay", "az", "p", "q", "r", "vtas"),
           "inputs: every output through the reconstruction; vtas: itself",
           "d y / d s (inputs: (u - b) / (1 + s) in the reconstruction; analytic for the "
           "accelerometers, forward differences for the gyros)",
           "large excursions of the scaled quantity (load factor, rates, speed changes)",
           ("accel_bias", "gyro_bias", "mach_dependence"),
           "A sensor whose gain is off by a fraction s reads every value s too large.",
           "input"),
    Effect("wind", (_p("wind_{axis}", "m/s", -60.0, 60.0, "constant wind per maneuver"),),
           ("-",), "gps_vn, gps_ve, gps_vd",
           "1 on the GPS velocity of the axis in the wind's maneuver",
           "maneuvers with GPS velocities; turns separate wind from accelerometer biases",
           ("accel_bias",),
           "The ground speed is the airspeed plus the wind; with GPS velocities as outputs a "
           "still-air model is wrong by the wind.",
           "state"),
    Effect("misalignment", (_p("misalignment_{channel}", "rad", -0.1, 0.1,
                               "probe angle offset (roll: rotation about the probe axis)"),),
           ("pda", "pdb", "roll"), "pda, pdb (roll: both, coupled)",
           "K pdyn / (pi/180) (offset; differs from the bias through pdyn); roll: K_a pdyn "
           "beta_deg on pda, -K_b pdyn alpha_deg on pdb",
           "maneuvers at several dynamic pressures (offset); sideslips (roll coupling)",
           ("bias", "gyro_bias"),
           "A probe mounted a little nose-up reads every angle too large by the offset, a "
           "pressure K pdyn offset that grows with dynamic pressure unlike a transducer bias; "
           "one rolled about its axis mixes alpha and beta.",
           "output"),
    Effect("upwash", (_p("upwash_{channel}", "-", -0.5, 0.5,
                         "upwash (sidewash) factor: angle_local = (1 + u) angle"),),
           _FLOW, "the channel",
           "the pressure part of Eq. 4 itself: collinear with K (vanes: with f)",
           "only an independent flow-angle reference separates it from K",
           ("mach_dependence", "scale_factor", "cross_coupling"),
           "The wing's bound vortex bends the flow ahead of it, so the probe sees a larger "
           "angle than the free stream, in proportion to the angle (a vane on the fuselage's "
           "side also with the sideslip: that part is the cross-coupling).",
           "output"),
    Effect("cross_coupling", (_p("c_{channel}_{cross}", "-", -1.0, 1.0,
                                 "alpha_m = f_alpha alpha + c_alpha_beta beta + bias_alpha"),),
           ("alpha", "beta"), "the vane's channel",
           "the other flow angle at the vane (delayed like the channel): the reconstruction's "
           "sideslip where none is measured",
           "sideslips to both sides, rudder doublets and Dutch roll",
           ("upwash", "gyro_bias", "accel_bias"),
           "A vane on the side of the forward fuselage sits in the crossflow about the nose, so "
           "sideslip turns it as angle of attack would, in proportion to the sideslip and with "
           "its sign (a vane on the other side turns the other way).",
           "output"),
    Effect("position_error", (_p("dp_noseboom", "Pa", -2000.0, 2000.0,
                                 "static position error of pst_nb (pst_nb - p)"),),
           ("pst_nb",), "pda, pdb through pdyn = ptot - pst_nb",
           "(pda - bias) / pdyn: the pressure part divided by the dynamic pressure",
           "maneuvers at several dynamic pressures (K absorbs a dp proportional to pdyn)",
           ("mach_dependence", "upwash"),
           "The noseboom static port does not read the free-stream pressure, so the recorded "
           "pdyn is off by the position error and Eq. 4 with it.",
           "output"),
    Effect("bias", (_p("bias_{channel}", "(channel)", -1e3, 1e3, "output bias"),),
           ("phi", "theta", "vtas", "pda@maneuver", "pdb@maneuver"),
           "the channel (per maneuver: each maneuver's own zero shift)",
           "1 on the channel (per maneuver: on its rows)",
           "every maneuver; several maneuvers for the per-maneuver zero shifts",
           ("misalignment", "accel_bias"),
           "A transducer offset or a zero shift between maneuvers (paper Eq. 7) adds a "
           "constant to the recording.",
           "output"),
    Effect("turbulence", (), ("-",), "pda, pdb, vtas (the air moves, not the aircraft)",
           "none: coloured residuals that no deterministic term explains",
           "any maneuver in rough air",
           (),
           "Gusts change the flow angles at the probe without a matching inertial motion; "
           "the output error method cannot follow them (use the filter error method or the "
           "Kalman filter of the wind boxes).",
           "residual"),
)}

_SEPARATE = {
    frozenset(("time_delay", "sensor_lag")):
        "a maneuver with faster inputs (3-2-1-1 with a 0.3 s time unit, or a frequency sweep "
        "to 2 Hz): a lag loses gain with frequency, a delay does not",
    frozenset(("time_delay", "lever_arm")):
        "a maneuver with pitch and yaw rate at constant angles (a wind-up turn, a steady "
        "pull-up): the lever arm acts with the rate, the delay with the angle's change",
    frozenset(("mach_dependence", "position_error")):
        "maneuvers at the same Mach number at different altitudes (different dynamic "
        "pressure)",
    frozenset(("mach_dependence", "upwash")):
        "maneuvers at one Mach number over a wide alpha range",
    frozenset(("upwash", "position_error")): "an independent flow-angle reference (vanes)",
    frozenset(("upwash", "scale_factor")): "an independent flow-angle reference (vanes)",
    frozenset(("gyro_bias", "accel_bias")): "turns and bank reversals",
    frozenset(("cross_coupling", "upwash")):
        "steady sideslips to both sides at one angle of attack: the cross-coupling changes "
        "sign with the sideslip, an upwash (even a sideslip-dependent one, even in beta) not",
    frozenset(("cross_coupling", "gyro_bias")):
        "a steady sideslip held 20 s with a sideslip vane or a heading reference: without "
        "them the sideslip is the reconstruction's, which a roll or yaw gyro bias bends",
    frozenset(("cross_coupling", "accel_bias")):
        "sideslips to both sides: a lateral accelerometer bias drifts the reconstructed "
        "sideslip one way in every maneuver",
    frozenset(("gyro_bias", "misalignment")): "a steady sideslip held for 20 s",
    frozenset(("misalignment", "bias")): "maneuvers at several dynamic pressures",
    frozenset(("accel_bias", "wind")): "turns through 180 deg (the wind turns, the bias not)",
    frozenset(("accel_bias", "scale_factor")): "maneuvers at different load factors",
}


def effect(name: str) -> Effect:
    """The catalog entry `name`; ValueError naming the known effects otherwise."""
    if name not in CATALOG:
        raise ValueError(f"effect must be one of {', '.join(CATALOG)}, got {name!r}")
    return CATALOG[name]


def separating_maneuver(a: str, b: str) -> str:
    """The maneuver that separates effects `a` and `b` (catalog text, or a generic one)."""
    key = frozenset((a, b))
    if key in _SEPARATE:
        return _SEPARATE[key]
    if a == b:
        return f"a maneuver that excites one channel of {a} but not the other"
    return (f"a maneuver that excites {a} ({effect(a).excited_by}) but not {b} "
            f"({effect(b).excited_by})")


@dataclass(frozen=True)
class Candidate:
    """One effect on one channel (or axis): a term that may be added to the model.

    Attributes
    ----------
    effect : str
        Catalog name.
    channel : str or None
        Channel it acts on, or body axis (``x``, ``y``, ``z`` for the lever arm; ``ax`` ...
        ``r`` for sensor biases and scale factors), None where none applies (wind, roll).
    parameters : tuple of str
        Model parameter names (:mod:`flowangles.diagnosis.effect_models`); ``("wind",)`` stands for
        the three wind components of every maneuver with GPS velocities.
    unit : str
    """

    effect: str
    channel: str | None
    parameters: tuple[str, ...]
    unit: str

    @property
    def key(self) -> str:
        """``effect:channel`` (``wind:-``)."""
        return f"{self.effect}:{self.channel or '-'}"


CHANNEL_UNITS = {"pda": "Pa", "pdb": "Pa", "pdyn": "Pa", "vtas": "m/s", "phi": "rad",
                 "theta": "rad", "psi": "rad", "h": "m", "alpha": "rad", "beta": "rad",
                 "gps_vn": "m/s", "gps_ve": "m/s", "gps_vd": "m/s"}


def candidates(outputs: Iterable[str], *, maneuvers: Iterable[str] = (), gps: bool = False,
               mach: bool = True, present: Iterable[str] = ()) -> list[Candidate]:
    """Every candidate effect on a campaign with these output channels.

    Parameters
    ----------
    outputs : iterable of str
        Fitted output channels (``pda``, ``pdb`` or ``alpha``, ``beta``; ``vtas`` ...).
    maneuvers : iterable of str
        Maneuver names (per-maneuver zero shifts need two or more).
    gps : bool
        GPS velocities are outputs (the wind is then observable).
    mach : bool
        The Mach number of every sample is known (for ``mach_dependence``).
    present : iterable of str
        Parameter names already in the model (``"wind"`` for the wind); candidates made of
        them are left out.

    Returns
    -------
    list of Candidate
    """
    out = tuple(outputs)
    man = tuple(maneuvers)
    have = set(present)
    vane = uses_vanes(out)
    flow = [c for c in ("pda", "pdb", "alpha", "beta") if c in out]
    res: list[Candidate] = []

    def add(name, channel, params, unit):
        if not set(params) & have:
            res.append(Candidate(name, channel, tuple(params), unit))

    for c in flow + (["pdyn"] if not vane else []) + [
            c for c in out if c not in _FLOW]:
        add("time_delay", c, ["tau_q" if c == "pdyn" else delay_name(c, out)], "s")
    for c in flow + (["vtas"] if "vtas" in out else []):
        add("sensor_lag", c, [f"lag_{c}"], "s")
    for ax in "xyz":
        add("lever_arm", ax, [f"lever_arm_{ax}"], "m")
    if mach:
        for c in flow:
            add("mach_dependence", c, [f"mach_slope_{c}"], "-" if vane else "1/deg")
    for ax in "pqr":
        add("gyro_bias", ax, [f"bias_{ax}"], "rad/s")
    for ax in ("ax", "ay", "az"):
        add("accel_bias", ax, [f"bias_{ax}"], "m/s^2")
    for c in ("ax", "ay", "az", "p", "q", "r") + (("vtas",) if "vtas" in out else ()):
        add("scale_factor", c, [f"scale_{c}"], "-")
    if gps:
        add("wind", None, ["wind"], "m/s")
    if vane:   # a vane on the fuselage's side turns with the other angle (the reconstructed)
        for c in flow:
            other = "beta" if c == "alpha" else "alpha"
            add("cross_coupling", c, [f"c_{c}_{other}"], "-")
    if not vane:
        for c in flow:
            add("misalignment", c, [f"misalignment_{c}"], "rad")
    if len(flow) == 2:
        add("misalignment", None, ["misalignment_roll"], "rad")
    for c in flow:
        add("upwash", c, [f"upwash_{c}"], "-")
    if not vane and flow:
        add("position_error", "pst_nb", ["dp_noseboom"], "Pa")
    for c in ("phi", "theta", "vtas"):
        if c in out:
            add("bias", c, [f"bias_{c}"], CHANNEL_UNITS[c])
    if len(man) >= 2:
        for c in flow:
            add("bias", c, [f"bias_{c}@{m}" for m in man[1:]], CHANNEL_UNITS[c])
    return res
