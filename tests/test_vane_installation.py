"""Installation effects of vanes in the calibration model (issue 19): the cross-coupling of a
vane on the side of the fuselage with the reconstructed sideslip (``c_alpha_beta``) and the
vane's own first-order lag (``lag_alpha``); sensitivities against central differences, the lag
against the continuous solution, and the truth recovered on data of the model."""

import numpy as np
import pytest

from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.estimation.observability import observability
from flowangles.model.fpr_model import FprModel
from flowangles.model.probe import vane_lag
from flowangles.simulation.synthetic_fpr import ProbeInstallation, synthetic_campaign


def test_lag_is_the_continuous_first_order_lag():
    """Against the same lag of a signal sampled 100 times finer: within the interpolation
    error of the coarse samples (not the half-sample lead of a zero-order hold)."""
    t = np.arange(0.0, 20.0, 0.1)
    fine = np.arange(0.0, 20.0, 0.001)

    def u(x):
        return np.sin(1.3 * x) + 0.2 * np.sin(3.0 * x)

    y, dy = vane_lag(u(t), 0.3, 0.1)
    ref = vane_lag(u(fine), 0.3, 0.001)[0][::100]
    assert np.max(np.abs(y - ref)) < 0.1**2 / 8 * (1.3**2 + 0.2 * 3.0**2)   # dt^2/8 max|u''|
    # a zero-order-hold recursion leads by half a sample: 10 times the error
    a = np.exp(-0.1 / 0.3)
    zoh = np.empty_like(t)
    zoh[0] = u(t[0])
    for k in range(1, t.size):
        zoh[k] = a * zoh[k - 1] + (1 - a) * u(t[k])
    assert np.max(np.abs(zoh - ref)) > 10 * np.max(np.abs(y - ref))
    h = 1e-6
    num = (vane_lag(u(t), 0.3 + h, 0.1)[0] - vane_lag(u(t), 0.3 - h, 0.1)[0]) / (2 * h)
    np.testing.assert_allclose(dy, num, atol=1e-6)
    with pytest.raises(ValueError, match="tc must be a time constant"):
        vane_lag(u(t), -0.1, 0.1)


def _vane_maneuvers(seed=1, **kw):
    man, truth = synthetic_campaign(np.random.default_rng(seed), **kw,
                                    installation=ProbeInstallation(vanes=True))
    return man, truth


def test_sensitivities_match_finite_differences():
    man, _ = _vane_maneuvers(n_maneuvers=2, duration_s=8.0)
    for m in man.values():
        m.pop("pda", None)
        m.pop("pdb", None)
    outputs = ("alpha", "beta", "vtas", "phi", "theta", "psi", "h")
    shared = ("f_alpha", "bias_alpha", "c_alpha_beta", "lag_alpha", "tau_alpha", "f_beta",
              "bias_beta", "c_beta_alpha", "lag_beta", "bias_ax", "bias_ay", "bias_q")
    start = {"f_alpha": 1.03, "c_alpha_beta": 0.21, "lag_alpha": 0.137, "tau_alpha": 0.0317,
             "c_beta_alpha": -0.05, "lag_beta": 0.0, "bias_ax": 0.01, "bias_q": 1e-4}
    model = FprModel(list(man.items()), outputs, shared, start, (5.0, -1.2, 0.3))
    th = model.theta0
    y, jac = model(th)
    dense = np.zeros(y.shape + (th.size,))
    dense[:, :, : len(shared)] = jac.shared
    for seg, ((a, b), blk) in enumerate(zip(jac.segments, jac.local, strict=True)):
        dense[a:b, :, model.offsets[seg] : model.offsets[seg + 1]] = blk
    scale = np.nanstd(model.z, axis=0)
    for i, name in enumerate(model.names):
        h = 1e-7 * max(1.0, abs(th[i])) if not name.startswith(("tau", "lag")) else 1e-6
        tp, tm = th.copy(), th.copy()
        tp[i] += h
        tm[i] -= h
        if name == "lag_beta":   # at 0: the one-sided limit
            tp, tm = th.copy(), th.copy()
            tp[i] += 2e-4
            tp_y = model.evaluate(tp, False)[0]
            num = (tp_y - model.evaluate(tm, False)[0]) / 2e-4
        else:
            num = (model.evaluate(tp, False)[0] - model.evaluate(tm, False)[0]) / (2 * h)
        err = np.abs(num - dense[:, :, i]) / scale
        tol = 1e-4 * max(1.0, np.max(np.abs(dense[:, :, i]) / scale))
        assert err.max() < tol, (name, err.max(), tol)


