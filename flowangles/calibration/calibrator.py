"""Flow-angle calibration of many maneuvers at once (paper Eq. 4-10): the estimator-level entry.

:func:`calibrate` takes in-memory channel arrays per maneuver (contract names, SI units) and a
:class:`CalibrationConfig` (aircraft geometry, start values, which parameters to estimate,
optional terms: K per Mach band, output biases per maneuver) and returns a
:class:`CalibrationResult` whose :meth:`~CalibrationResult.to_estimates_json` is the contract's
``estimates.json``. No files are read or written here (see :mod:`flowangles.calibration.io`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from flowangles.calibration.checks import check_estimate
from flowangles.calibration.estimates_json import estimates_document
from flowangles.calibration.fit_result import ManeuverFit
from flowangles.estimation.input_noise import input_noise_middle
from flowangles.estimation.observability import observability
from flowangles.estimation.output_error import estimate_output_error
from flowangles.estimation.residual_colour import white_noise_levels
from flowangles.model.fpr_layout import (
    CORE_PARAMETERS,
    INPUT_SCALES,
    INPUTS,
    NEEDS,
    OUTPUT_BIASES,
    STATE_PARAMETERS,
    VANE_INSTALLATION,
    band_name,
    band_of,
)
from flowangles.model.fpr_model import FprModel
from flowangles.model.kinematic_equations import Conventions
from flowangles.model.maneuver_channels import (
    AirDataCorrections,
    check_maneuver,
    default_estimate,
    mach_of,
    select_outputs,
    vector3,
)

__all__ = ["DEFAULT_JOINT_VANE", "DEFAULT_PROBE", "DEFAULT_VANE", "CalibrationConfig",
           "CalibrationResult", "calibrate", "corrected_channels", "default_model"]

DEFAULT_PROBE = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta", "tau_q",
                 "bias_ax", "bias_ay", "bias_az")
"""The contract's default model (paper Eq. 5) for five-hole probe campaigns."""
DEFAULT_VANE = ("f_alpha", "f_beta", "bias_alpha", "bias_beta", "tau_alpha", "tau_beta",
                "bias_ax", "bias_ay", "bias_az")
"""The default for campaigns that record flow angles from vanes instead of pda, pdb."""
DEFAULT_JOINT_VANE = ("f_alpha", "f_beta", "bias_alpha", "bias_beta", "tau_vane_alpha",
                      "tau_vane_beta")
"""Added to :data:`DEFAULT_PROBE` for the vanes recorded beside the five-hole probe (their
own delays: :func:`flowangles.model.fpr_layout.delay_name`)."""


def default_model(vane: bool, outputs) -> tuple[str, ...]:
    """The default parameters for the fitted `outputs`: the vanes' (`vane`), the probe's, or
    both, each only where its channel is fitted."""
    return default_estimate(DEFAULT_VANE if vane else DEFAULT_PROBE + DEFAULT_JOINT_VANE,
                            outputs)
_DEFAULT_BOUNDS = {"K_": (1e-3, 1.0), "tau_": (-0.5, 0.5), "f_": (0.2, 5.0),
                   "scale_": (-0.5, 0.5), "lag_": (0.0, 1.0), "c_alpha_beta": (-1.0, 1.0),
                   "c_beta_alpha": (-1.0, 1.0)}


