"""The wind-box filter takes its noise from the data: a wind box of the 6-DOF simulator at
settings far from the filter's defaults (GPS at every sample and without gps_time, GPS and
pressure noise 2-2.4 times ours, attitude noise 2 times), read with the defaults."""

import numpy as np
import pytest

from flowangles.simulation.campaign_program import default_campaign
from flowangles.simulation.config import SimulationConfig
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import build_campaign
from flowangles.windbox.calibration import WindboxConfig, WindboxManeuver, calibrate_windbox
from flowangles.windbox.noise import gps_noise_em

EFF = SensorEffects(tau_alpha=0.0, tau_beta=0.0, tau_q=0.0, gps_rate=25.0,
                    noise_gps_position=1.2, noise_gps_velocity=0.12, noise_pda=6.0,
                    noise_pdb=6.0, noise_pdyn=4.0, noise_attitude=1e-3)


@pytest.fixture(scope="module")
def box():
    cfg = SimulationConfig(seed=41, effects=EFF, windbox_rate_hz=25.0, small=True)
    specs = [s for s in default_campaign(cfg) if s.kind == "windbox"]
    m = build_campaign(cfg, specs).maneuvers[0]
    ch = {k: v for k, v in m.channels.items() if k != "gps_time"}
    truth = m.truth
    return ch, truth, cfg


