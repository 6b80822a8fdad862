"""Wind-box calibration: error-state Kalman filter and RTS smoother (paper Eq. 11-12, Fig. 14).

Each wind box is analysed alone: the air-data navigation of
:mod:`flowangles.windbox.airdata_navigation` is compared with GPS, the paper's 18-state error filter
(20 states with the difference-pressure biases) and a Rauch-Tung-Striebel smoother estimate the
errors, the estimated errors are fed back into the navigation (its linearization point) and the
pass is repeated until the feedback is, or at the rate of its decrease the next one would be,
below ``tolerance`` standard deviations (an iterated, Gauss-Newton-like smoother). Estimates and
standard deviations are the smoothed values at the middle of the maneuver. Several wind boxes
are combined by information weighting of their calibration coefficients (and, as an average,
of their winds), with a chi-square test of their agreement (each box's wide prior on the
coefficients is counted in each box; against the data's information it is negligible).

Beyond the paper, Eq. 12 may carry the zero shifts of the difference pressures
(``alpha = C_A0 + C_A1 (pda - bias_pda) / pdyn``): held at ``start`` values (e.g. the output
error method's ``bias_pda``; zero by default, the paper's Eq. 12) or estimated
(``estimate_pressure_biases``). With a biased ``pda`` the paper's form makes the bias term
``-bias_pda / pdyn`` vary like 1/pdyn, which in level flight is nearly proportional to
``pda / pdyn``: C_A1 then absorbs it (about ``bias_pda / (K pdyn alpha_deg)``, several percent).

Beyond the paper (which left them out): recording delays of ``pda`` and ``pdb``, either fixed
(``tau_alpha``, ``tau_beta``) or estimated from a profile of the filter's log-likelihood over a
grid (``delay_grid``). A delay is undone in the signal alone, the white noise left in place
(:func:`flowangles.windbox.delays.advance_signal`), and every delay of the profile passes
through the gains of the solution without it (:func:`flowangles.windbox.kalman.fixed_gain_filter`);
a parabola fitted to the whole profile gives the delay and its standard deviation, and the
delay is adopted only when it is significant (:func:`flowangles.windbox.delays.delay_test`).
The profile records how C_A1 (C_B1) changes with the delay, and that sensitivity times the
delay's standard deviation is added to the coefficients' ones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy import stats

from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.model.maneuver_channels import channel_array, correct_static
from flowangles.windbox.airdata_navigation import (
    DEG,
    NP,
    STATE_NAMES,
    STATE_UNITS,
    NavInputs,
    airdata_solution,
    antenna_offset,
    navigation_inputs,
)
from flowangles.windbox.config import (
    DEFAULT_STATE_NOISE,
    FilterSetup,
    WindboxConfig,
    WindboxManeuver,
    filter_setup,
)
from flowangles.windbox.delays import advance_signal, delay_test
from flowangles.windbox.error_state import (
    ErrorStateSystem,
    GpsNoise,
    ProcessNoise,
    error_state_system,
    gps_residuals,
)
from flowangles.windbox.kalman import (
    FilterResult,
    fixed_gain_filter,
    kalman_filter,
    nis_statistics,
    rts_smooth,
    whiteness,
)
from flowangles.windbox.noise import gps_noise_em, gps_noise_start, input_noise_from_data
from flowangles.windbox.noise_factors import (
    DRIFT_SCALES,
    STD_FACTORS,
    VELOCITY_PSD_SCALES,
    gps_block,
    std_factors,
)
from flowangles.windbox.results import (
    PARAMETERS,
    DelayProfile,
    Estimate,
    ManeuverResult,
    WindboxResult,
)

__all__ = [
    "DEFAULT_STATE_NOISE",
    "DRIFT_SCALES",
    "STD_FACTORS",
    "VELOCITY_PSD_SCALES",
    "std_factors",
    "DelayProfile",
    "Estimate",
    "ManeuverResult",
    "WindboxConfig",
    "WindboxManeuver",
    "WindboxResult",
    "calibrate_windbox",
]

_NAMES = STATE_NAMES[3:]
_EUL = slice(_NAMES.index("bias_phi"), _NAMES.index("bias_psi") + 1)
_ANT = slice(_NAMES.index("antenna_x"), _NAMES.index("antenna_z") + 1)
_UNITS = dict(zip(STATE_NAMES, STATE_UNITS, strict=True))

@dataclass(frozen=True)
class _Pass:
    system: ErrorStateSystem
    filt: FilterResult
    H: np.ndarray            # measurement matrices of the active states
    xs: np.ndarray           # (K, n_active) smoothed errors
    Ps: np.ndarray
    theta: np.ndarray        # (17,) estimate (inactive entries: held values)
    cov: np.ndarray          # (17, 17), zero rows/columns for inactive states
    passes: int
    converged: bool
    gps_noise: tuple         # (sigma position [m], sigma velocity [m/s] or None) used
    F: np.ndarray            # transition matrices of the active states
    active_index: tuple      # the active states (indices into STATE_NAMES)
    problem: str = ""        # why the passes stopped early (a non-finite noise or state)


def _solve(nav: NavInputs, cfg: WindboxConfig, model: FilterSetup, theta_ref: np.ndarray,
           max_passes: int, gps_noise: tuple | None = None,
           gps_start: tuple | None = None, name: str = "") -> _Pass:
    """Iterated filter and smoother of the wind box `name`. `gps_noise` given: the GPS noise
    is held at it; otherwise it starts from `gps_start` (default the config's) and, with
    ``noise_from_data``, is re-estimated by EM in every pass (the passes then also wait for it
    to settle within 2 %). A pass whose states come out non-finite, or whose noise estimate
    is not a positive number, ends the passes at the last good one, ``problem`` saying why."""
    a = model.active
    pa = a[3:] - 3
    p0 = np.diag(np.concatenate([np.full(3, cfg.initial_position_std_m),
                                 model.init_std]) ** 2)[np.ix_(a, a)]
    em = gps_noise is None and cfg.noise_from_data
    if gps_noise is None:
        gps_noise = gps_start or (cfg.sigma_gps_m,
                                  cfg.sigma_gps_velocity_mps if cfg.use_gps_velocity else None)
    prev = last = None
    for p in range(1, max_passes + 1):
        sysm = error_state_system(nav, theta_ref, ProcessNoise(model.tau, model.gm_std,
                                                               model.sigma_inputs,
                                                               model.velocity_psd),
                                  GpsNoise(*gps_noise), block=model.block)
        cnt = np.ones(sysm.z.shape[0]) if sysm.count is None else sysm.count
        if em and p == 1 and gps_start is None:
            # start the EM at the GPS noise the measurements' second differences show
            start = gps_noise_start(sysm.z, sysm.R, gps_noise, count=cnt)
            R = sysm.R.copy()
            R[:, :3, :3] += ((start[0] ** 2 - gps_noise[0] ** 2) / cnt)[:, None, None] * np.eye(3)
            if start[1] is not None and R.shape[1] == 6:
                R[:, 3:, 3:] += ((start[1] ** 2 - gps_noise[1] ** 2) / cnt)[:, None, None] * (
                    np.eye(3))
            sysm, gps_noise = replace(sysm, R=R), start
        F = sysm.F[:, a][:, :, a]
        H = sysm.H[:, :, a]
        x0 = np.concatenate([np.zeros(3), model.start - theta_ref])[a]
        fr = kalman_filter(x0, p0, F, sysm.Q[:, a][:, :, a], sysm.z, H, sysm.R)
        xs, Ps = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
        if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(Ps))):
            why = (f"the filter's states became non-finite in pass {p} (GPS noise "
                   f"{gps_noise[0]:.3g} m): the passes stopped")
            if last is None:
                raise ValueError(f"wind box {name!r}: {why} at the first; the data or "
                                 "the noise settings are unusable")
            return replace(last, converged=False, problem=why)
        mid = xs.shape[0] // 2
        d, cov = np.zeros(NP), np.zeros((NP, NP))
        d[pa], cov[np.ix_(pa, pa)] = xs[mid, 3:], Ps[mid, 3:, 3:]
        corr = float(np.max(np.abs(xs[mid, 3:]) / np.sqrt(np.diag(Ps[mid, 3:, 3:]))))
        # converging linearly at the rate corr / prev, the next correction would be
        # corr^2 / prev: the estimate with this correction is already that close
        done = corr <= cfg.tolerance or (prev is not None and corr < prev
                                         and corr * corr / prev <= cfg.tolerance)
        prev = corr
        if em:
            new = gps_noise_em(sysm.z, H, xs, Ps, sysm.R, gps_noise, count=cnt)
            new = (new[0], gps_noise[1] if new[1] is None or gps_noise[1] is None else new[1])
            if not all(v is None or (np.isfinite(v) and v > 0) for v in new):
                # an estimate collapsed (0 or NaN): keep the last one and say so
                why = (f"the GPS noise estimate {new} of pass {p} is not a positive number; "
                       f"kept {gps_noise}")
                return _Pass(sysm, fr, H, xs, Ps, theta_ref + d, cov, p, False, gps_noise, F,
                             tuple(int(i) for i in a), why)
            change = max(abs(n / o - 1.0) for n, o in zip(new, gps_noise, strict=True)
                         if o is not None and n is not None)
            done = done and change < 0.02
            if not done and p < max_passes:
                gps_noise = new
        last = _Pass(sysm, fr, H, xs, Ps, theta_ref + d, cov, p, done, gps_noise, F,
                     tuple(int(i) for i in a))
        if done or p == max_passes:
            return last
        theta_ref = theta_ref + d
    raise AssertionError("unreachable")  # pragma: no cover


def _navigation(ch, cfg: WindboxConfig, name: str, taus: Mapping[str, float]) -> NavInputs:
    """The navigation inputs with the delays of pda, pdb undone in their signal alone
    (:func:`flowangles.windbox.delays.advance_signal`: their noise keeps its level and its
    place, so that likelihoods at different delays compare the delay only)."""
    ch = dict(ch)
    t = np.asarray(ch["t"], dtype=float)
    for c, k in (("pda", "tau_alpha"), ("pdb", "tau_beta")):
        if taus.get(k, 0.0) and c in ch:
            ch[c] = advance_signal(t, ch[c], float(taus[k]))
    return navigation_inputs(ch, gps_antenna_m=cfg.gps_antenna_m,
                             probe_position_m=cfg.probe_position_m, name=name)


def _process_noise_scales(nav: NavInputs, cfg: WindboxConfig, model: FilterSetup, sol: _Pass
                          ) -> tuple[float, float, dict]:
    """The factors of :data:`DRIFT_SCALES` on the Gauss-Markov drives and of
    :data:`VELOCITY_PSD_SCALES` on the unmodelled velocity noise with the largest
    log-likelihood, each pair by one filter pass about the solution `sol` (at its GPS noise),
    and the log-likelihoods (keyed ``(drift, psd)``). The process noise is linear in the
    velocity noise and in the square of the drift factor, ``Q = Q_0 + g Q_v + f^2 Q_gm``
    (also over averaged blocks): two systems more give every pair's ``Q``; the transitions,
    measurements and their noise are those of `sol`."""
    a = np.array(sol.active_index)
    base = sol.system
    p0 = np.diag(np.concatenate([np.full(3, cfg.initial_position_std_m),
                                 model.init_std]) ** 2)[np.ix_(a, a)]

    def q_of(f, g):
        return error_state_system(nav, base.theta_ref, ProcessNoise(
            model.tau, f * model.gm_std, model.sigma_inputs, g * model.velocity_psd),
            GpsNoise(*sol.gps_noise), block=model.block).Q[:, a][:, :, a]

    q0, q1 = q_of(0.0, 0.0), q_of(0.0, 1.0)
    q_v, q_gm = q1 - q0, base.Q[:, a][:, :, a] - q1
    F, H = base.F[:, a][:, :, a], base.H[:, :, a]
    x0 = np.concatenate([np.zeros(3), model.start - base.theta_ref])[a]
    ll = {(DRIFT_SCALES[0], VELOCITY_PSD_SCALES[0]): sol.filt.loglik}
    for f in DRIFT_SCALES:
        for g in VELOCITY_PSD_SCALES:
            if (f, g) not in ll:
                ll[(f, g)] = kalman_filter(x0, p0, F, q0 + g * q_v + f * f * q_gm, base.z, H,
                                           base.R).loglik
    best = max(ll, key=ll.get)
    return best[0], best[1], ll


def _heading_change(psi: np.ndarray) -> float:
    return float(np.max(np.abs(np.angle(np.exp(1j * (psi - psi[0]))))) / DEG)


def _profile(channels, name, cfg, base: _Pass, which, taus, block: int = 1) -> DelayProfile:
    """Log-likelihood over the delay of one channel, the other held at `taus`; every shifted
    record goes through the gains of the `base` solution (a linear filter's gains do not
    depend on the data; the Jacobians change with the delay only to second order)."""
    grid = np.asarray(cfg.delay_grid, dtype=float)
    ref = base.system.theta_ref
    vel = base.gps_noise[1] is not None
    z = [gps_residuals(_navigation(channels, cfg, name, dict(taus, **{which: float(tau)})),
                       ref, vel, block) for tau in grid]
    a = np.array(base.active_index)
    mid = base.xs.shape[0] // 2
    ll, xs = fixed_gain_filter(base.filt, base.F, base.H, np.array(z), smooth_at=mid)
    vals = np.repeat(ref[None], grid.size, axis=0)
    vals[:, a[3:] - 3] += xs[:, 3:]
    sds = np.repeat(np.sqrt(np.diag(base.cov))[None], grid.size, axis=0)
    test = delay_test(grid, ll, cfg.confidence_delay)
    chan = "pda" if which == "tau_alpha" else "pdb"
    return DelayProfile(chan, grid, ll, vals, sds, test.tau, test.std, test.on_edge,
                        test.lr, test.significant)


def _maneuver(m: WindboxManeuver, cfg: WindboxConfig, model: FilterSetup) -> ManeuverResult:
    ch = m.channels
    taus = {"tau_alpha": float(cfg.tau_alpha), "tau_beta": float(cfg.tau_beta)}
    nav = _navigation(ch, cfg, m.name, taus)
    turn = _heading_change(nav.euler[:, 2])
    if turn < cfg.min_heading_change_deg:
        raise ValueError(f"maneuver {m.name!r}: the heading changes by only {turn:.0f} deg; a "
                         f"wind box needs turns of at least {cfg.min_heading_change_deg:.0f} deg "
                         "(90-deg legs) to separate the wind from the air-data errors")
    if cfg.noise_from_data:
        model = replace(model, sigma_inputs=input_noise_from_data(ch, model.sigma_inputs))
    model = replace(model, block=gps_block(nav, cfg.gps_step_hz))
    sol = _solve(nav, cfg, model, model.start.copy(), cfg.max_passes, name=m.name)
    drift = (1.0, 1.0, {})
    if cfg.noise_from_data:
        drift = _process_noise_scales(nav, cfg, model, sol)
        if drift[:2] != (1.0, 1.0):
            model = replace(model, gm_std=drift[0] * model.gm_std,
                            velocity_psd=drift[1] * model.velocity_psd)
            sol = _solve(nav, cfg, model, sol.theta, cfg.max_passes, gps_start=sol.gps_noise,
                         name=m.name)
    profiles: list[DelayProfile] = []
    extra_var = np.zeros(NP)
    if cfg.delay_grid is not None:
        for which in ("tau_alpha", "tau_beta"):
            prof = _profile(ch, m.name, cfg, sol, which, taus, model.block)
            profiles.append(prof)
            if not prof.significant:
                continue       # the data do not support a delay: none is adopted
            taus[which] = prof.tau_best
            if np.isfinite(prof.tau_std):
                slope = np.polyfit(prof.tau, prof.values, 1)[0]
                extra_var += (slope * prof.tau_std) ** 2
        if any(p.significant for p in profiles):
            nav = _navigation(ch, cfg, m.name, taus)
            sol = _solve(nav, cfg, model, sol.theta, cfg.max_passes, gps_start=sol.gps_noise,
                         name=m.name)
    s, fr, act = sol.system, sol.filt, model.active
    cov = sol.cov + np.diag(extra_var)
    factors = std_factors(int(np.sum(np.all(np.isfinite(nav.gps), axis=1))), nav.t.size,
                          model.block)
    f = np.ones(NP)
    for n, v in factors.items():
        f[_NAMES.index(n)] = v
    cov = cov * np.outer(f, f)
    sd = np.sqrt(np.diag(cov))
    est = {_NAMES[i - 3]: Estimate(float(sol.theta[i - 3]), float(sd[i - 3]), _UNITS[
        _NAMES[i - 3]]) for i in act[3:]}
    fixed = {n: float(v) for i, (n, v) in enumerate(zip(_NAMES, sol.theta, strict=True))
             if i + 3 not in act}

    def total(x):
        out = np.zeros((x.shape[0], NP + 3))
        out[:, act] = x
        out[:, :3] += s.position[s.index]
        out[:, 3:] += s.theta_ref
        return out

    def std(P):
        out = np.zeros((P.shape[0], NP + 3))
        out[:, act] = np.sqrt(np.diagonal(P, axis1=1, axis2=2))
        return out

    corr = np.einsum("kij,kj->ki", sol.H[:, :3], sol.xs)
    gps_rec = s.antenna + corr
    lever = nav.gps_antenna + s.theta_ref[_ANT]
    r_all = antenna_offset(nav.euler, s.theta_ref[_EUL], lever)[0]
    nav_ant = s.position + r_all + np.stack([np.interp(nav.t, s.t, corr[:, j])
                                              for j in range(3)], axis=1)
    final = airdata_solution(nav, sol.theta, jacobians=False)
    nis_st = nis_statistics(fr.nis, fr.dof, cfg.confidence)
    lags = int(min(cfg.whiteness_lags, max(1, s.t.size // 5)))
    white = whiteness(fr.innovations, fr.innovation_cov, lags, cfg.confidence)
    msg = (f"converged in {sol.passes} passes" if sol.converged else sol.problem or
           f"feedback did not settle within {sol.passes} passes (last correction above "
           f"{cfg.tolerance} std)")
    bad = sorted(n for n, e in est.items() if not (np.isfinite(e.value) and np.isfinite(e.std)))
    if bad:
        msg += f"; estimates not finite: {', '.join(bad)} (not usable)"
    if not nis_st["consistent"]:
        msg += (f"; mean NIS {nis_st['mean']:.4f} outside [{nis_st['lower']:.4f}, "
                f"{nis_st['upper']:.4f}]: noise settings do not match the data")
    if not white["white"]:
        msg += (f"; innovations not white ({100 * white['fraction_outside']:.0f} % of the "
                f"autocorrelations beyond +-{white['bound']:.3f})")
    for p in profiles:
        if p.on_edge and p.significant:
            msg += (f"; the likelihood of the {p.channel} delay peaks at the edge of the grid "
                    f"({p.tau_best:g} s): widen delay_grid")
    return ManeuverResult(
        name=m.name, estimates=est, fixed=fixed, covariance=cov, t=s.t,
        smoothed=total(sol.xs), smoothed_std=std(sol.Ps), filtered=total(fr.x_filt),
        filtered_std=std(fr.P_filt),
        gps=nav.gps[s.index], gps_reconstructed=gps_rec, innovations=fr.innovations,
        innovation_std=np.sqrt(np.diagonal(fr.innovation_cov, axis1=1, axis2=2)), nis=fr.nis,
        nis_statistics=nis_st, whiteness=white, loglik=fr.loglik, t_data=nav.t,
        alpha=final.alpha, beta=final.beta, vtas=final.vtas, velocity=final.velocity,
        nav_antenna=nav_ant, fix_index=s.index,
        tau_alpha=taus["tau_alpha"], tau_beta=taus["tau_beta"], profiles=tuple(profiles),
        heading_change_deg=turn, passes=sol.passes, success=sol.converged and not bad,
        message=msg,
        noise=dict(_noise_report(model, sol, cfg, drift), std_factors=factors))


def _noise_report(model: FilterSetup, sol: _Pass, cfg: WindboxConfig, drift) -> dict:
    sig = model.sigma_inputs
    return {"source": "data" if cfg.noise_from_data else "declared",
            "pda": float(sig[0]), "pdb": float(sig[1]), "pdyn": float(sig[2]),
            "vtas": float(sig[3]), "oat": float(sig[4]), "attitude": float(sig[5]),
            "gps_position": float(sol.gps_noise[0]),
            "gps_velocity": None if sol.gps_noise[1] is None else float(sol.gps_noise[1]),
            "drift_scale": float(drift[0]), "velocity_psd": float(model.velocity_psd),
            "drift_loglik": {f"{f:g}": float(v) for (f, g), v in drift[2].items()
                             if g == drift[1]},
            "velocity_psd_loglik": {f"{g:g}": float(v) for (f, g), v in drift[2].items()
                                    if f == drift[0]}}


def _combine(results: Sequence[ManeuverResult], names: tuple[str, ...]):
    idx = [_NAMES.index(n) for n in names]
    xs = [np.array([r.estimates[n].value for n in names]) for r in results]
    infos = [np.linalg.inv(r.covariance[np.ix_(idx, idx)]) for r in results]
    info = np.sum(infos, axis=0)
    cov = np.linalg.inv(info)
    x = cov @ np.sum([i @ v for i, v in zip(infos, xs, strict=True)], axis=0)
    chi2 = float(sum((v - x) @ i @ (v - x) for i, v in zip(infos, xs, strict=True)))
    dof = len(names) * (len(results) - 1)
    p = float(stats.chi2.sf(chi2, dof)) if dof else float("nan")
    return x, 0.5 * (cov + cov.T), {"chi2": chi2, "dof": dof, "p_value": p}


def calibrate_windbox(maneuvers: Sequence[WindboxManeuver | Mapping[str, np.ndarray]],
                      config: WindboxConfig | None = None) -> WindboxResult:
    """Calibrate the five-hole probe and the dynamic pressure from wind boxes (Eq. 11-12).

    Parameters
    ----------
    maneuvers : sequence of WindboxManeuver or of channel mappings
        The wind boxes (contract channel names, SI units; see
        :func:`flowangles.windbox.airdata_navigation.navigation_inputs`). A bare mapping (or a
        pandas DataFrame: its columns) is named ``windbox_<i>``; the channels are converted
        to float arrays once, a column that is not numbers refused naming it.
    config : WindboxConfig, optional
        Geometry, start values, noise model, delays; defaults of :class:`WindboxConfig`.

    Returns
    -------
    WindboxResult
        Combined and per-maneuver estimates with standard deviations, smoothed histories and
        innovation statistics.

    Raises
    ------
    ValueError
        For a bad configuration, a missing channel, a maneuver without GPS or without enough
        heading change to separate the wind.

    Examples
    --------
    The wind box of the small simulated campaign (known truth: K_beta = 0.0819 1/deg, a wind
    of 8 m/s from 240 deg; pda/pdb lag 0.13 s, which this configuration leaves out):

    >>> from flowangles.simulation.config import SimulationConfig
    >>> from flowangles.simulation.simulator import default_campaign, simulate_maneuvers
    >>> sim = SimulationConfig(seed=7, small=True)
    >>> [spec] = [s for s in default_campaign(sim) if s.kind == "windbox"]
    >>> [(box, _)] = simulate_maneuvers([spec], sim)
    >>> fx = sim.effects
    >>> config = WindboxConfig(gps_antenna_m=tuple(fx.declared("gps")),
    ...                        probe_position_m=tuple(fx.declared("probe")))
    >>> result = calibrate_windbox([box.channels], config)
    >>> result.success, f"K_beta = 1/C_B1 = {1 / result.parameters['C_B1'].value:.4f} 1/deg"
    (True, 'K_beta = 1/C_B1 = 0.0819 1/deg')
    >>> wind = [result.parameters[n].value for n in ("wind_n", "wind_e", "wind_d")]
    >>> bool(np.max(np.abs(np.subtract(wind, spec.wind_ned))) < 0.2)     # [m/s]
    True
    >>> print(result.message)  # doctest: +ELLIPSIS
    windbox_1: converged in 2 passes; innovations not white (32 % of the autocorrelations ...)

    (the left-out delay shows in the innovations; ``flowangles windbox`` turns this into a
    ``time_delay`` finding of ``windbox.json``, see :func:`~flowangles.windbox.read_windbox`).
    """
    cfg = WindboxConfig() if config is None else config
    if not isinstance(cfg, WindboxConfig):
        raise ValueError(f"config must be a WindboxConfig, got {type(cfg).__name__}")
    model = filter_setup(cfg)
    if (isinstance(maneuvers, Mapping | WindboxManeuver) or hasattr(maneuvers, "columns")
            or len(maneuvers) == 0):
        raise ValueError("maneuvers must be a non-empty sequence of wind boxes, got "
                         f"{type(maneuvers).__name__}")
    mans = []
    for i, m in enumerate(maneuvers):
        if isinstance(m, Mapping) or hasattr(m, "columns"):      # a dict, a pandas DataFrame
            m = WindboxManeuver(f"windbox_{i + 1}", m)
        if not isinstance(m, WindboxManeuver):
            raise ValueError(f"maneuvers[{i}] must be a WindboxManeuver or a mapping of "
                             f"channels, got {type(m).__name__}")
        ch = m.channels
        mans.append(WindboxManeuver(m.name, {str(c): channel_array(m.name, c, ch[c])
                                             for c in (ch.columns if hasattr(ch, "columns")
                                                       else ch)}))
    if cfg.pst_position_error is not None or cfg.static_port_position_m is not None:
        mans = [WindboxManeuver(m.name, correct_static(
            m.name, dict(m.channels), cfg.pst_position_error, cfg.static_port_position_m))
            for m in mans]
    with limited_blas_threads(1):     # small products: a second thread only waits
        results = tuple(_maneuver(m, cfg, model) for m in mans)
    coef = PARAMETERS[:6]
    xc, cc, cons_c = _combine(results, coef)
    xw, cw, cons_w = _combine(results, PARAMETERS[6:])
    params = {n: Estimate(float(v), float(np.sqrt(cc[i, i])), _UNITS[n])
              for i, (n, v) in enumerate(zip(coef, xc, strict=True))}
    params.update({n: Estimate(float(v), float(np.sqrt(cw[i, i])), _UNITS[n])
                   for i, (n, v) in enumerate(zip(PARAMETERS[6:], xw, strict=True))})
    ka = Estimate(1.0 / xc[1], float(np.sqrt(cc[1, 1])) / xc[1] ** 2, "1/deg")
    kb = Estimate(1.0 / xc[3], float(np.sqrt(cc[3, 3])) / xc[3] ** 2, "1/deg")
    ok = all(r.success for r in results)
    msgs = [f"{r.name}: {r.message}" for r in results]
    if len(results) > 1 and cons_c["p_value"] < 1.0 - cfg.confidence:
        msgs.append(f"the wind boxes disagree on the coefficients (chi2 {cons_c['chi2']:.1f} "
                    f"for {cons_c['dof']} dof)")
    return WindboxResult(params, cc, results, {"coefficients": cons_c, "wind": cons_w}, ka, kb,
                         ok, "; ".join(msgs))