@dataclass(frozen=True)
class CalibrationConfig:
    """Options of :func:`calibrate`.

    Attributes
    ----------
    probe_position_m : tuple of 3 float
        Five-hole probe tip (or vanes) relative to the c.g., body axes [m].
    imu_position_m : tuple of 3 float
        Accelerometer position relative to the c.g. [m].
    gps_antenna_m : tuple of 3 float, optional
        GPS antenna position [m]; needed when GPS velocities are outputs.
    k_alpha_per_deg, k_beta_per_deg : float
        Manufacturer's sensitivities [1/deg]: start values of ``K_alpha``, ``K_beta``.
    estimate : tuple of str, optional
        Parameters to estimate (contract names); default :data:`DEFAULT_PROBE` when ``pda`` and
        ``pdb`` are recorded, else :data:`DEFAULT_VANE`; the scale factors of the inputs
        ``scale_ax`` ... ``scale_r`` [-] may be added. Initial conditions of every maneuver
        (and its wind, with GPS outputs) are always estimated.
    start : mapping of str to float
        Start values of shared parameters (held ones keep them).
    bounds : mapping of str to (float, float)
        Bounds per parameter; defaults: K in [0.001, 1], tau in [-0.5, 0.5] s, f in [0.2, 5],
        input scale factors in [-0.5, 0.5].
    outputs : tuple of str, optional
        Output channels to fit; default every recorded one of ``pda, pdb, vtas, phi, theta,
        psi, h, gps_vn, gps_ve, gps_vd`` (``alpha``, ``beta`` instead of ``pda``, ``pdb`` in
        the vane variant).
    still_air : bool
        Hold the wind at zero instead of estimating it per maneuver (GPS outputs only).
    mach_bands : tuple of float, optional
        Mach numbers that split the samples into bands (``(0.5, 0.58)``: below 0.5, 0.5 to
        0.58, above): an estimated ``K_alpha`` (``K_beta``) becomes one sensitivity per band,
        ``K_alpha_mach1``, ``K_alpha_mach2`` ..., each sample taking that of its Mach (the
        recorded ``mach``, else from ``pdyn`` and ``pst``).
    biases_per_maneuver : bool
        Estimate the output biases (``bias_pda``, ``bias_pdb``; ``bias_alpha``,
        ``bias_beta``) of every maneuver separately (the zero shifts of Eq. 7).
    delay_method : {"cubic", "linear"}
        Interpolation of delayed outputs.
    delay_margin_s : float
        Channels with a delay are not fitted within this time of a maneuver's start and end
        [s]; the bounds of every ``tau`` must lie within it.
    pdyn_smoothing_s : float
        Savitzky-Golay smoothing of the recorded ``pdyn`` before Eq. 5 [s] (0: none).
    pst_nb_position_error : tuple of 3 float, optional
        Position error of the noseboom static pressure, ``dp = c0 + c1 V + c2 V^2`` [Pa] with
        V the calibrated airspeed [m/s] (``position_error.json``'s ``noseboom``
        coefficients). Given, the recorded ``pdyn = ptot - pst_nb`` is corrected to
        ``pdyn + dp`` before Eq. 5 (V of the corrected ``pdyn``); otherwise it is used as is
        and K absorbs the error (about ``dp / pdyn``, 1-2 %).
    pst_position_error : tuple of 3 float, optional
        Position error of the basic static pressure ``pst`` (``position_error.json``'s
        ``basic`` coefficients, as `pst_nb_position_error`). Given, ``h`` and ``vtas`` are
        recomputed from ``pst - dp`` (:func:`~flowangles.model.maneuver_channels.correct_static`).
    static_port_position_m : tuple of 3 float, optional
        The basic static ports relative to the c.g., body axes [m] (``[aircraft]
        static_port_position_m``). Given, ``h`` and ``vtas`` are those of the c.g.'s static
        pressure (the ports' hydrostatic offset through the recorded attitude).
    geometric_height : bool
        Make the pressure altitude ``h`` geometric through the recorded outside air
        temperature (``dh = dh_p T / T_std``; needs ``oat``). The model integrates the c.g.'s
        geometric height; on a day 3 K off standard a 40 m climb is 0.4 m more.
    colored : bool
        Correct ``std`` for coloured residuals (Morelli & Klein) and for the integrated IMU
        noise (see `input_noise`); False: ``std`` is the Cramer-Rao bound.
    input_noise : bool
        With `colored`: also propagate white noise of the accelerometers and gyros through
        the reconstruction (:mod:`flowangles.estimation.input_noise`) and report per parameter the
        larger of the two corrected standard deviations.
    imu_noise : mapping of str to float, optional
        Noise standard deviations of ``ax, ay, az`` [m/s^2] and ``p, q, r`` [rad/s] (those
        not given are estimated from the inputs' power above 60 % of the Nyquist
        frequency).
    max_iter : int
        Gauss-Newton iterations at most.
    min_duration_s : float
        Shortest maneuver accepted [s].
    conventions : Conventions
        Gravity [m/s^2] and the sideslip definition of the reconstruction (defaults 9.80665
        and ``asin``; FVSysID's ATTAS cases: 9.80 and ``atan2``).
    hold_initial : mapping of str to mapping of str to float or None
        Initial conditions to hold instead of estimating, per maneuver name: ``u0`` ...
        ``h0`` [m/s, rad, m] at a value, or None for the first recorded sample (``phi``,
        ``theta``, ``psi``, ``h``; the start guess for the velocities).
    vane_position_m : tuple of 3 float, optional
        The vanes recorded beside the probe, where they sit elsewhere [m] (None: at the
        probe's position).
    """

    probe_position_m: tuple
    imu_position_m: tuple = (0.0, 0.0, 0.0)
    gps_antenna_m: tuple | None = None
    k_alpha_per_deg: float = 0.079
    k_beta_per_deg: float = 0.079
    estimate: tuple | None = None
    start: Mapping = field(default_factory=dict)
    bounds: Mapping = field(default_factory=dict)
    outputs: tuple | None = None
    still_air: bool = False
    mach_bands: tuple | None = None
    biases_per_maneuver: bool = False
    delay_method: str = "cubic"
    delay_margin_s: float = 0.5
    pdyn_smoothing_s: float = 1.0
    pst_nb_position_error: tuple | None = None
    pst_position_error: tuple | None = None
    static_port_position_m: tuple | None = None
    geometric_height: bool = False
    colored: bool = True
    input_noise: bool = True
    imu_noise: Mapping | None = None
    max_iter: int = 50
    min_duration_s: float = 5.0
    conventions: Conventions = field(default_factory=Conventions)
    hold_initial: Mapping = field(default_factory=dict)
    vane_position_m: tuple | None = None


