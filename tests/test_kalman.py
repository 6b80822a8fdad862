"""Kalman filter, Joseph update, RTS smoother and innovation statistics against batch solutions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from flowangles.windbox.kalman import (
    kalman_filter,
    nis_statistics,
    predict,
    rts_smooth,
    update,
    whiteness,
)


def _system(rng, K=40, n=3, m=2, q=0.05, r=0.3):
    """Random stable time-varying linear system with its simulated measurements."""
    F = np.stack([np.eye(n) + 0.1 * rng.standard_normal((n, n)) for _ in range(K - 1)])
    F /= np.maximum(1.0, np.abs(np.linalg.eigvals(F)).max(axis=1))[:, None, None]
    Q = np.broadcast_to(q * np.eye(n), (K - 1, n, n)).copy()
    H = rng.standard_normal((K, m, n))
    R = np.broadcast_to(r * np.eye(m), (K, m, m)).copy()
    x0, P0 = np.zeros(n), np.eye(n)
    x = rng.multivariate_normal(x0, P0)
    z = np.empty((K, m))
    for k in range(K):
        if k:
            x = F[k - 1] @ x + rng.multivariate_normal(np.zeros(n), Q[k - 1])
        z[k] = H[k] @ x + rng.multivariate_normal(np.zeros(m), R[k])
    return x0, P0, F, Q, z, H, R


def _batch(x0, P0, F, Q, z, H, R):
    """MAP of all states at once: stacked Gauss-Newton normal equations (exact for linear)."""
    K, n = z.shape[0], x0.size
    rows, rhs, w = [], [], []

    def add(block_cols, value, cov):
        a = np.zeros((value.size, K * n))
        for k, blk in block_cols:
            a[:, k * n:(k + 1) * n] += blk
        rows.append(a)
        rhs.append(value)
        w.append(np.linalg.inv(cov))

    add([(0, np.eye(n))], x0, P0)
    for k in range(1, K):
        add([(k, np.eye(n)), (k - 1, -F[k - 1])], np.zeros(n), Q[k - 1])
    for k in range(K):
        sel = np.isfinite(z[k])
        if sel.any():
            add([(k, H[k][sel])], z[k][sel], R[k][np.ix_(sel, sel)])
    info = sum(a.T @ wi @ a for a, wi in zip(rows, w, strict=True))
    b = sum(a.T @ wi @ y for a, wi, y in zip(rows, w, rhs, strict=True))
    cov = np.linalg.inv(info)
    return (cov @ b).reshape(K, n), np.stack([cov[k * n:(k + 1) * n, k * n:(k + 1) * n]
                                              for k in range(K)])


def test_smoother_equals_batch_map_and_filter_end_equals_batch_end():
    rng = np.random.default_rng(1)
    args = _system(rng)
    fr = kalman_filter(*args)
    xs, Ps = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, args[2])
    xb, Pb = _batch(*args)
    np.testing.assert_allclose(xs, xb, atol=1e-9)
    np.testing.assert_allclose(Ps, Pb, atol=1e-9)
    # at the last step filter and smoother coincide
    np.testing.assert_allclose(fr.x_filt[-1], xb[-1], atol=1e-9)


def test_missing_measurements_are_skipped_exactly():
    rng = np.random.default_rng(2)
    x0, P0, F, Q, z, H, R = _system(rng, m=3)
    z[5] = np.nan           # a whole step without measurement
    z[9, 1] = np.nan        # one component missing
    fr = kalman_filter(x0, P0, F, Q, z, H, R)
    xs, Ps = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
    xb, Pb = _batch(x0, P0, F, Q, z, H, R)
    np.testing.assert_allclose(xs, xb, atol=1e-9)
    np.testing.assert_allclose(fr.x_filt[5], fr.x_pred[5])
    assert fr.dof[5] == 0 and fr.dof[9] == 2 and np.isnan(fr.nis[5])
    assert np.isnan(fr.innovations[9, 1]) and np.isfinite(fr.innovations[9, 0])


def test_loglik_equals_joint_gaussian_density():
    rng = np.random.default_rng(3)
    K, n, m = 6, 2, 2
    x0, P0, F, Q, z, H, R = _system(rng, K=K, n=n, m=m)
    # joint covariance of the stacked measurements
    T = [np.eye(n)]
    for k in range(1, K):
        T.append(F[k - 1] @ T[-1])
    cov_x = np.zeros((K * n, K * n))
    for i in range(K):
        for j in range(K):
            c = T[i] @ P0 @ T[j].T
            for s in range(1, min(i, j) + 1):   # noise entering at step s
                Ti = np.eye(n)
                for k in range(s, i):
                    Ti = F[k] @ Ti
                Tj = np.eye(n)
                for k in range(s, j):
                    Tj = F[k] @ Tj
                c = c + Ti @ Q[s - 1] @ Tj.T
            cov_x[i * n:(i + 1) * n, j * n:(j + 1) * n] = c
    Hb = np.zeros((K * m, K * n))
    for k in range(K):
        Hb[k * m:(k + 1) * m, k * n:(k + 1) * n] = H[k]
    cov_z = Hb @ cov_x @ Hb.T + np.kron(np.eye(K), R[0])
    expected = stats.multivariate_normal(np.zeros(K * m), cov_z).logpdf(z.ravel())
    assert kalman_filter(x0, P0, F, Q, z, H, R).loglik == pytest.approx(expected, rel=1e-10)


def test_update_joseph_equals_textbook_and_predicted_measurement():
    rng = np.random.default_rng(4)
    A = rng.standard_normal((4, 4))
    P = A @ A.T + np.eye(4)
    H = rng.standard_normal((2, 4))
    R = np.diag([0.5, 2.0])
    x, z = rng.standard_normal(4), rng.standard_normal(2)
    xn, Pn, nu, S, nis = update(x, P, z, H, R)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    np.testing.assert_allclose(xn, x + K @ (z - H @ x), rtol=1e-12)
    np.testing.assert_allclose(Pn, (np.eye(4) - K @ H) @ P, atol=1e-12)
    assert nis == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-12)
    xh = update(x, P, z, H, R, h=H @ x + 0.1)[0]
    np.testing.assert_allclose(xh, xn - K @ np.full(2, 0.1), rtol=1e-10)
    xp, Pp = predict(x, P, A, np.eye(4), u=np.ones(4))
    np.testing.assert_allclose(xp, A @ x + 1)
    np.testing.assert_allclose(Pp, A @ P @ A.T + np.eye(4))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 5), m=st.integers(1, 3),
       q=st.floats(1e-4, 1.0), r=st.floats(1e-3, 10.0))
def test_smoothed_covariance_never_exceeds_filtered(seed, n, m, q, r):
    rng = np.random.default_rng(seed)
    x0, P0, F, Q, z, H, R = _system(rng, K=15, n=n, m=m, q=q, r=r)
    fr = kalman_filter(x0, P0, F, Q, z, H, R)
    _, Ps = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
    for k in range(15):
        assert np.allclose(Ps[k], Ps[k].T, atol=1e-12)
        assert np.linalg.eigvalsh(fr.P_filt[k] - Ps[k]).min() >= -1e-10 * np.abs(
            fr.P_filt[k]).max()
        assert np.linalg.eigvalsh(fr.P_filt[k]).min() > 0


def _long_run(seed, r_filter=None, q_true=0.0):
    rng = np.random.default_rng(seed)
    K, n, m = 2000, 2, 2
    F = np.broadcast_to(np.eye(n), (K - 1, n, n))
    H = np.broadcast_to(np.eye(m), (K, m, n))
    R = np.broadcast_to(0.2 * np.eye(m), (K, m, m))
    x = np.cumsum(np.sqrt(q_true) * rng.standard_normal((K, n)), axis=0)
    z = x + np.sqrt(0.2) * rng.standard_normal((K, m))
    Rf = R if r_filter is None else np.broadcast_to(r_filter * np.eye(m), (K, m, m))
    Qf = np.zeros((K - 1, n, n))
    return kalman_filter(np.zeros(n), 100 * np.eye(n), F, Qf, z, H, Rf)


def test_nis_and_whiteness_detect_wrong_models():
    good = _long_run(5)
    s = nis_statistics(good.nis, good.dof)
    assert s["consistent"] and s["lower"] < 2.0 < s["upper"] and s["expected"] == 2.0
    assert 0.0 < s["fraction_outside"] < 0.1
    assert whiteness(good.innovations, good.innovation_cov, 10)["white"]
    bad_r = _long_run(5, r_filter=0.1)          # R too small: NIS about twice too large
    s = nis_statistics(bad_r.nis, bad_r.dof)
    assert not s["consistent"] and s["mean"] > s["upper"]
    drift = _long_run(6, q_true=1e-3)            # unmodelled random walk: coloured innovations
    w = whiteness(drift.innovations, drift.innovation_cov, 10)
    assert not w["white"] and w["autocorrelation"][0].min() > w["bound"]


def test_validation_messages():
    rng = np.random.default_rng(7)
    x0, P0, F, Q, z, H, R = _system(rng, K=5)
    with pytest.raises(ValueError, match="F must have shape"):
        kalman_filter(x0, P0, F[:-1], Q, z, H, R)
    with pytest.raises(ValueError, match="R must have shape"):
        kalman_filter(x0, P0, F, Q, z, H, R[:, :1])
    with pytest.raises(ValueError, match="z must have shape"):
        kalman_filter(x0, P0, F, Q, z.ravel(), H, R)
    with pytest.raises(ValueError, match="P0 must be"):
        kalman_filter(x0, P0[:2], F, Q, z, H, R)
    with pytest.raises(ValueError, match="not positive definite"):
        update(x0, P0, z[0], H[0], -np.eye(2))
    fr = kalman_filter(x0, P0, F, Q, z, H, R)
    with pytest.raises(ValueError, match="F must have shape"):
        rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F[:-1])
    bad = fr.P_pred.copy()
    bad[2] = -np.eye(3)
    with pytest.raises(ValueError, match="step 2 is not positive definite"):
        rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, bad, F)
    with pytest.raises(ValueError, match="confidence"):
        nis_statistics(fr.nis, fr.dof, confidence=1.0)
    with pytest.raises(ValueError, match="no finite entries"):
        nis_statistics(np.full(3, np.nan), np.zeros(3))
    with pytest.raises(ValueError, match="max_lag"):
        whiteness(fr.innovations, fr.innovation_cov, 0)
    with pytest.raises(ValueError, match="more than 5 innovations"):
        whiteness(fr.innovations, fr.innovation_cov, 4)
    with pytest.raises(ValueError, match="innovation_cov"):
        whiteness(fr.innovations, fr.innovation_cov[:, :1], 2)


def test_fixed_gain_filter_equals_the_filter_on_other_records():
    """Records through the gains of one run: the same log-likelihoods and smoothed states as
    running the filter and the smoother on each of them."""
    from flowangles.windbox.kalman import fixed_gain_filter

    rng = np.random.default_rng(8)
    k, n, m = 300, 3, 2
    F = np.broadcast_to(np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.99]]),
                        (k - 1, n, n)).copy()
    Q = np.broadcast_to(np.diag([1e-3, 1e-4, 1e-3]), (k - 1, n, n)).copy()
    H = rng.normal(size=(k, m, n))
    R = np.broadcast_to(np.diag([0.3, 0.5]), (k, m, m)).copy()
    zs = rng.normal(size=(3, k, m))
    base = kalman_filter(np.zeros(n), np.eye(n), F, Q, zs[0], H, R)
    ll, xs = fixed_gain_filter(base, F, H, zs, smooth_at=k // 2)
    for g in range(3):
        fr = kalman_filter(np.zeros(n), np.eye(n), F, Q, zs[g], H, R)
        sm, _ = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
        assert ll[g] == pytest.approx(fr.loglik, rel=1e-10)
        np.testing.assert_allclose(xs[g], sm[k // 2], rtol=1e-8, atol=1e-10)
    assert fixed_gain_filter(base, F, H, zs)[1] is None
    with pytest.raises(ValueError, match="z must have shape"):
        fixed_gain_filter(base, F, H, zs[0])
    zs[1, 5, 0] = np.nan
    with pytest.raises(ValueError, match="every measurement"):
        fixed_gain_filter(base, F, H, zs)
