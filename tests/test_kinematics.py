"""Flight-path reconstruction model, delays and probe equations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import flowangles.model.kinematics as km
from flowangles.model.delays import DelayOperator, delay_signal
from flowangles.model.probe import (
    angles_from_pressures,
    difference_pressure,
    dynamic_pressure_corrected,
    flow_angle_from_coefficients,
    vane_angle,
)
from flowangles.model.rotations import prefix_product


def _inputs(rng, n=1501, dt=0.02):
    t = np.arange(n) * dt
    def smooth(scale):
        x = np.zeros((n, 3))
        for j in range(3):
            for f in rng.uniform(0.05, 1.0, 5):
                x[:, j] += scale * rng.normal() * np.sin(2 * np.pi * f * t + rng.uniform(0, 6))
        return x
    return t, smooth(1.0) + np.array([0.0, 0.0, -9.81]), smooth(0.05)


X0 = np.array([120.0, 2.0, 6.0, 0.1, 0.05, 0.3, 3000.0])


def test_fast_form_matches_rk4():
    """Exact discrete form equals textbook RK4: 1e-6 m/s, 1e-8 rad, 1e-3 m over 30 s."""
    t, a, om = _inputs(np.random.default_rng(0))
    ref = km.integrate_rk4(t, X0, a, om)
    path = km.reconstruct(t, a, om, X0[None, :3], X0[None, 3:6], X0[None, 6])
    assert np.abs(path.velocity - ref[:, :3]).max() < 1e-6
    assert np.abs(path.euler - ref[:, 3:6]).max() < 1e-8
    assert np.abs(path.height - ref[:, 6]).max() < 1e-3


def test_level_flight_stays_level():
    """az = -g, no rates: velocity, attitude and height stay at their start values."""
    n = 200
    t = np.arange(n) * 0.02
    a = np.tile([0.0, 0.0, -km.G0], (n, 1))
    path = km.reconstruct(t, a, np.zeros((n, 3)), [[100.0, 0, 0]], [[0.0, 0, 1.0]], [500.0])
    assert np.allclose(path.velocity, [100.0, 0, 0], atol=1e-9)
    assert np.allclose(path.euler, [0.0, 0.0, 1.0], atol=1e-12)
    assert np.allclose(path.height, 500.0, atol=1e-9)


def test_segments_are_independent():
    """Two concatenated segments give each the same path as alone (1e-9)."""
    t, a, om = _inputs(np.random.default_rng(1), n=400)
    one = km.reconstruct(t, a, om, X0[None, :3], X0[None, 3:6], X0[None, 6])
    two = km.reconstruct(np.concatenate([t, t + 50]), np.concatenate([a, a]),
                         np.concatenate([om, om]), np.stack([X0[:3]] * 2),
                         np.stack([X0[3:6]] * 2), np.array([3000.0, 3000.0]), starts=[0, 400])
    assert np.abs(two.velocity[400:] - one.velocity).max() < 1e-9
    assert np.abs(two.height[:400] - one.height).max() < 1e-9


def test_sensitivities_match_finite_differences():
    """Analytic d(states)/d(initial conditions, accel biases) equal central differences."""
    t, a, om = _inputs(np.random.default_rng(2), n=600)
    ints = km.kinematic_integrals(t, a, om)
    base = np.concatenate([X0, [0.02, -0.01, 0.03]])

    def path(th):
        return km.flight_path(ints, th[None, :3], th[None, 3:6], th[6:7], bias_a=th[7:10])

    p0 = path(base)
    dv, de, dh = km.reconstruction_sensitivities(p0)
    lmat = km.euler_rate_matrix(p0.euler[:, 0], p0.euler[:, 1])
    for i in range(10):
        h = 1e-6 if 3 <= i <= 5 else 1e-4
        tp, tm = base.copy(), base.copy()
        tp[i] += h
        tm[i] -= h
        pp, pm = path(tp), path(tm)
        np.testing.assert_allclose((pp.velocity - pm.velocity) / (2 * h), dv[:, :, i],
                                   atol=1e-6 * max(1, np.abs(dv[:, :, i]).max()))
        np.testing.assert_allclose((pp.height - pm.height) / (2 * h), dh[:, i],
                                   atol=1e-6 * max(1, np.abs(dh[:, i]).max()))
        de_num = (np.unwrap(pp.euler, axis=0) - np.unwrap(pm.euler, axis=0)) / (2 * h)
        np.testing.assert_allclose(de_num, np.einsum("nij,nj->ni", lmat, de[:, :, i]), atol=1e-7)


def test_flow_angles_and_jacobian():
    v = np.array([[100.0, 5.0, 8.0]])
    alpha, beta, speed, jac = km.flow_angles(v)
    assert alpha[0] == pytest.approx(np.arctan2(8, 100))
    assert beta[0] == pytest.approx(np.arcsin(5 / np.linalg.norm(v)))
    h = 1e-6
    for k in range(3):
        dv = np.zeros(3)
        dv[k] = h
        fp, fm = km.flow_angles(v + dv)[:3], km.flow_angles(v - dv)[:3]
        num = (np.array(fp) - np.array(fm)) / (2 * h)
        np.testing.assert_allclose(num[:, 0], jac[0, :, k], rtol=1e-6, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.floats(-3, 3), st.floats(-1.5, 1.5), st.floats(-3, 3))
def test_euler_quaternion_round_trip(phi, theta, psi):
    e = km.quat_to_euler(km.euler_to_quat(phi, theta, psi))
    assert e[1] == pytest.approx(theta, abs=1e-6)
    r = km.quat_to_matrix(km.euler_to_quat(phi, theta, psi))
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)


def test_cg_specific_force_removes_lever_arm():
    """A pure rotation about the c.g. reads omega x (omega x r) at the IMU; removed exactly."""
    om = np.array([[0.0, 0.0, 0.5]])
    r = np.array([2.0, 0.0, 0.0])
    a_imu = np.cross(om, np.cross(om, r))
    assert np.allclose(km.cg_specific_force(a_imu, om, np.zeros((1, 3)), r), 0.0)


def test_smoothed_derivative_of_sine():
    t = np.arange(0, 10, 0.02)
    d = km.smoothed_derivative(np.sin(t), t)
    assert np.abs(d[10:-10] - np.cos(t[10:-10])).max() < 2e-3  # 0.2 s quadratic window


# ----------------------------------------------------------------------------- delays
@pytest.mark.parametrize("method,tol", [("cubic", 2e-4), ("linear", 3e-3)])
def test_delay_of_sine(method, tol):
    t = np.arange(0, 10, 0.02)
    y, dy = delay_signal(t, np.sin(2 * t), 0.13, method)
    inner = t > 0.2
    assert np.abs(y[inner] - np.sin(2 * (t[inner] - 0.13))).max() < tol
    assert np.abs(dy[inner] + 2 * np.cos(2 * (t[inner] - 0.13))).max() < 30 * tol


def test_delay_derivative_matches_finite_difference():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.015, 0.025, 300))
    y = np.sin(t) + 0.1 * rng.standard_normal(300)
    tau, h = 0.0731, 1e-7
    op = DelayOperator(t, tau)
    num = (DelayOperator(t, tau + h).apply(y) - DelayOperator(t, tau - h).apply(y)) / (2 * h)
    np.testing.assert_allclose(op.derivative(y), num, atol=1e-5)


def test_delay_respects_segments_and_holds_ends():
    t = np.concatenate([np.arange(50) * 0.02, 10 + np.arange(50) * 0.02])
    y = np.concatenate([np.zeros(50), np.ones(50)])
    d = DelayOperator(t, 0.1, starts=[0, 50]).apply(y)
    assert np.all(d[:50] == 0.0) and np.allclose(d[50:], 1.0)


def test_delay_validation():
    with pytest.raises(ValueError, match="method"):
        DelayOperator(np.arange(5.0), 0.1, method="spline")
    with pytest.raises(ValueError, match="tau"):
        DelayOperator(np.arange(5.0), np.nan)
    with pytest.raises(ValueError, match="t must"):
        DelayOperator(np.array([0.0]), 0.1)
    with pytest.raises(ValueError, match="increasing"):
        DelayOperator(np.array([0.0, 1.0, 0.5]), 0.1)
    with pytest.raises(ValueError, match="y must"):
        DelayOperator(np.arange(5.0), 0.1).apply(np.zeros(4))


def test_delay_scale_folded_into_the_weights():
    rng = np.random.default_rng(5)
    t = np.concatenate([np.arange(120) * 0.02, 3 + np.arange(80) * 0.02])
    y, gain = rng.standard_normal((200, 4)), rng.uniform(0.5, 2.0, 200)
    for method in ("cubic", "linear"):
        op = DelayOperator(t, 0.047, starts=[0, 120], method=method)
        np.testing.assert_allclose(op.apply(y, gain), gain[:, None] * op.apply(y), rtol=1e-14,
                                   atol=1e-15)
    with pytest.raises(ValueError, match="scale"):
        op.apply(y, gain[:-1])


# ----------------------------------------------------------------------------- rotations
def test_prefix_product_is_the_ordered_product():
    rng = np.random.default_rng(11)
    d = np.concatenate([np.ones((2, 37, 1)), 0.2 * rng.standard_normal((2, 37, 3))], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    seq = d.copy()
    for k in range(1, 37):
        seq[:, k] = km.quat_multiply(seq[:, k - 1], d[:, k])
    np.testing.assert_allclose(prefix_product(d), seq, atol=1e-14)


def test_matrices_and_rotation_vectors_equal_scipy():
    """quat_to_matrix and quat_from_rotvec (ours, to spare scipy.spatial's import) are scipy's
    Rotation to 1e-12, over leading axes, across the blocks of rows converted at a time and
    through the small-angle series; a non-finite quaternion gives NaN, the others stay."""
    from scipy.spatial.transform import Rotation

    from flowangles.model import rotations as rot

    rng = np.random.default_rng(5)
    n = rot._MATRIX_ROWS + 7
    q = km.euler_to_quat(*rng.uniform(-3, 3, (3, 2, n)))  # (2, n, 4)
    want = Rotation.from_quat(q.reshape(-1, 4), scalar_first=True).as_matrix()
    assert np.abs(rot.quat_to_matrix(q) - want.reshape(2, n, 3, 3)).max() < 1e-12
    rv = rng.normal(size=(2, n, 3)) * np.logspace(-7, -0.5, n)[:, None]
    want = Rotation.from_rotvec(rv.reshape(-1, 3)).as_quat(scalar_first=True)
    assert np.abs(rot.quat_from_rotvec(rv) - want.reshape(2, n, 4)).max() < 1e-12
    bad = q[0, :3].copy()
    bad[1, 2] = np.nan
    m = rot.quat_to_matrix(bad)
    assert np.isnan(m[1]).any() and np.isfinite(m[[0, 2]]).all()


def test_sensitivities_with_kept_rotated_integrals_are_the_same():
    rng = np.random.default_rng(4)
    t, a, w = _inputs(rng, n=301)
    path = km.reconstruct(t, a, w, X0[:3][None], X0[3:6][None], X0[6:7], starts=[0])
    kept = km.rotated_rate_integrals(path.integrals)
    np.testing.assert_allclose(kept, np.matmul(path.integrals.rot_rel.transpose(0, 2, 1),
                                               path.integrals.int_q), rtol=1e-15)
    for got, ref in zip(km.reconstruction_sensitivities(path, kept),
                        km.reconstruction_sensitivities(path), strict=True):
        np.testing.assert_array_equal(got, ref)


# ----------------------------------------------------------------------------- probe
def test_probe_equations_round_trip():
    alpha, beta, pdyn = np.deg2rad(3.0), np.deg2rad(-2.0), 7000.0
    pda = difference_pressure(alpha, pdyn, 0.0819, 131.0)
    assert pda == pytest.approx(0.0819 * 7000 * 3 + 131)
    a, b = angles_from_pressures(pda - 131.0, difference_pressure(beta, pdyn, 0.08), pdyn,
                                 0.0819, 0.08)
    assert a == pytest.approx(alpha) and b == pytest.approx(beta)
    c1 = 1 / 0.0819
    assert flow_angle_from_coefficients(pda - 131.0, pdyn, 0.0, c1) == pytest.approx(alpha)
    assert dynamic_pressure_corrected(7000.0, 10.0, 0.01) == pytest.approx(7080.0)
    assert vane_angle(0.1, 1.05, 0.01) == pytest.approx(0.115)
    with pytest.raises(ValueError, match="k_alpha"):
        angles_from_pressures(1.0, 1.0, 7000.0, 0.0, 0.08)
    with pytest.raises(ValueError, match="pdyn"):
        flow_angle_from_coefficients(1.0, -1.0, 0.0, 12.0)


@pytest.mark.parametrize("window, polyorder, deriv", [(5, 2, 1), (11, 3, 0), (25, 3, 0),
                                                      (9, 2, 1), (5, 4, 0)])
def test_savitzky_golay_equals_scipy(window, polyorder, deriv):
    """Our numpy Savitzky-Golay filter (kept to spare scipy.signal's import) is scipy's
    mode='interp' filter to rounding, along either axis, at the ends too."""
    from scipy.signal import savgol_filter as scipy_savgol

    from flowangles.model.savitzky_golay import savgol_filter

    x = np.random.default_rng(window).normal(size=(60, 3))
    for axis in (0, 1):
        xx = x if axis == 0 else x.T.copy()
        want = scipy_savgol(xx, window, polyorder, deriv=deriv, delta=0.04, axis=axis)
        got = savgol_filter(xx, window, polyorder, deriv=deriv, delta=0.04, axis=axis)
        assert np.abs(got - want).max() < 1e-12 * np.abs(want).max()
    with pytest.raises(ValueError, match="window must be odd"):
        savgol_filter(x, 6, 2)


def test_cross_equals_numpy_with_broadcasting():
    from flowangles.model.rotations import cross

    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(5, 4, 3)), rng.normal(size=(4, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), rtol=1e-14)
    np.testing.assert_allclose(cross(a, b[0]), np.cross(a, b[0]), rtol=1e-14)