@dataclass(frozen=True)
class CalibrationResult(ManeuverFit):
    """Result of :func:`calibrate`: a :class:`ManeuverFit` with the input noise and the
    observability notes.

    Attributes
    ----------
    estimation, estimated, maneuver_names, outputs, t, segments, measured, manufacturer, mach,
    reconstructed, per_maneuver, mach_bands
        As in :class:`ManeuverFit` (``estimation`` over the shared and the per-maneuver
        parameters; ``reconstructed`` see :meth:`FprModel.reconstructed`).
    imu_noise : dict of str to float or None
        Noise standard deviations of the inputs the standard deviations account for
        (``ax`` ... [m/s^2], ``p`` ... [rad/s]); None without the input-noise model.
    observability : tuple of ObservabilityNote
        What the channels leave undetermined (no heading: ``psi0``, the yaw-gyro bias; no
        sideslip: the initial sideslip, ``bias_ay``), see
        :mod:`flowangles.estimation.observability`.
    """

    imu_noise: dict | None = None
    observability: tuple = ()

    def to_estimates_json(self) -> dict:
        """The contract's ``estimates.json`` content (parameters, per-maneuver states, fit)."""
        return estimates_document(self)


def _shared_names(estimate, config, outputs, bands) -> tuple[list, list, list]:
    """Shared names, the estimated ones among them (Mach bands expanded), and the output
    biases estimated per maneuver instead."""
    per_man = [p for p in estimate if p in OUTPUT_BIASES] if config.biases_per_maneuver else []
    est = []
    for p in estimate:
        if p in per_man:
            continue
        if bands is not None and p in ("K_alpha", "K_beta"):
            est += [band_name(p, b) for b in range(len(bands) + 1)]
        else:
            est.append(p)
    known = (*CORE_PARAMETERS, *INPUT_SCALES)
    shared = list(est) + [p for p in config.start if p not in est and p not in per_man and (
        p in known or (p.startswith("tau_") and p[4:] in outputs))]
    # parameters the outputs need are shared and held at their start unless estimated
    covered = set(shared) | set(per_man) | {band_of(q)[0] for q in shared if band_of(q)}
    for p in CORE_PARAMETERS:
        need = NEEDS.get(p)
        if (p not in covered and need and set(need.split("|")) & set(outputs)
                and not p.startswith("tau_") and p not in VANE_INSTALLATION):
            shared.append(p)
    return shared, est, per_man


