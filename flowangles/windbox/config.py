"""The options of the wind-box calibration and their check.

:class:`WindboxConfig` (the options of :func:`flowangles.windbox.calibration.calibrate_windbox`),
:class:`WindboxManeuver` (one wind box's channels), :data:`DEFAULT_STATE_NOISE` (the error
states' initial and Gauss-Markov standard deviations, paper Fig. 14's filter) and
:func:`filter_setup` (a configuration checked, as the filter's :class:`FilterSetup`).
Re-exported by :mod:`flowangles.windbox.calibration`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from flowangles.windbox.airdata_navigation import DEG, PAPER_STATES, STATE_NAMES

__all__ = ["DEFAULT_STATE_NOISE", "FilterSetup", "WindboxConfig", "WindboxManeuver",
           "filter_setup"]

_NAMES = STATE_NAMES[3:]

#: Per state: (initial standard deviation, Gauss-Markov standard deviation, correlation time [s]),
#: in the units of ``STATE_UNITS``. Over a 700 s box (T/tau = 0.19) the Gauss-Markov drive lets
#: the horizontal wind wander by about 0.12 m/s, the vertical wind by 0.03 m/s, the INS attitude
#: errors by 0.01 deg (heading 0.03 deg); the coefficients are nearly constant.
DEFAULT_STATE_NOISE = {
    "wind_n": (20.0, 0.2, 3600.0), "wind_e": (20.0, 0.2, 3600.0), "wind_d": (2.0, 0.05, 3600.0),
    "C_A0": (2.0, 0.01, 3600.0), "C_A1": (2.0, 0.01, 3600.0),
    "C_B0": (2.0, 0.01, 3600.0), "C_B1": (2.0, 0.01, 3600.0),
    "C_p0": (300.0, 3.0, 3600.0), "C_p1": (0.05, 0.0005, 3600.0),
    "bias_pda": (300.0, 1.0, 3600.0), "bias_pdb": (300.0, 1.0, 3600.0),
    "bias_phi": (0.05 * DEG, 0.02 * DEG, 3600.0), "bias_theta": (0.05 * DEG, 0.02 * DEG, 3600.0),
    "bias_psi": (0.2 * DEG, 0.05 * DEG, 3600.0),
    "antenna_x": (0.1, 0.01, 3600.0), "antenna_y": (0.1, 0.01, 3600.0),
    "antenna_z": (0.1, 0.01, 3600.0),
}


@dataclass(frozen=True)
class WindboxConfig:
    """Options of :func:`calibrate_windbox` (SI units unless the name says otherwise).

    Start values: C_A1 = 1 / ``k_alpha_per_deg``, C_B1 = 1 / ``k_beta_per_deg`` (the
    manufacturer's K), zero for the rest unless given in ``start`` (state name -> value; for
    ``bias_pda``/``bias_pdb`` the value they are held at unless ``estimate_pressure_biases``).
    ``state_noise`` overrides entries of :data:`DEFAULT_STATE_NOISE`. ``sigma_*`` are the white
    noise standard deviations of the recorded inputs and of GPS; ``velocity_psd`` [m^2/s] is the
    spectral density of unmodelled velocity errors of the air-data navigation. ``tau_alpha``,
    ``tau_beta`` [s] are fixed delays of ``pda``/``pdb``; ``delay_grid`` [s] asks for the
    likelihood profile (and adopts its peak when significant at ``confidence_delay``; the
    grid must span 0). The feedback stops when the
    last correction (or the next one, at its rate of decrease) is below ``tolerance`` standard
    deviations, or after ``max_passes``. With
    ``noise_from_data`` (the default) the ``sigma_*`` values are only start values: the inputs'
    noise is taken from each channel's own white-noise floor and the GPS noise is estimated by
    EM with the smoother (:mod:`flowangles.windbox.noise`), and the Gauss-Markov drives of
    the states and ``velocity_psd`` are scaled by the pair of factors of :data:`DRIFT_SCALES`
    and :data:`VELOCITY_PSD_SCALES` with the largest likelihood; all are reported per wind
    box. ``gps_step_hz``: with GPS at (nearly) every sample the
    filter steps at about this rate, each step's GPS measurement the average of its fixes
    (:func:`flowangles.windbox.error_state.average_blocks`; None: a step at every fix).
    ``pst_position_error`` (``c0, c1, c2`` of the basic system's ``dp(V)``, ``flyby static``'s
    ``basic`` fit) and ``static_port_position_m`` (the basic ports from the c.g., body axes):
    given, the recorded ``pst`` (and ``h``, ``vtas``) are corrected to the c.g.'s free stream
    before the Mach number of Eq. 11 is taken from it
    (:func:`flowangles.model.maneuver_channels.correct_static`): the ports' hydrostatic offset
    changes with the attitude and is no line in pdyn, which Eq. 11 is (issue 14: C_p RMS z
    1.37/1.50 at 0.3x noise without it).
    """

    k_alpha_per_deg: float = 0.079
    k_beta_per_deg: float = 0.079
    gps_antenna_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    probe_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sigma_gps_m: float = 0.5
    sigma_gps_velocity_mps: float = 0.05
    use_gps_velocity: bool = True
    sigma_pda_pa: float = 3.0
    sigma_pdb_pa: float = 3.0
    sigma_pdyn_pa: float = 2.0
    sigma_vtas_mps: float = 0.1
    sigma_oat_k: float = 0.1
    sigma_attitude_rad: float = 5e-4
    velocity_psd: float = 1e-3
    initial_position_std_m: float = 10.0
    state_noise: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)
    estimate_pressure_biases: bool = False
    tau_alpha: float = 0.0
    tau_beta: float = 0.0
    delay_grid: tuple[float, ...] | None = None
    max_passes: int = 12
    tolerance: float = 0.05
    min_heading_change_deg: float = 80.0
    confidence: float = 0.95
    confidence_delay: float = 0.999
    whiteness_lags: int = 20
    noise_from_data: bool = True
    gps_step_hz: float | None = 5.0
    pst_position_error: tuple[float, float, float] | None = None
    static_port_position_m: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class WindboxManeuver:
    """One wind box: its name and its channels (contract names, SI units)."""

    name: str
    channels: Mapping[str, np.ndarray]


def filter_setup(cfg: WindboxConfig) -> FilterSetup:
    """`cfg` checked, as the error-state filter's start values, state noise and input noise.

    Raises
    ------
    ValueError
        For a bad value of `cfg`, named by its field.
    """
    for nm in ("k_alpha_per_deg", "k_beta_per_deg", "sigma_gps_m", "sigma_gps_velocity_mps",
               "initial_position_std_m"):
        v = getattr(cfg, nm)
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"config.{nm} must be positive, got {v!r}")
    for nm in ("sigma_pda_pa", "sigma_pdb_pa", "sigma_pdyn_pa", "sigma_vtas_mps", "sigma_oat_k",
               "sigma_attitude_rad", "velocity_psd", "tolerance", "min_heading_change_deg"):
        v = getattr(cfg, nm)
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"config.{nm} must be >= 0, got {v!r}")
    for nm in ("max_passes", "whiteness_lags"):
        v = getattr(cfg, nm)
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise ValueError(f"config.{nm} must be a positive integer, got {v!r}")
    for nm in ("use_gps_velocity", "estimate_pressure_biases", "noise_from_data"):
        if not isinstance(getattr(cfg, nm), bool):
            raise ValueError(f"config.{nm} must be True or False, got {getattr(cfg, nm)!r}")
    g = cfg.gps_step_hz
    if g is not None and not (isinstance(g, int | float) and not isinstance(g, bool)
                              and np.isfinite(g) and g > 0):
        raise ValueError(f"config.gps_step_hz must be a positive rate [Hz] or None, got {g!r}")
    for nm in ("confidence", "confidence_delay"):
        if not 0 < getattr(cfg, nm) < 1:
            raise ValueError(f"config.{nm} must be in (0, 1), got {getattr(cfg, nm)!r}")
    noise = dict(DEFAULT_STATE_NOISE)
    for k, v in cfg.state_noise.items():
        if k not in noise:
            raise ValueError(f"config.state_noise: unknown state {k!r}; known: {list(noise)}")
        v = tuple(float(x) for x in v)
        if len(v) != 3 or not (v[0] > 0 and v[1] >= 0 and v[2] > 0) or np.isnan(v).any():
            raise ValueError(f"config.state_noise[{k!r}] must be (initial std > 0, "
                             f"Gauss-Markov std >= 0, correlation time > 0), got {v!r}")
        noise[k] = v
    start = {n: 0.0 for n in _NAMES}
    start["C_A1"], start["C_B1"] = 1.0 / cfg.k_alpha_per_deg, 1.0 / cfg.k_beta_per_deg
    for k, v in cfg.start.items():
        if k not in start or not np.isfinite(v):
            raise ValueError(f"config.start: {k!r}={v!r}; expected a finite value of one of "
                             f"{list(start)}")
        start[k] = float(v)
    if cfg.delay_grid is not None:
        g = np.asarray(cfg.delay_grid, dtype=float)
        if (g.ndim != 1 or g.size < 4 or np.any(np.diff(g) <= 0) or not np.all(np.isfinite(g))
                or not g[0] <= 0.0 <= g[-1] or np.max(np.abs(g)) > 5.0):
            raise ValueError(f"config.delay_grid must be >= 4 increasing delays [s] within "
                             f"+-5 s that span 0, got {cfg.delay_grid!r}")
    for nm in ("tau_alpha", "tau_beta"):
        v = getattr(cfg, nm)
        if not (np.isfinite(v) and abs(v) <= 5.0):
            raise ValueError(f"config.{nm} must be a finite delay within +-5 s, got {v!r}")
    arr = np.array([noise[n] for n in _NAMES])
    active = np.array([i for i, n in enumerate(STATE_NAMES)
                       if i in PAPER_STATES or cfg.estimate_pressure_biases])
    sig_in = np.array([cfg.sigma_pda_pa, cfg.sigma_pdb_pa, cfg.sigma_pdyn_pa, cfg.sigma_vtas_mps,
                       cfg.sigma_oat_k] + [cfg.sigma_attitude_rad] * 3)
    return FilterSetup(np.array([start[n] for n in _NAMES]), arr[:, 0], arr[:, 1], arr[:, 2],
                       active, sig_in, velocity_psd=float(cfg.velocity_psd))


@dataclass(frozen=True)
class FilterSetup:
    """The error-state filter's settings from a checked :class:`WindboxConfig`."""

    start: np.ndarray        # (17,) start values of theta
    init_std: np.ndarray     # (17,)
    gm_std: np.ndarray       # (17,)
    tau: np.ndarray          # (17,)
    active: np.ndarray       # indices into STATE_NAMES of the filter's states
    sigma_inputs: np.ndarray  # (8,)
    block: int = 1           # the filter steps at every block-th GPS fix
    velocity_psd: float = 1e-3  # [m^2/s] unmodelled velocity noise of the navigation
