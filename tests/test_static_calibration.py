"""Static position error from synthetic flyby passes with a hidden quadratic error."""

import numpy as np
import pytest

from flyby.simulation.synthetic_passes import PhotoBursts, synthetic_flyby_passes
from flyby.simulation.synthetic_passes import quadratic as dp
from flyby.static.flyby_passes import (
    PassPoint,
    PassWindow,
    PhotoHeight,
    RunwayAtmosphere,
    StaticSources,
    build_pass_points,
    group_passes,
    reduce_log,
)
from flyby.static.static_calibration import calibrate_static

KT = 1852 / 3600
ELEV, QNH, T0 = 83.0, 101200.0, 291.15
ATM = RunwayAtmosphere(ELEV, QNH, T0)
NB = np.array([15.0, -0.6, 0.011])     # hidden noseboom error dp(V) [Pa]
BASIC = np.array([1.0, 0.0, 0.0001])   # small basic-system error [Pa]


def synthetic_campaign(rng, rate=20.0):
    return synthetic_flyby_passes(rng, noseboom=NB, basic=BASIC, atmosphere=ATM, rate=rate)


def test_fit_recovers_hidden_errors():
    rng = np.random.default_rng(11)
    photos, log = synthetic_campaign(rng)
    points = build_pass_points(photos, log, ATM)
    assert len(points) == 16 and all(p.status == "ok" for p in points)
    cal = calibrate_static(points)
    v = np.linspace(120, 240, 40) * KT
    assert np.max(np.abs(cal.speed_fits["noseboom"].predict(v) - dp(NB, v))) < 5.0
    assert np.max(np.abs(cal.speed_fits["basic"].predict(v) - dp(BASIC, v))) < 3.0
    assert cal.verdicts["noseboom"].needs_correction
    assert not cal.verdicts["basic"].needs_correction
    assert cal.verdicts["basic"].within_tolerance
    assert set(cal.by_flaps) == {14.0, 5.0, 1.0, -6.0}
    js = cal.to_json()
    assert js["noseboom"]["speed"] == "vcas" and js["noseboom"]["unit"] == "Pa"
    assert len(js["noseboom"]["coefficients"]) == 3
    assert np.array(js["noseboom"]["covariance"]).shape == (3, 3)
    assert {"file", "time", "vcas", "p_ref", "dp_noseboom", "dp_basic"} <= set(js["points"][0])
    assert "noseboom_mach" in js


def test_bands_cover_truth_over_seeds():
    hits, n = 0, 0
    v = np.array([130, 180, 230]) * KT
    for seed in range(40):
        photos, log = synthetic_campaign(np.random.default_rng(100 + seed), rate=5.0)
        cal = calibrate_static(build_pass_points(photos, log, ATM), outlier_threshold=None)
        lo, hi = cal.speed_fits["noseboom"].confidence_band(v)
        hits += np.sum((lo <= dp(NB, v)) & (dp(NB, v) <= hi))
        n += v.size
    # 95 % band; 120 trials (binomial std 2 %); the full proof over many seeds is the benchmark.
    assert 0.88 <= hits / n <= 1.0


def test_pass_outside_log_and_missing_heights_are_flagged():
    rng = np.random.default_rng(12)
    photos, log = synthetic_campaign(rng)
    photos.append(PhotoHeight("late.png", "east", log["t"][-1] + 500.0, 45.0, 0.3))
    for i in range(6):  # the three photos of each camera of pass 1
        photos[i] = PhotoHeight(photos[i].file, photos[i].camera, photos[i].time, np.nan,
                                np.nan, "aircraft not found" if i < 3 else "too few lights (2)")
    points = build_pass_points(photos, log, ATM)
    assert "outside the flight log" in points[-1].status
    assert points[0].status.startswith("no height from any photo")
    assert "aircraft not found" in points[0].status
    cal = calibrate_static(points)
    assert len(cal.fit_points) == 15


def test_too_few_passes_is_an_error():
    rng = np.random.default_rng(13)
    photos, log = synthetic_campaign(rng)
    points = build_pass_points(photos[:18], log, ATM)
    with pytest.raises(ValueError, match="only 3 flyby passes"):
        calibrate_static(points)


def test_grouping_and_reduction():
    np.testing.assert_array_equal(group_passes([5.0, 0.0, 1.0, 30.0, 31.0]), [0, 0, 0, 1, 1])
    t = np.linspace(0, 10, 101)
    assert reduce_log(t, 2 * t, 2.0, 4.0) == pytest.approx(6.0)
    assert reduce_log(t, 2 * t, 2.0, 4.0, "interp") == pytest.approx(6.0)
    assert np.isnan(reduce_log(t, t, 9.0, 11.0))
    with pytest.raises(ValueError, match="method must be"):
        reduce_log(t, t, 2.0, 4.0, "median")
    with pytest.raises(ValueError, match="window must be"):
        build_pass_points([], {"t": t}, ATM, window=PassWindow(-1.0))