def test_noise_estimated_from_the_data(box):
    ch, _, cfg = box
    eff = cfg.effects
    wcfg = WindboxConfig(gps_antenna_m=eff.declared("gps"), probe_position_m=eff.declared("probe"),
                         start={"bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb})
    r = calibrate_windbox([WindboxManeuver("wb", ch)], wcfg).maneuvers[0]
    n = r.noise
    assert n["source"] == "data"
    assert n["gps_position"] == pytest.approx(1.2, rel=0.1)
    assert n["gps_velocity"] == pytest.approx(0.12, rel=0.25)
    assert n["pda"] == pytest.approx(6.0, rel=0.1) and n["pdb"] == pytest.approx(6.0, rel=0.1)
    assert n["attitude"] == pytest.approx(1e-3, rel=0.15)
    assert r.nis_statistics["consistent"], r.nis_statistics
    assert r.whiteness["white"], r.whiteness["fraction_outside"]
    # with the defaults' noise (ours, 2x too small) the same box is inconsistent
    fixed = calibrate_windbox([WindboxManeuver("wb", ch)],
                              WindboxConfig(**{**wcfg.__dict__, "noise_from_data": False}))
    assert fixed.maneuvers[0].nis_statistics["mean"] > fixed.maneuvers[0].nis_statistics["upper"]


def test_em_recovers_a_known_measurement_noise():
    """The EM step on a random walk seen through noise of 0.7 (velocity part 0.2, of which 0.1
    is another noise the filter puts in R): 0.7 and 0.2 back within 5 %."""
    from flowangles.windbox.kalman import kalman_filter, rts_smooth

    rng = np.random.default_rng(3)
    k, n = 2000, 2
    F = np.broadcast_to(np.eye(n), (k - 1, n, n)).copy()
    Q = np.broadcast_to(0.01 * np.eye(n), (k - 1, n, n)).copy()
    x = np.cumsum(rng.normal(0, 0.1, (k, n)), axis=0)
    H = np.zeros((k, 4, n))
    H[:, 0, 0] = H[:, 1, 1] = H[:, 2, 0] = H[:, 3, 1] = 1.0
    other = 0.1 ** 2
    z = np.einsum("kmn,kn->km", H, x) + np.c_[rng.normal(0, 0.7, (k, 2)),
                                              rng.normal(0, np.hypot(0.2, 0.1), (k, 2))]
    sig = (0.3, 0.3)
    for _ in range(20):
        R = np.zeros((k, 4, 4))
        R[:, [0, 1], [0, 1]] = sig[0] ** 2
        R[:, [2, 3], [2, 3]] = sig[1] ** 2 + other
        fr = kalman_filter(np.zeros(n), np.eye(n), F, Q, z, H, R)
        xs, Ps = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
        sig = gps_noise_em(z, H, xs, Ps, R, sig, n_position=2)
    assert sig[0] == pytest.approx(0.7, rel=0.05) and sig[1] == pytest.approx(0.2, rel=0.05)


def test_no_delay_on_a_delay_free_box(box):
    """The profile on the delay-free 25 Hz box: no delay adopted for either pressure, and the
    peaks within three std of zero (the profile moved the whole record before: 0.09 s)."""
    ch, _, cfg = box
    eff = cfg.effects
    wcfg = WindboxConfig(gps_antenna_m=eff.declared("gps"), probe_position_m=eff.declared("probe"),
                         start={"bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb},
                         delay_grid=(-0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3))
    r = calibrate_windbox([WindboxManeuver("wb", ch)], wcfg).maneuvers[0]
    assert (r.tau_alpha, r.tau_beta) == (0.0, 0.0)
    for p in r.profiles:
        assert not p.significant and abs(p.tau_best) < 3 * p.tau_std, p


def test_em_gps_noise_far_below_the_other_noise_stays_a_number():
    """GPS velocity noise 0.0005 m/s under 0.0024 m/s of the inputs' noise (the wind box at
    0.01x noise): the smoothed residuals can sum below the other noise the EM step subtracts.
    The level stays positive and finite (it was the square root of a negative number, NaN
    airspeed the pass after, issue 14)."""
    rng = np.random.default_rng(5)
    k, n = 500, 3
    H = np.zeros((k, 6, n))
    H[:, :3, :] = H[:, 3:, :] = np.eye(3)
    other = 0.0024 ** 2
    z = rng.normal(0.0, 1e-4, (k, 6))             # residuals smaller than the other noise
    R = np.zeros((k, 6, 6))
    R[:, [0, 1, 2], [0, 1, 2]] = 0.005 ** 2
    R[:, [3, 4, 5], [3, 4, 5]] = 0.0005 ** 2 + other
    xs, Ps = np.zeros((k, n)), np.broadcast_to(1e-10 * np.eye(n), (k, n, n))
    pos, vel = gps_noise_em(z, H, xs, Ps, R, (0.005, 0.0005))
    assert np.isfinite(pos) and pos > 0 and np.isfinite(vel) and vel > 0
    # the floor: a tenth of the level of the residuals and spread themselves
    assert vel == pytest.approx(0.1 * np.sqrt(np.mean(z[:, 3:] ** 2) + 1e-10), rel=1e-6)


def test_a_collapsed_noise_estimate_gives_a_status_not_nan(monkeypatch):
    """An EM step that returns no number (NaN) stops the passes at the last good one: finite
    estimates, success False and a message that says why (NaN airspeed before)."""
    from windbox_fixture import synthetic_windbox

    import flowangles.windbox.calibration as wbc

    ch, _, geo = synthetic_windbox(240.0, 10.0, 5.0, seed=4)
    calls = []

    def em(*args, **kw):
        calls.append(1)
        return (float("nan"), None)

    monkeypatch.setattr(wbc, "gps_noise_em", em)
    r = calibrate_windbox([WindboxManeuver("wb", ch)], WindboxConfig(**geo)).maneuvers[0]
    assert calls
    assert not r.success
    assert "not a positive number" in r.message, r.message
    assert all(np.isfinite(e.value) and np.isfinite(e.std) for e in r.estimates.values())
    assert np.all(np.isfinite(r.vtas))


def test_velocity_noise_chosen_by_the_likelihood():
    """The unmodelled velocity noise of the navigation is chosen with the drift (issue 14):
    calm air takes less than the default 1e-3 m^2/s; 2-s gusts of 0.3 m/s (velocity noise of
    about 0.4 m^2/s) keep the default, by a clear likelihood margin."""
    from windbox_fixture import synthetic_windbox

    from flowangles.windbox.calibration import VELOCITY_PSD_SCALES

    calm, _, geo = synthetic_windbox(240.0, 10.0, 2.0, seed=4)
    gusty, _, _ = synthetic_windbox(240.0, 10.0, 2.0, seed=4, gust_std=0.3)
    rc = calibrate_windbox([calm], WindboxConfig(**geo)).maneuvers[0]
    rg = calibrate_windbox([gusty], WindboxConfig(**geo)).maneuvers[0]
    default = WindboxConfig().velocity_psd
    assert rc.noise["velocity_psd"] < default
    assert rg.noise["velocity_psd"] == default
    ll = rg.noise["velocity_psd_loglik"]
    assert set(ll) == {f"{g:g}" for g in VELOCITY_PSD_SCALES}
    assert ll["1"] > ll["0.1"] + 20
    declared = calibrate_windbox([calm], WindboxConfig(**geo, noise_from_data=False))
    assert declared.maneuvers[0].noise["velocity_psd"] == default
