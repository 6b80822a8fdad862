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
