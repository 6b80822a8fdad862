"""Generic maximum-likelihood output error estimator."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

from flowangles.estimation.output_error import BlockJacobian, estimate_output_error, theil_u

T = np.linspace(0.0, 10.0, 400)
N_SEG = 3


def block_model(theta):
    """Shared (a, b); per segment (c_l, d_l): y1 = a sin(b t) + c_l, y2 = d_l cos(b t)."""
    a, b = theta[:2]
    loc = theta[2:].reshape(N_SEG, 2)
    ys, locs = [], []
    shared = []
    for c, d in loc:
        s, co = np.sin(b * T), np.cos(b * T)
        ys.append(np.stack([a * s + c, d * co], 1))
        js = np.zeros((T.size, 2, 2))
        js[:, 0, 0], js[:, 0, 1], js[:, 1, 1] = s, a * T * co, -d * T * s
        jl = np.zeros((T.size, 2, 2))
        jl[:, 0, 0], jl[:, 1, 1] = 1.0, co
        shared.append(js)
        locs.append(jl)
    segs = tuple((k * T.size, (k + 1) * T.size) for k in range(N_SEG))
    return np.concatenate(ys), BlockJacobian(np.concatenate(shared), tuple(locs), segs)


def dense_model(theta):
    y, bj = block_model(theta)
    jac = np.zeros(y.shape + (theta.size,))
    jac[:, :, :2] = bj.shared
    for k, ((a, b), jl) in enumerate(zip(bj.segments, bj.local, strict=True)):
        jac[a:b, :, 2 + 2 * k : 4 + 2 * k] = jl
    return y, jac


TRUTH = np.array([2.0, 1.3, 0.5, -1.0, -0.2, 0.8, 0.1, 1.2])
START = np.array([1.6, 1.26, 0.0, -0.7, 0.0, 0.5, 0.0, 1.0])
SIGMA = np.array([0.1, 0.2])


def data(seed, ar=0.0):
    rng = np.random.default_rng(seed)
    e = rng.standard_normal((N_SEG * T.size, 2))
    if ar:
        for k in range(1, e.shape[0]):
            e[k] = ar * e[k - 1] + np.sqrt(1 - ar**2) * e[k]
    return block_model(TRUTH)[0] + SIGMA * e


def test_recovers_truth_and_matches_least_squares():
    """Fixed R: same optimum as scipy.optimize.least_squares to 1e-8 (relative)."""
    z = data(0)
    r = SIGMA**2
    res = estimate_output_error(block_model, z, START, R=r, colored=False)
    ls = least_squares(lambda th: ((z - block_model(th)[0]) / np.sqrt(r)).ravel(), START,
                       xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert res.success, res.message
    np.testing.assert_allclose(res.params, ls.x, rtol=1e-8, atol=1e-10)
    assert np.all(np.abs(res.params - TRUTH) < 4 * res.std_cr)
    # the Cramer-Rao bound is the least-squares covariance (J^T J)^-1
    cov = np.linalg.inv(ls.jac.T @ ls.jac)
    np.testing.assert_allclose(res.std_cr, np.sqrt(np.diag(cov)), rtol=1e-6)


def test_block_and_dense_agree_and_relaxation_estimates_r():
    z = data(1)
    rb = estimate_output_error(block_model, z, START)
    segs = block_model(START)[1].segments
    rd = estimate_output_error(dense_model, z, START, segments=segs)
    rf = estimate_output_error(lambda th: (block_model(th)[0], None), z, START, segments=segs)
    np.testing.assert_allclose(rb.params, rd.params, rtol=1e-10)
    np.testing.assert_allclose(rb.std, rd.std, rtol=1e-8)
    np.testing.assert_allclose(rf.params, rd.params, rtol=1e-7)
    np.testing.assert_allclose(rb.R, SIGMA**2, rtol=0.1)
    np.testing.assert_allclose(rb.rms, np.sqrt(rb.R), rtol=1e-12)
    rms = lambda x: np.sqrt(np.mean(x**2, axis=0))  # noqa: E731
    np.testing.assert_allclose(rb.theil, rms(z - rb.outputs) / (rms(z) + rms(rb.outputs)))
    assert np.all(rb.theil < 0.2)


def test_bounded_variable_holds_and_releases():
    """b bounded below its optimum is held on the bound; a started on a bound is released."""
    z = data(2)
    lo = np.full(8, -np.inf)
    hi = np.full(8, np.inf)
    hi[1] = 1.28  # optimum 1.3 lies above
    lo[0] = START[0]  # a starts on its lower bound, optimum 2.0 is inside
    res = estimate_output_error(block_model, z, START, bounds=(lo, hi))
    assert res.success, res.message
    assert res.params[1] == 1.28 and res.at_bound[1]
    assert res.params[0] > START[0] + 0.1 and not res.at_bound[0]


def test_step_halving_on_bad_start():
    z = data(3)
    bad = START.copy()
    bad[1] = 1.0
    res = estimate_output_error(block_model, z, bad)
    assert any(h["halvings"] > 0 for h in res.history)
    assert res.success and abs(res.params[1] - TRUTH[1]) < 1e-3


def test_cost_that_cannot_be_reduced_stops_with_a_message_the_callback_sees():
    """Sensitivities of the wrong sign: every halved step raises the cost; the fit stops at
    the start with the reason, and the callback got each history entry as it came."""
    x = np.linspace(0.1, 1.0, 50)[:, None]
    z = 2.0 * x + 0.01 * np.random.default_rng(7).normal(size=x.shape)
    seen = []
    res = estimate_output_error(lambda th: (th[0] * x, -x[:, :, None]), z, np.array([1.0]),
                                max_halvings=3, callback=seen.append)
    assert not res.success and "could not be reduced after 3 step halvings" in res.message
    assert res.params[0] == 1.0 and res.iterations == 1
    assert seen == list(res.history) and seen[-1]["halvings"] == 3


def test_non_convergence_and_bad_model():
    z = data(4)
    res = estimate_output_error(block_model, z, START, max_iter=1)
    assert not res.success and "maximum number of iterations" in res.message
    res = estimate_output_error(lambda th: (np.full(z.shape, np.nan), None), z, START)
    assert not res.success and "not finite" in res.message


def test_unidentifiable_parameter_is_named():
    z = data(5)
    names = ["a", "b", "c0", "d0", "c1", "d1", "c2", "d2", "ghost"]

    def model(th):
        y, j = dense_model(th[:8])
        return y, np.concatenate([j, np.zeros(j.shape[:2] + (1,))], axis=2)

    res = estimate_output_error(model, z, np.append(START, 0.0), names=names)
    assert not res.success and "ghost" in res.message

    def collinear(th):
        y, j = dense_model(th[:8] + np.r_[0, 0, th[8], 0, 0, 0, 0, 0])
        return y, np.concatenate([j, j[:, :, 2:3]], axis=2)

    res = estimate_output_error(collinear, z, np.append(START, 0.0), names=names)
    assert not res.success and "c0" in res.message and "ghost" in res.message


def _normalized_errors(ar, seeds=20):
    z_std, z_cr = [], []
    for s in range(seeds):
        res = estimate_output_error(block_model, data(100 + s, ar), START)
        assert res.success
        z_std.append((res.params - TRUTH) / res.std)
        z_cr.append((res.params - TRUTH) / res.std_cr)
    return np.sqrt(np.mean(np.square(z_std))), np.sqrt(np.mean(np.square(z_cr)))


def test_honest_std_white_noise():
    """White noise: (est - truth)/std over 20 seeds x 8 parameters has RMS in [0.6, 1.6]."""
    rms_std, rms_cr = _normalized_errors(0.0)
    assert 0.6 < rms_std < 1.6 and 0.6 < rms_cr < 1.6


def test_honest_std_coloured_noise():
    """AR(1) noise (0.9): the plain bound understates >2x; the corrected std is near honest."""
    rms_std, rms_cr = _normalized_errors(0.9)
    assert rms_cr > 2.0
    assert 0.6 < rms_std < 1.6


def test_correlation_flags_and_theil():
    z = data(6)
    res = estimate_output_error(block_model, z, START)
    assert np.allclose(np.diag(res.correlation), 1.0)
    assert np.allclose(res.correlation, res.correlation.T)
    assert np.all(np.linalg.eigvalsh(res.covariance) > 0)
    for a, b, rho in res.high_correlations:
        assert abs(rho) > 0.9 and a != b
    assert theil_u(np.array([[1.0], [2.0]]), np.array([[1.0], [2.0]]))[0] == 0.0


@pytest.mark.parametrize("kwargs,match", [
    ({"z": np.zeros(5)}, "z must"),
    ({"theta0": np.array([np.nan])}, "theta0"),
    ({"names": ["a"]}, "names"),
    ({"free": np.ones(3, bool)}, "free must"),
    ({"free": np.zeros(8, bool)}, "free must mark"),
    ({"bounds": (np.zeros(8), -np.ones(8))}, "bounds"),
    ({"bounds": (np.full(8, 5.0), np.full(8, 6.0))}, "outside bounds"),
    ({"R": np.array([1.0])}, "R must"),
    ({"max_iter": 0}, "max_iter"),
])
def test_validation(kwargs, match):
    args = {"z": data(7), "theta0": START}
    args.update(kwargs)
    z, th = args.pop("z"), args.pop("theta0")
    with pytest.raises(ValueError, match=match):
        estimate_output_error(block_model, z, th, **args)


def test_model_output_shape_checked():
    with pytest.raises(ValueError, match="model returned outputs"):
        estimate_output_error(lambda th: (np.zeros((3, 2)), None), data(8), START)
    z = data(8)
    z[:, 1] = np.nan
    with pytest.raises(ValueError, match="no valid sample"):
        estimate_output_error(block_model, z, START)


# ----------------------------------------------------------------------------- building blocks
def _normal(seed=9):
    from flowangles.estimation.block_normal import BlockNormal

    z = data(seed)
    y, jac = block_model(START)
    w = np.tile(1.0 / SIGMA**2, (z.shape[0], 1))
    return BlockNormal(jac, w, z - y), dense_model(START)[1], w, z - y


def test_block_normal_equals_dense_algebra():
    """Schur-complement solve, inverse and its diagonal equal the dense ones (1e-10)."""
    ne, dense_jac, w, r = _normal()
    m = np.einsum("nmp,nm,nmq->pq", dense_jac, w, dense_jac)
    np.testing.assert_allclose(ne.dense(), m, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ne.gradient(), np.einsum("nmp,nm,nm->p", dense_jac, w, r),
                               rtol=1e-12)
    free = np.ones(8, bool)
    free[[1, 5]] = False
    idx = np.flatnonzero(free)
    inv = np.zeros((8, 8))
    inv[np.ix_(idx, idx)] = np.linalg.inv(m[np.ix_(idx, idx)])
    np.testing.assert_allclose(ne.inverse(free), inv, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(ne.inverse_diagonal(free), np.diag(inv), rtol=1e-10, atol=1e-14)
    rhs = np.arange(8.0)
    np.testing.assert_allclose(ne.solve(free, rhs), inv @ rhs, rtol=1e-9, atol=1e-12)
    assert ne.identifiability(free, [f"p{i}" for i in range(8)]) == ""


def test_white_noise_levels_and_white_floor():
    """The high-frequency periodogram gives the white-noise level (within 5 %) under a slow
    signal, and counts only the valid samples."""
    from flowangles.estimation.residual_colour import white_noise_levels

    rng = np.random.default_rng(10)
    t = np.arange(4000) * 0.02
    x = np.column_stack([3 * np.sin(0.5 * t) + 0.2 * rng.standard_normal(t.size),
                         0.05 * rng.standard_normal(t.size)])
    sig = white_noise_levels(x, [(0, 2000), (2000, 4000)])
    np.testing.assert_allclose(sig, [0.2, 0.05], rtol=0.05)
    valid = np.ones_like(x, bool)
    valid[:1000] = False
    np.testing.assert_allclose(white_noise_levels(np.where(valid, x, 0.0), [(0, 4000)],
                                                  valid=valid), [0.2, 0.05], rtol=0.08)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_combined_covariance_is_psd_with_the_larger_variances(seed):
    from flowangles.estimation.residual_colour import combine_covariances

    rng = np.random.default_rng(seed)
    a, b = rng.standard_normal((2, 5, 5))
    ca, cb = a @ a.T + 1e-3 * np.eye(5), b @ b.T + 1e-3 * np.eye(5)
    free = np.array([True, True, False, True, True])
    c = combine_covariances(ca, cb, free)
    idx = np.flatnonzero(free)
    np.testing.assert_allclose(np.diag(c)[idx], np.maximum(np.diag(ca), np.diag(cb))[idx])
    assert np.all(c[2] == 0) and np.allclose(c, c.T)
    assert np.linalg.eigvalsh(c[np.ix_(idx, idx)]).min() > -1e-10


def test_blas_threads_are_limited_and_restored():
    from threadpoolctl import threadpool_info

    from flowangles.estimation.blas_threads import limited_blas_threads

    def blas():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas()
    assert before, "numpy's BLAS is not seen"
    with limited_blas_threads(1):
        assert all(n == 1 for n in blas())
        a = np.ones((50, 50))
        assert (a @ a)[0, 0] == 50.0
    assert blas() == before
    with pytest.raises(ValueError, match="n must be >= 1"), limited_blas_threads(0):
        pass


def test_jacobian_product_equals_the_dense_product_with_and_without_the_full_array():
    """block_normal.jacobian_product (S d, S D) against the dense Jacobian it stands for, for a
    BlockJacobian whose blocks are views of one array (segments of different local widths)
    and one of separate blocks."""
    from flowangles.estimation.block_normal import jacobian_product

    rng = np.random.default_rng(5)
    n, m, ns, segs, widths = 90, 3, 4, ((0, 30), (30, 90)), (3, 2)
    full = rng.normal(size=(n, m, ns + max(widths)))
    local = tuple(full[a:b, :, ns:ns + k] for (a, b), k in zip(segs, widths, strict=True))
    p = ns + sum(widths)
    dense = np.zeros((n, m, p))
    dense[:, :, :ns] = full[:, :, :ns]
    o = ns
    for (a, b), blk in zip(segs, local, strict=True):
        dense[a:b, :, o:o + blk.shape[2]] = blk
        o += blk.shape[2]
    views = BlockJacobian(full[:, :, :ns], local, segs, full)
    copies = BlockJacobian(full[:, :, :ns].copy(), tuple(b.copy() for b in local), segs)
    d, dd = rng.normal(size=p), rng.normal(size=(p, 4))
    for jac in (views, copies, dense):
        np.testing.assert_allclose(jacobian_product(jac, d), dense @ d, rtol=0, atol=1e-12)
        np.testing.assert_allclose(jacobian_product(jac, dd), dense @ dd, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- covariance parts
def test_morelli_klein_short_transform_equals_the_definition():
    """The middle matrix of a segment transformed at about n + span (and only the non-zero
    output-column pairs) equals its definition, sum_i sum_j x_i^T w(j-i) rho(j-i) x_j."""
    from flowangles.estimation.residual_colour import _segment_middle, _span

    rng = np.random.default_rng(8)
    n, m, q = 90, 3, 4
    e = rng.standard_normal((n + 6, m))
    r = np.stack([np.convolve(e[:, k], np.ones(k + 2) / (k + 2), "valid")[:n]
                  for k in range(m)], axis=1)  # coloured residuals
    x = rng.standard_normal((n, m, q))
    x[:, 1, 2] = 0.0  # an output a parameter does not touch
    lags = np.arange(-(n - 1), n)
    rho = np.zeros((lags.size, m, m))
    for idx, k in enumerate(lags):
        if k >= 0:
            rho[idx] = r[: n - k].T @ r[k:] / n
        else:
            rho[idx] = (r[-k:].T @ r[: n + k]) / n
    span = _span(np.stack([rho[n - 1 :, a, a] for a in range(m)], axis=1), n)
    assert 2 <= span < n // 2  # the short transform is in play
    want = np.zeros((q, q))
    for i in range(n):
        for j in range(n):
            k = j - i
            wk = max(0.0, 1.0 - abs(k) / (span + 1.0))
            if wk > 0:
                want += wk * x[i].T @ rho[k + n - 1] @ x[j]
    got = _segment_middle(x, r)
    np.testing.assert_allclose(0.5 * (got + got.T), 0.5 * (want + want.T), rtol=1e-10,
                               atol=1e-12 * np.abs(want).max())


def test_input_noise_run_by_run_equals_whole(monkeypatch):
    """A model evaluated by runs of maneuvers gives the input-noise middle matrix and the
    reconstructed flight of the model in one piece."""
    import flowangles.model.fpr_model as fpr
    from flowangles.estimation.input_noise import input_noise_middle
    from flowangles.simulation.synthetic_fpr import synthetic_campaign

    man, _ = synthetic_campaign(np.random.default_rng(21), n_maneuvers=3, duration_s=12.0)
    outputs = ("pda", "pdb", "vtas", "phi", "theta", "psi", "h")
    shared = ["K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "bias_ax", "bias_az"]
    args = (list(man.items()), outputs, shared, {"K_alpha": 0.079, "K_beta": 0.079},
            (8.6, 0.0, 0.5))
    whole = fpr.FprModel(*args)
    monkeypatch.setattr(fpr, "CHUNK_SAMPLES", 700)
    runs = fpr.FprModel(*args)
    assert len(runs._parts) == 3 and not whole._parts
    theta = whole.theta0 + 1e-3
    sigma = np.array([0.02, 0.02, 0.02, 5e-4, 5e-4, 5e-4])
    mids = []
    for model in (whole, runs):
        y, jac = model.evaluate(theta)
        w = np.isfinite(model.z) / np.nanvar(model.z - y, axis=0)
        mids.append(input_noise_middle(model, theta, jac, w, model.free_default, sigma))
    scale = np.sqrt(np.outer(np.diag(mids[0]), np.diag(mids[0])))
    np.testing.assert_allclose(mids[1] / scale, mids[0] / scale, atol=1e-9)
    for k, v in whole.reconstructed(theta).items():
        np.testing.assert_allclose(runs.reconstructed(theta)[k], v, rtol=1e-10, atol=1e-10)


def test_options_grouped_or_by_name_give_the_same_fit():
    from flowangles.estimation.fit_options import ParameterSpace, ResidualModel, StoppingRules

    z = data(9)
    lo, hi = np.full(START.size, -10.0), np.full(START.size, 10.0)
    by_name = estimate_output_error(block_model, z, START, bounds=(lo, hi), colored=False,
                                    max_iter=3)
    grouped = estimate_output_error(block_model, z, START,
                                    parameters=ParameterSpace(bounds=(lo, hi)),
                                    residuals=ResidualModel(colored=False),
                                    stopping=StoppingRules(max_iter=3))
    np.testing.assert_array_equal(by_name.params, grouped.params)
    np.testing.assert_array_equal(by_name.std, grouped.std)
    assert by_name.iterations == grouped.iterations <= 3
    with pytest.raises(TypeError, match="unexpected keyword argument 'maxiter'"):
        estimate_output_error(block_model, z, START, maxiter=3)
    with pytest.raises(TypeError, match="stopping= and its field"):
        estimate_output_error(block_model, z, START, stopping=StoppingRules(), ftol=1e-3)