def test_truth_recovered_on_data_of_the_model():
    """Algebra: an angle-of-attack vane alone (no beta, no psi) at 10 Hz whose recording is
    the model's own with cross-coupling 0.25 and a lag of 0.15 s, plus white noise: f_alpha,
    bias_alpha, c_alpha_beta, lag_alpha, the accelerometer biases and the initial sideslip
    (seen only through the cross-coupling) within 3.5 std (seeds 3-4)."""
    model_truth = {"f_alpha": 1.04, "bias_alpha": 0.006, "c_alpha_beta": 0.25, "lag_alpha": 0.15}
    for seed in (3, 4):
        truth = dict(model_truth)
        man, _ = _vane_maneuvers(seed, n_maneuvers=3, duration_s=40.0, dt=0.1)
        for m in man.values():
            for c in ("pda", "pdb", "beta", "psi"):
                m.pop(c, None)
        outputs = ("alpha", "vtas", "phi", "theta", "h")
        model = FprModel(list(man.items()), outputs, tuple(truth), truth, (5.0, -1.2, 0.3))
        assert model.theta0[model.names.index("h0[m0]")] > 0
        y = model.evaluate(model.theta0, False)[0]
        rng = np.random.default_rng(seed + 100)
        sigma = {"alpha": 5e-4, "vtas": 0.1, "phi": 5e-4, "theta": 5e-4, "h": 1.0}
        for (a, b), m in zip(model.segments, man.values(), strict=True):
            for j, c in enumerate(outputs):
                m[c] = y[a:b, j] + rng.normal(0.0, sigma[c], b - a)
        cfg = CalibrationConfig(probe_position_m=(5.0, -1.2, 0.3),
                                estimate=(*model_truth, "bias_ax", "bias_az"))
        res = calibrate(man, cfg)
        assert res.success, res.message
        truth.update(bias_ax=0.0, bias_az=0.0)
        for (i, n) in enumerate(model.names):
            if n.startswith("v0"):
                truth[n] = model.theta0[i]
        z = {k: (res.value(k) - v) / res.std(k) for k, v in truth.items()}
        assert all(abs(v) < 3.5 for v in z.values()), z


def test_observability_notes_follow_the_channels():
    full = ("alpha", "beta", "vtas", "phi", "theta", "psi", "h")
    assert observability(full, ("f_alpha", "bias_r")) == ()
    assert observability(("pda", "pdb", "vtas", "phi", "theta", "gps_vn", "gps_ve",
                          "gps_vd"), ("K_alpha",)) == ()
    notes = {n.term: n for n in observability(("alpha", "vtas", "phi", "theta", "h"),
                                              ("f_alpha", "bias_ay"), {"bias_ay": 0.01})}
    assert notes["psi0"].status == "unobservable"
    assert notes["bias_r"].status == "unobservable" and "add bias_r" in notes["bias_r"].through
    assert notes["bias_ay"].std == 0.01 and "poorly determined" in notes["v0"].through
    assert notes["f_alpha"].status == "observable"
    # a heading but no sideslip: only the sideslip terms
    assert {n.term for n in observability(("alpha", "phi", "theta", "psi"), ("bias_r",))} == {
        "v0", "bias_r"}