def calibrate(maneuvers, config: CalibrationConfig,
              progress: Callable[[dict], None] | None = None) -> CalibrationResult:
    """Calibrate the probe (or vanes) from several maneuvers by the output error method.

    Parameters
    ----------
    maneuvers : mapping of str to mapping, or sequence of mappings
        Per maneuver, its channels: contract names to 1-D arrays [SI], ``t`` [s] included;
        at least ``ax, ay, az, p, q, r``, ``vtas`` (or GPS velocities), ``pdyn`` with
        ``pda``/``pdb``. A sequence is named ``m0, m1, ...``.
    config : CalibrationConfig
    progress : callable, optional
        Called after every Gauss-Newton iteration with ``iteration``, ``cost``,
        ``halvings``, ``max_step_std``.

    Returns
    -------
    CalibrationResult
        ``success=False`` with a message when the estimation did not converge or a parameter
        is not identifiable.

    Examples
    --------
    One 20 s maneuver of the kinematic synthetic generator (known truth: the paper's
    K = 0.0819 1/deg, tau_alpha = 0.13 s), the probe 8.6 m ahead of the c.g.:

    >>> import numpy as np
    >>> from flowangles.simulation.synthetic_fpr import synthetic_campaign
    >>> maneuvers, truth = synthetic_campaign(np.random.default_rng(1), n_maneuvers=1,
    ...                                       duration_s=20.0)
    >>> config = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5),
    ...                            imu_position_m=(0.0, 0.0, 0.0))
    >>> result = calibrate(maneuvers, config)
    >>> result.success, f"{result.value('K_alpha'):.4f}"
    (True, '0.0819')
    >>> bool(abs(result.value("K_alpha") - truth["K_alpha"]) < 4 * result.std("K_alpha"))
    True
    >>> f"{result.value('tau_alpha'):.3f} s"
    '0.130 s'
    """
    if not isinstance(config, CalibrationConfig):
        raise ValueError(f"config must be a CalibrationConfig, got {type(config).__name__}")
    if isinstance(maneuvers, Mapping):
        items = list(maneuvers.items())
    else:
        items = [(f"m{i}", m) for i, m in enumerate(maneuvers)]
    if not items:
        raise ValueError("maneuvers must hold at least one maneuver, got none")
    probe = vector3("probe_position_m", config.probe_position_m)
    imu = vector3("imu_position_m", config.imu_position_m)
    gps = None if config.gps_antenna_m is None else vector3("gps_antenna_m", config.gps_antenna_m)
    recorded = set().union(*(set(m) for _, m in items))
    vane, outputs = select_outputs(recorded, config.outputs, gps is not None)
    estimate = tuple(config.estimate) if config.estimate is not None else default_model(
        vane, outputs)
    check_estimate(estimate, outputs, config.mach_bands)
    needed = list(INPUTS) + (["pdyn"] if {"pda", "pdb"} & set(outputs) else [])
    checked = [(n, check_maneuver(n, m, needed, config.min_duration_s)) for n, m in items]
    checked = [(n, corrected_channels(n, m, config)) for n, m in checked]
    for c in outputs:
        if not any(c in m for _, m in checked):
            raise ValueError(f"outputs: channel {c!r} is recorded in no maneuver")
    mach = [mach_of(n, m, required=config.mach_bands is not None) for n, m in checked]
    bands = None
    if config.mach_bands is not None:
        edges = np.asarray(config.mach_bands, dtype=float)
        bands = [np.searchsorted(edges, mm, side="right") for mm in mach]
    shared, est, per_man = _shared_names(estimate, config, outputs, config.mach_bands)
    _check_bands(est, bands, checked, config.mach_bands)
    start = {"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg,
             **dict(config.start)}
    for p in shared:
        b = band_of(p)
        if b is not None and p not in start:
            start[p] = start[b[0]]
    model = FprModel(checked, outputs, shared, start, probe, imu, gps, config.still_air,
                     config.delay_method, config.delay_margin_s, config.pdyn_smoothing_s,
                     mach_bands=bands, local_biases=per_man, conventions=config.conventions,
                     vane_position_m=None if config.vane_position_m is None else
                     vector3("vane_position_m", config.vane_position_m))
    free = model.free_default.copy()
    lo, hi = np.full(len(model.names), -np.inf), np.full(len(model.names), np.inf)
    for i, p in enumerate(shared):
        free[i] = p in est
        for prefix, (a, b) in _DEFAULT_BOUNDS.items():
            if p.startswith(prefix):
                lo[i], hi[i] = a, b
        if p.startswith("tau_"):   # a delay reaches no further than the unfitted margin
            m = config.delay_margin_s
            lo[i], hi[i] = max(lo[i], -m), min(hi[i], m)
        key = p if p in config.bounds else (band_of(p) or (None,))[0]
        if key in config.bounds:
            lo[i], hi[i] = (float(x) for x in config.bounds[key])
    for i, p in enumerate(shared):
        if p.startswith("tau_") and max(abs(lo[i]), abs(hi[i])) > config.delay_margin_s:
            raise ValueError(f"bounds of {p!r} ({lo[i]:g}, {hi[i]:g}) s reach beyond "
                             f"delay_margin_s={config.delay_margin_s:g} s")
    theta0 = np.clip(model.theta0, lo, hi)
    _hold_initial(model, dict(checked), config.hold_initial, theta0, free)
    imu_noise, noise_model = None, None
    if config.colored and config.input_noise:
        imu_noise = {**_imu_noise_levels(model), **_check_noise(config.imu_noise)}
        sigma = np.array([imu_noise[c] for c in INPUTS])

        def noise_model(th, jac, w, fr):
            return input_noise_middle(model, th, jac, w, fr, sigma)

    est_result = estimate_output_error(model, model.z, theta0, names=model.names, free=free,
                                       bounds=(lo, hi), colored=config.colored,
                                       max_iter=config.max_iter, callback=progress,
                                       input_noise=noise_model)
    std = {p: float(est_result.std[model.names.index(p)]) for p in est}
    return CalibrationResult(
        observability=observability(outputs, est, std),
        estimation=est_result, estimated=tuple(est), maneuver_names=model.maneuver_names,
        outputs=outputs, t=model.t, segments=model.segments, measured=model.z,
        manufacturer={"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg},
        mach=np.concatenate(mach), reconstructed=model.reconstructed(est_result.params),
        per_maneuver=tuple(per_man),
        mach_bands=None if config.mach_bands is None else tuple(config.mach_bands),
        imu_noise=imu_noise)


def corrected_channels(name: str, ch: dict, config: CalibrationConfig) -> dict:
    """The channels of maneuver `name` with the air data corrections `config` asks for:
    ``pdyn`` for the noseboom position error (:func:`correct_pdyn`), ``h`` and ``vtas`` (with
    ``pst``, ``mach``) to the c.g. for the basic system's position error, its ports' position
    and the temperature (:func:`correct_static`). Unchanged without them."""
    return AirDataCorrections(config.pst_nb_position_error, config.pst_position_error,
                              config.static_port_position_m,
                              config.geometric_height).apply(name, ch)


def _hold_initial(model: FprModel, maneuvers: Mapping, hold: Mapping, theta0: np.ndarray,
                  free: np.ndarray) -> None:
    """Hold initial conditions of maneuvers (``u0`` ... ``h0``) at given values, or at the
    first recorded sample (None) for the attitude and height (the start guess for u0, v0,
    w0); `theta0` and `free` are changed in place."""
    for name, states in dict(hold).items():
        if name not in model.maneuver_names:
            raise ValueError(f"hold_initial: no maneuver {name!r} (maneuvers: "
                             f"{', '.join(model.maneuver_names)})")
        for state, value in dict(states).items():
            if state not in STATE_PARAMETERS:
                raise ValueError(f"hold_initial[{name!r}]: unknown initial condition "
                                 f"{state!r} (known: {', '.join(STATE_PARAMETERS)})")
            i = model.names.index(f"{state}[{name}]")
            if value is None and state[:-1] in maneuvers[name] and state not in ("u0", "v0",
                                                                                  "w0"):
                value = float(np.asarray(maneuvers[name][state[:-1]], float)[0])
            if value is not None:
                if not np.isfinite(value):
                    raise ValueError(f"hold_initial[{name!r}][{state!r}] must be finite, got "
                                     f"{value!r}")
                theta0[i] = float(value)
            free[i] = False


def _imu_noise_levels(model: FprModel) -> dict[str, float]:
    """White-noise standard deviations of ``ax, ay, az`` [m/s^2] and ``p, q, r`` [rad/s]:
    their power between 60 % and 100 % of the Nyquist frequency, pooled over the maneuvers
    where it is that of the quietest (``pool="clean"`` of
    :func:`~flowangles.estimation.residual_colour.white_noise_levels`): at 10 Hz that band
    holds the motion of a dynamic maneuver (its vertical acceleration as much as the
    accelerometer's own noise), which made every input-noise std about 1.4 times too large
    (issue 14)."""
    x = np.concatenate([model.a_imu, model.omega_m], axis=1)
    sig = white_noise_levels(x, model.segments, pool="clean")
    return dict(zip(INPUTS, map(float, sig), strict=True))


def _check_noise(noise) -> dict:
    if noise is None:
        return {}
    bad = {k: v for k, v in dict(noise).items() if k not in INPUTS or not (
        isinstance(v, (int, float)) and np.isfinite(v) and v >= 0)}
    if bad:
        raise ValueError(f"imu_noise must map {INPUTS} to standard deviations >= 0, got {bad}")
    return {k: float(v) for k, v in dict(noise).items()}


def _check_bands(est, bands, checked, edges) -> None:
    """Every Mach band of an estimated K must hold samples of its pressure channel."""
    if bands is None:
        return
    for p in est:
        b = band_of(p)
        if b is None:
            continue
        channel = "pda" if b[0] == "K_alpha" else "pdb"
        count = sum(int(np.sum(bb == b[1])) for bb, (_, m) in zip(bands, checked, strict=True)
                    if channel in m)
        if count < 50:
            lo = "0" if b[1] == 0 else f"{edges[b[1] - 1]:g}"
            hi = "" if b[1] == len(edges) else f"{edges[b[1]]:g}"
            raise ValueError(f"mach_bands: band {b[1] + 1} (Mach {lo} to {hi or 'above'}) "
                             f"holds {count} samples of {channel!r}, too few for {p}; choose "
                             "band edges within the Mach range flown")