def test_figures_draw(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import flyby.static.plots as plotting

    rng = np.random.default_rng(14)
    photos, log = synthetic_campaign(rng)
    cal = calibrate_static(build_pass_points(photos, log, ATM))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    assert len(plotting.plot_heights_by_source(cal, axes[0])) >= 3
    assert len(plotting.plot_static_pressures(cal, axes[1])) == 3
    assert len(plotting.plot_position_error(cal, "noseboom", axes[2])) >= 4
    fig.savefig(tmp_path / "f.png")
    plt.close(fig)
    assert (tmp_path / "f.png").stat().st_size > 10000


def test_source_positions_need_the_pitch_attitude():
    photos, log = synthetic_campaign(np.random.default_rng(15))
    with pytest.raises(ValueError, match="no 'theta'"):
        build_pass_points(photos, log, ATM,
                          sources=StaticSources(basic_m=[2.4, 0.0, 0.1]))
    # Level flight: a source 1 m above the reference point reads rho g (1 m) less.
    log = {**log, "theta": np.zeros_like(log["t"]), "phi": np.zeros_like(log["t"])}
    up = build_pass_points(photos, log, ATM,
                           sources=StaticSources(noseboom_m=[8.0, 0.0, -1.0]))
    flat = build_pass_points(photos, log, ATM)
    assert up[0].p_ref_noseboom - flat[0].p_ref_noseboom == pytest.approx(-11.9, abs=0.2)
    assert up[0].p_ref_basic == flat[0].p_ref_basic


def test_flap_dependent_error_is_a_finding():
    rng = np.random.default_rng(16)
    photos, log = synthetic_campaign(rng)
    clean = calibrate_static(build_pass_points(photos, log, ATM))
    assert clean.findings == () and clean.to_json()["findings"] == []
    # 25 Pa more on the noseboom with flaps 14: a flap-dependent position error.
    log = dict(log)
    log["pst_nb"] = log["pst_nb"] + np.where(log["flaps"] == 14.0, 25.0, 0.0)
    cal = calibrate_static(build_pass_points(photos, log, ATM))
    (f,) = [f for f in cal.findings if f.channel == "pst_nb"]
    assert f.effect == "flap_dependence" and f.details["flaps_deg"] == 14.0
    assert f.details["p_value"] < 0.01 and abs(f.value) > 10.0
    assert "flap" in f.explanation
    (g,) = [g for g in cal.to_json()["findings"] if g["channel"] == "pst_nb"]
    assert g["offsets_by_flaps"] == f.details["offsets_by_flaps"] and g["unit"] == "Pa"


def test_extra_std_recovers_a_known_scatter_and_none_where_the_stated_std_hold():
    from flyby.static.static_calibration import extra_std

    rng = np.random.default_rng(4)
    v = rng.uniform(60, 125, 400)
    sigma = rng.uniform(1.0, 3.0, v.size)
    clean = dp(NB, v) + rng.normal(0, sigma)
    assert extra_std(v, clean, sigma) < 1.0
    noisy = clean + rng.normal(0, 2.0, v.size)            # 2 Pa beyond the stated
    assert extra_std(v, noisy, sigma) == pytest.approx(2.0, rel=0.15)
    assert extra_std(v[:4], noisy[:4], sigma[:4]) == 0.0  # one degree of freedom: none


def test_stated_std_honest_over_seeds_with_errors_common_to_a_pass():
    """Small version of ``benchmarks/static_position_error.py --simulator``: photo heights
    whose stated std differ (0.1-0.4 m) and an error of 0.15 m common to a pass that no
    stated std holds; over 30 seeds the pooled RMS z of c0, c1, c2 and dp(V) at 120, 180,
    240 kt of both sources lies within 0.7-1.3 (a std twice too small or too large fails),
    and no fit's scale falls below the stated std's (the floor)."""
    v = np.array([120.0, 180.0, 240.0]) * KT
    a = np.vander(v, 3, increasing=True)
    z = []
    for seed in range(30):
        rng = np.random.default_rng(700 + seed)
        exact, log = synthetic_flyby_passes(rng, noseboom=NB, basic=BASIC, atmosphere=ATM,
                                            photos=PhotoBursts(height_std=1e-9))
        common = {k: rng.normal(0.0, 0.15) for k in {p.file.split("_")[0] for p in exact}}
        photos = []
        for p in exact:
            s = float(rng.uniform(0.1, 0.4))
            photos.append(PhotoHeight(p.file, p.camera, p.time, p.height_m + common[
                p.file.split("_")[0]] + rng.normal(0.0, s), s))
        cal = calibrate_static(build_pass_points(photos, log, ATM))
        for src, truth in (("noseboom", NB), ("basic", BASIC)):
            f = cal.speed_fits[src]
            assert f.sigma >= 1.0
            se = np.sqrt(np.einsum("ij,jk,ik->i", a, f.covariance, a))
            z += list((f.coefficients - truth) / f.std) + list((f.predict(v) - dp(truth, v))
                                                               / se)
    rms = float(np.sqrt(np.mean(np.square(z))))
    assert 0.7 < rms < 1.3, rms


def test_points_read_back_into_the_type_they_were_written_from(tmp_path):
    import dataclasses

    from flyby.io.atomic import write_json
    from flyby.static.position_error_file import read_position_error_file

    photos, log = synthetic_campaign(np.random.default_rng(17))
    photos.append(PhotoHeight("late.png", "east", log["t"][-1] + 500.0, 45.0, 0.3))
    cal = calibrate_static(build_pass_points(photos, log, ATM))
    back = read_position_error_file(write_json(tmp_path / "position_error.json",
                                               cal.to_json())).points
    assert all(type(p) is PassPoint for p in back) and len(back) == len(cal.points)
    assert not back[-1].ok and "outside the flight log" in back[-1].status
    flagged = {r["pass"] for r in cal.flagged() if r["left_out_of"] != "all"}
    for p, q in zip(cal.points, back, strict=True):
        assert set(q.outlier_in) == ({"noseboom", "basic"} & set(q.outlier_in))
        assert bool(q.outlier_in) == (p.name in flagged)
        for f in dataclasses.fields(PassPoint):
            a, b = getattr(p, f.name), getattr(q, f.name)
            if f.name == "outlier_in":
                continue
            if isinstance(a, float) and np.isnan(a):
                assert np.isnan(b), f.name
            else:
                assert a == b or (isinstance(a, dict) and dict(a) == dict(b)), f.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        back[0].status = "changed"
