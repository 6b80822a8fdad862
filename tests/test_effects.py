"""The catalog of effects, the models extended by them, the residual statistics, the score
tests and the noise floor (flowangles.diagnosis.effects, effect_models, effect_terms,
residual_analysis, diagnosis_steps.score_tests, imu_noise)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import flowangles.diagnosis.steps as diagnosis_steps
from flowangles.diagnosis.effect_models import (
    EffectModel,
    ModelSpec,
    lag_filter,
    parameter_bounds,
    prepare_data,
    start_spec,
)
from flowangles.diagnosis.effects import CATALOG, Candidate, candidates, effect, separating_maneuver
from flowangles.diagnosis.pool import RefitPool
from flowangles.diagnosis.steps import ScoreOptions, score_tests
from flowangles.estimation.imu_noise import floor_sigma, noise_middle, predicted_rms
from flowangles.estimation.residual_analysis import (
    RecordLayout,
    effective_sample_size,
    ljung_box,
    localise,
    noise_floor,
    theil_split,
)
from flowangles.model.fpr_model import FprModel
from flowangles.simulation.synthetic_fpr import synthetic_campaign

CONTRACT_EFFECTS = ("time_delay", "bias", "scale_factor", "lever_arm", "mach_dependence",
                    "wind", "sensor_lag", "accel_bias", "gyro_bias", "position_error",
                    "upwash", "misalignment", "turbulence")


# ----------------------------------------------------------------------------- catalog
def test_catalog_has_the_contract_effects_with_their_entries():
    assert set(CONTRACT_EFFECTS) <= set(CATALOG)
    for e in CATALOG.values():
        assert e.physics.endswith(".") and len(e.physics) > 40, e.name
        assert e.signature and e.excited_by and e.channels, e.name
        assert set(e.confusable) <= set(CATALOG), e.name
        assert e.level in ("output", "input", "state", "residual"), e.name
        for p in e.parameters:
            assert p.lower < p.null <= p.upper or p.lower <= p.null < p.upper, p.name
    # the pairs the design names as confusable
    assert "sensor_lag" in CATALOG["time_delay"].confusable
    assert "time_delay" in CATALOG["lever_arm"].confusable
    assert "mach_dependence" in CATALOG["upwash"].confusable


def test_effect_lookup_and_separating_maneuvers():
    assert effect("wind").name == "wind"
    with pytest.raises(ValueError, match="effect must be one of .* got 'gust'"):
        effect("gust")
    assert "faster inputs" in separating_maneuver("sensor_lag", "time_delay")
    assert "excites" in separating_maneuver("wind", "upwash")


def test_candidates_of_probe_and_vane_campaigns():
    probe = candidates(("pda", "pdb", "vtas", "phi", "theta", "psi", "h"),
                       maneuvers=("a", "b"), present=("K_alpha", "bias_ax"))
    keys = {c.key for c in probe}
    assert {"time_delay:pda", "time_delay:pdyn", "sensor_lag:pda", "lever_arm:x",
            "mach_dependence:pda", "gyro_bias:p", "scale_factor:q", "misalignment:pda",
            "misalignment:-", "upwash:pdb", "position_error:pst_nb", "bias:theta",
            "bias:pda"} <= keys
    assert "accel_bias:ax" not in keys and "accel_bias:ay" in keys  # bias_ax is present
    assert "wind:-" not in keys  # no GPS
    tau = next(c for c in probe if c.key == "time_delay:pda")
    assert tau.parameters == ("tau_alpha",) and tau.unit == "s"
    per_man = next(c for c in probe if c.key == "bias:pda")
    assert per_man.parameters == ("bias_pda@b",)
    vane = {c.key for c in candidates(("alpha", "beta", "vtas"), gps=True, mach=False)}
    assert "time_delay:alpha" in vane and "wind:-" in vane
    assert not {"misalignment:alpha", "position_error:pst_nb", "mach_dependence:alpha"} & vane
    # a vane on the fuselage's side: cross-coupling with the other (reconstructed) angle
    assert {"cross_coupling:alpha", "cross_coupling:beta"} <= vane
    assert not any(k.startswith("cross_coupling") for k in keys)   # the probe: roll instead
    alone = {c.key: c for c in candidates(("alpha", "vtas", "phi", "theta"))}
    assert alone["cross_coupling:alpha"].parameters == ("c_alpha_beta",)
    assert alone["sensor_lag:alpha"].parameters == ("lag_alpha",)
    assert "cross_coupling" in effect("upwash").confusable
    assert "sign with the sideslip" in separating_maneuver("cross_coupling", "upwash")
    assert "time_delay" in effect("sensor_lag").confusable


def test_spec_plus_minus_and_bounds():
    spec = ModelSpec(("K_alpha",))
    lag = Candidate("sensor_lag", "pda", ("lag_pda",), "s")
    tau = Candidate("time_delay", "pda", ("tau_alpha",), "s")
    wind = Candidate("wind", None, ("wind",), "m/s")
    s2 = spec.plus(lag).plus(tau).plus(wind)
    assert s2.shared == ("K_alpha", "tau_alpha") and s2.extra == ("lag_pda",) and s2.wind
    assert s2.minus(tau).minus(wind) == ModelSpec(("K_alpha",), ("lag_pda",))
    assert parameter_bounds("bias_pda") == (-np.inf, np.inf)   # not a gyro bias
    assert parameter_bounds("bias_q") == (-0.05, 0.05)
    assert parameter_bounds("lag_pda") == (0.0, 1.0)


# ----------------------------------------------------------------------------- lag filter
def test_lag_filter_is_the_recorder_recursion_and_its_derivative():
    dt, tc = 0.02, 0.1
    t = np.arange(0, 5, dt)
    u = np.sin(2 * np.pi * 0.7 * t) + 0.3 * t
    y, dy = lag_filter(u, tc, dt)
    a = np.exp(-dt / tc)
    ref = np.empty_like(u)
    prev = u[0]
    for k, uk in enumerate(u):
        prev = ref[k] = a * prev + (1 - a) * uk
    np.testing.assert_allclose(y, ref, atol=1e-12)
    h = 1e-6
    fd = (lag_filter(u, tc + h, dt)[0] - lag_filter(u, tc - h, dt)[0]) / (2 * h)
    np.testing.assert_allclose(dy, fd, atol=1e-6 * np.abs(fd).max())
    # T = 0: identity, with the continuous limit -du/dt as the sensitivity
    y0, d0 = lag_filter(u, 0.0, dt)
    np.testing.assert_array_equal(y0, u)
    np.testing.assert_allclose(d0[1:-1], -np.gradient(u, dt)[1:-1])
    # a sinusoid is attenuated by 1 / sqrt(1 + (w T)^2) in steady state (within 1 %)
    w = 2 * np.pi * 0.7
    ys = lag_filter(np.sin(w * t), tc, dt)[0][100:]
    assert abs(np.ptp(ys) / 2 * np.sqrt(1 + (w * tc) ** 2) - 1) < 0.01


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 0.5), st.floats(-1e3, 1e3))
def test_lag_of_a_constant_is_the_constant(tc, c):
    y, dy = lag_filter(np.full(50, c), tc, 0.02)
    np.testing.assert_allclose(y, c, atol=1e-9 * max(1.0, abs(c)))
    np.testing.assert_allclose(dy, 0.0, atol=1e-9 * max(1.0, abs(c)))


# ----------------------------------------------------------------------------- effect model
@pytest.fixture(scope="module")
def synthetic():
    man, _ = synthetic_campaign(np.random.default_rng(3), n_maneuvers=2, duration_s=12.0,
                                truth={"tau_alpha": 0.0, "tau_beta": 0.0, "tau_q": 0.0})
    return prepare_data(man, (8.6, 0.0, 0.5))


def test_prepare_data_masks_ends_and_validates(synthetic):
    d = synthetic
    assert d.outputs[:2] == ("pda", "pdb") and not d.vane and not d.gps
    a, b = d.segments[0]
    t = d.t[a:b]
    j = d.outputs.index("pda")
    assert np.isnan(d.z[a:b, j][t < t[0] + 0.5]).all()
    assert np.isfinite(d.z[a:b, j][(t > t[0] + 0.6) & (t < t[-1] - 0.6)]).all()
    man = dict(d.maneuvers)
    with pytest.raises(ValueError, match="margin_s must be within 0-5 s"):
        prepare_data(man, (8.6, 0, 0.5), margin_s=9.0)
    with pytest.raises(ValueError, match="maneuvers must be a non-empty mapping"):
        prepare_data([], (8.6, 0, 0.5))
    with pytest.raises(ValueError, match="probe_position_m must be 3 finite numbers"):
        prepare_data(man, (8.6, 0.0))
    with pytest.raises(ValueError, match="spec: unknown parameter 'gust_x'"):
        EffectModel(d, ModelSpec(start_spec(d).shared, ("gust_x",)))


EXTRA = ("lag_pda", "lag_vtas", "lever_arm_x", "lever_arm_y", "lever_arm_z", "mach_slope_pda",
         "mach_slope_pdb", "scale_q", "scale_az", "scale_vtas", "misalignment_pda",
         "misalignment_roll", "upwash_pdb", "dp_noseboom", "bias_theta", "bias_pda@m1")


@pytest.mark.parametrize("extra, tol", [
    (tuple(p for p in EXTRA if not p.startswith("lever_arm")), 2e-4),
    # the state dependence of omega x e is neglected: |omega x e| / V ~ 1e-3 of the terms
    (EXTRA, 3e-3)])
def test_effect_model_sensitivities_match_finite_differences(synthetic, extra, tol):
    """Every column of the extended model's Jacobian against central differences, with all
    terms switched on at once (relative to each column's largest value)."""
    d = synthetic
    spec = ModelSpec(start_spec(d).shared + ("tau_alpha", "tau_q", "bias_q"), extra)
    model = EffectModel(d, spec)
    rng = np.random.default_rng(0)
    th = model.theta0.copy()
    for i, n in enumerate(model.names):
        if n in EXTRA or n.startswith(("tau_", "bias_q")):
            scale = {"lag_": 0.06, "lever_arm_": 0.3, "dp_": 50.0, "bias_pda@": 20.0}
            s = next((v for k, v in scale.items() if n.startswith(k)), 0.005)
            th[i] = abs(s * rng.uniform(0.5, 1.0)) if n.startswith("lag_") else s * \
                rng.uniform(-1, 1)
    y, jac = model(th)
    ns = jac.shared.shape[2]
    assert "bias_pda@m1" in model.names[ns:]   # a zero shift is a local parameter of m1
    for i, n in enumerate(model.names):
        if "[" in n and not n.endswith("[m0]"):
            continue
        h = 1e-4 if n.startswith("scale_") else 1e-6 * max(1.0, abs(th[i]))
        tp, tm = th.copy(), th.copy()
        tp[i] += h
        tm[i] -= h
        fd = (model(tp)[0] - model(tm)[0]) / (2 * h)
        if i < ns:
            an = jac.shared[:, :, i]
        else:   # a local column: of m0 (initial conditions) or of m1 (its zero shift)
            seg, k = 0, i - ns
            while k >= jac.local[seg].shape[2]:
                k -= jac.local[seg].shape[2]
                seg += 1
            a, b = jac.segments[seg]
            an = np.zeros_like(fd)
            an[a:b] = jac.local[seg][:, :, k]
        scale = np.abs(fd).max()
        if scale == 0:
            continue
        assert np.abs(fd - an).max() / scale < tol, n


def test_extra_terms_at_null_leave_the_outputs_unchanged(synthetic):
    d = synthetic
    base = EffectModel(d, start_spec(d))
    full = EffectModel(d, ModelSpec(start_spec(d).shared, EXTRA))
    np.testing.assert_allclose(full(full.theta0)[0], base(base.theta0)[0], rtol=0, atol=1e-9)


# ----------------------------------------------------------------------------- statistics
def test_noise_floor_ignores_smooth_errors():
    rng = np.random.default_rng(1)
    t = np.arange(0, 60, 0.02)
    white = rng.normal(0, 3.0, t.size)
    assert abs(noise_floor(white) / 3.0 - 1) < 0.05
    assert abs(noise_floor(white + 40 * np.sin(0.5 * t)) / 3.0 - 1) < 0.05
    gappy = np.where(np.arange(t.size) % 10 == 0, white, np.nan)  # a 5 Hz channel
    assert abs(noise_floor(gappy) / 3.0 - 1) < 0.15
    assert floor_sigma(np.full(2, 1.0)) == 0.0


def test_ljung_box_and_effective_sample_size():
    rng = np.random.default_rng(2)
    n = 3000
    white = rng.standard_normal(n)
    ar = np.zeros(n)
    for k in range(1, n):
        ar[k] = 0.9 * ar[k - 1] + rng.standard_normal()
    assert ljung_box(white)[1] > 0.01
    assert ljung_box(ar)[1] < 1e-10
    assert effective_sample_size(white) > 0.7 * n
    # AR(1): n (1 - rho) / (1 + rho) = n / 19
    assert 0.5 < effective_sample_size(ar) / (n / 19) < 2.0
    with pytest.raises(ValueError, match="r needs more than 21 finite samples, got 5"):
        ljung_box(white[:5])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_theil_proportions_add_to_one(seed):
    rng = np.random.default_rng(seed)
    z = rng.normal(1, 2, 200)
    y = z * rng.uniform(0.5, 1.5) + rng.normal(0, 1, 200) + rng.uniform(-1, 1)
    u, um, us, uc = theil_split(z, y)
    assert 0 <= u <= 1
    assert abs(um + us + uc - 1) < 1e-9
    assert min(um, us, uc) >= -1e-12


@pytest.mark.parametrize("n, nper", [(100, 100), (513, 512), (2751, 512), (2000, 17)])
def test_welch_density_is_scipys(n, nper):
    """The band power of localise: numpy's FFT, the densities of scipy.signal.welch's
    defaults (periodic Hann, half overlap, each segment less its mean, one-sided)."""
    from scipy.signal import welch

    from flowangles.estimation.residual_analysis import _welch

    r = np.random.default_rng(n).normal(size=n).cumsum() + 3.0
    f, pxx = welch(r, fs=50.0, nperseg=nper)
    f2, p2 = _welch(r, 50.0, nper)
    np.testing.assert_array_equal(f2, f)
    np.testing.assert_allclose(p2, pxx, rtol=1e-12, atol=1e-14 * pxx.max())


def test_localise_finds_the_window_and_the_band():
    rng = np.random.default_rng(4)
    dt = 0.02
    t = np.arange(0, 40, dt)
    z = rng.normal(0, 1.0, (t.size, 1))
    burst = (t > 20) & (t < 25)
    z[burst, 0] += 8 * np.sin(2 * np.pi * 1.0 * t[burst])
    q = np.where(burst, np.sin(2 * np.pi * 1.0 * t), 0.0) + 0.01 * rng.standard_normal(t.size)
    layout = RecordLayout(t, ("pda",), ((0, t.size),), ("m",))
    (row,) = localise(layout, z, np.zeros_like(z), {"q": q})
    assert row.above_floor and row.excess > 2
    assert 17 <= row.window[0] <= 23 and row.window_excess > 4
    assert row.band == (0.5, 2.0)
    assert row.input == "q" and row.coherence > row.coherence_limit
    (quiet,) = localise(layout, rng.normal(0, 1, (t.size, 1)), np.zeros((t.size, 1)))
    assert not quiet.above_floor and abs(quiet.excess - 1) < 0.1
    with pytest.raises(ValueError, match="z and y must have the same shape"):
        localise(layout, z, np.zeros((3, 1)))


def _toy(rng, n=2000, effect=0.0):
    t = np.linspace(0, 1, n)
    cur = np.stack([np.ones(n), t], 1)
    cand = np.stack([np.sin(9 * t), np.sin(9 * t) + 1e-12 * t, 2 * t - 1, np.cos(23 * t)], 1)
    jac = np.concatenate([cur, cand], 1)[:, None, :]
    r = rng.standard_normal((n, 1)) + effect * np.cos(23 * t)[:, None]
    # residual of the fit of the current columns
    coef, *_ = np.linalg.lstsq(cur, r[:, 0], rcond=None)
    r[:, 0] -= cur @ coef
    return jac, r


def test_score_tests_size_power_collinearity_and_absorption(monkeypatch):
    rng = np.random.default_rng(5)
    current = np.array([True, True, False, False, False, False])
    groups = [np.array([2]), np.array([3]), np.array([4]), np.array([5])]
    stats = []
    for _ in range(40):
        jac, r = _toy(rng)
        w = np.ones_like(r)
        tab = score_tests(jac, w, r, current, groups, ((0, len(r)),))
        stats.append(tab.statistic_white[3])
    assert 0.5 < np.mean(stats) < 1.6  # chi-square(1) under the null
    assert tab.correlation[0, 1] > 0.999  # a duplicate signature
    assert tab.absorbed[2] and tab.absorbed_by[2] in (0, 1)  # 2t - 1 lies in [1, t]
    jac, r = _toy(rng, effect=0.3)
    tab = score_tests(jac, np.ones_like(r), r, current, groups, ((0, len(r)),))
    assert tab.p_value[3] < 1e-10 and abs(tab.step[3][0] - 0.3) < 0.1
    noise = noise_middle(jac, np.ones_like(r), np.ones_like(r), None)
    tab_n = score_tests(jac, np.ones_like(r), r, current, groups, ((0, len(r)),),
                        ScoreOptions(10.0, noise))
    assert abs(tab_n.statistic[3] / tab_n.statistic_white[3] - 1) < 0.2
    # the candidates past the screen as jobs in forked processes (one a job): the same table
    monkeypatch.setattr(diagnosis_steps, "_PER_PASS", 1)
    with RefitPool(2) as pool:
        assert pool.map_forked(lambda k: k * k, 3) == [0, 1, 4]
        tab_f = score_tests(jac, np.ones_like(r), r, current, groups, ((0, len(r)),),
                            ScoreOptions(0.5, noise, map_jobs=pool.map_forked))
    tab_s = score_tests(jac, np.ones_like(r), r, current, groups, ((0, len(r)),),
                        ScoreOptions(0.5, noise))
    assert np.sum((tab_s.statistic_white > 0.5) & ~tab_s.absorbed) >= 2  # two jobs at least
    assert np.array_equal(tab_f.statistic, tab_s.statistic)
    assert np.array_equal(np.concatenate(tab_f.step_std), np.concatenate(tab_s.step_std))
    # a candidate wider than a segment's columns: e^T Mid e of the Jacobian's own middle
    # matrix, the same as the middle matrix of its signature
    monkeypatch.setattr(diagnosis_steps, "_segment_width", lambda jac: 0)
    tab_w = score_tests(jac, np.ones_like(r), r, current, groups, ((0, len(r)),),
                        ScoreOptions(0.5, noise))
    np.testing.assert_allclose(tab_w.statistic, tab_s.statistic, rtol=1e-9)
    np.testing.assert_allclose(np.concatenate(tab_w.step_std), np.concatenate(tab_s.step_std),
                               rtol=1e-9)
    with pytest.raises(ValueError, match="groups must be disjoint"):
        score_tests(jac, np.ones_like(r), r, current, [np.array([0])], ((0, len(r)),))


def test_predicted_rms_of_white_noise_is_the_noise():
    rng = np.random.default_rng(6)
    n = 4000
    jac = np.ones((n, 1, 1))
    draws = rng.normal(0, 2.0, (30, n, 1))
    w = np.ones((n, 1))
    cov = np.array([[1.0 / n]])
    out = predicted_rms(jac, w, cov, np.full((n, 1), 1.0), draws, ((0, n),))
    assert abs(out[0, 0] / np.sqrt(4.0 + 1.0) - 1) < 0.03


def test_fpr_model_with_inputs_is_the_model_built_from_them(synthetic, monkeypatch):
    """The noise draws' model (inputs swapped on one model, its delay operators reused) equals
    the model built from the noisy maneuvers, bit for bit, in runs of maneuvers too."""
    import flowangles.model.fpr_model as fpr_model

    monkeypatch.setattr(fpr_model, "CHUNK_SAMPLES", 100)   # one run per maneuver
    d = synthetic
    shared = ("K_alpha", "K_beta", "bias_pda", "tau_alpha", "tau_q", "bias_q", "scale_ax")
    rng = np.random.default_rng(11)
    noisy = [(n, {**ch, **{c: ch[c] + rng.normal(0.0, 0.01, ch[c].shape)
                           for c in ("ax", "q", "pdyn")}}) for n, ch in d.maneuvers]
    base = FprModel(list(d.maneuvers), d.outputs, shared, d.k_start, d.probe_position_m)
    assert len(base._parts) == 2
    theta = base.theta0.copy()
    theta[3], theta[4] = 0.05, 0.02
    y0, _ = base.evaluate(theta)                     # delay operators in its runs' caches
    swapped = base.with_inputs(noisy)
    built = FprModel(noisy, d.outputs, shared, d.k_start, d.probe_position_m)
    (ys, js), (yb, jb) = swapped.evaluate(theta), built.evaluate(theta)
    np.testing.assert_array_equal(ys, yb)
    np.testing.assert_array_equal(js.full, jb.full)
    assert not np.array_equal(ys, y0)
    np.testing.assert_array_equal(base.evaluate(theta)[0], y0)   # the base model unchanged
    with pytest.raises(ValueError, match="maneuvers must be this model's 2 maneuvers"):
        base.with_inputs(noisy[:1])
