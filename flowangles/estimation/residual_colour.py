"""Standard deviations corrected for coloured residuals (Morelli & Klein, 1997), and their
combination with a model of the input noise.

With correlated residuals the covariance of an output error estimate is not the inverse
information matrix ``M^-1`` but the sandwich

    ``Cov = M^-1 [sum_i sum_j S_i^T R^-1 E(v_i v_j^T) R^-1 S_j] M^-1``,

``S_i`` the sensitivities at sample i. :func:`morelli_klein_middle` forms the middle matrix
from the residual auto- and cross-correlations of each segment (maneuver) -- all pairs of
output channels, not each channel alone -- tapered by a Bartlett lag window, by FFT.
Segments are independent: the middle matrix is block sparse like ``M`` (a segment touches
the shared parameters and its own local ones).

Residuals alone cannot reveal the slow part of an error that the fit absorbed: integrated
IMU noise is a random walk, whose ramp the initial conditions and the accelerometer biases
take up, so Morelli-Klein understates their spread (measured: RMS normalized error 4-4.7 for
``bias_ay``, ``bias_az`` over 20 seeds). The model-based alternative propagates the input
noise (:mod:`flowangles.estimation.input_noise`) and adds the white floor of the measurement noise
(:func:`white_floor_middle`); :func:`combine_covariances` keeps, per parameter, the larger of
the two -- each is honest where the other's assumption fails (unmodelled colour such as
turbulence or noise in pdyn for the first, random walks for the second).
"""

from __future__ import annotations

import numpy as np

from flowangles.estimation.block_normal import BlockJacobian, segment_jacobian

__all__ = ["combine_covariances", "lag_window", "morelli_klein_middle", "white_floor_middle",
           "white_noise_levels"]



def _fast_len(n: int) -> int:
    """Smallest 2^a 3^b 5^c >= n (a length the FFT handles fast; numpy's FFT is used rather
    than scipy's, whose import costs a third of a second of a small calibration)."""
    best = 1 << max(0, int(n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _span(auto: np.ndarray, n: int) -> float:
    """Bartlett window span of a segment from its channels' autocorrelations (n, m), lags
    0 .. n-1: twice the latest first zero crossing, at least 2, at most n/2."""
    with np.errstate(invalid="ignore", divide="ignore"):
        neg = auto <= 0.0
    first = np.where(neg.any(axis=0), neg.argmax(axis=0), n)
    return float(np.clip(2 * first.max(), 2, max(2, n // 2)))


def _bartlett(length: int, span: float) -> np.ndarray:
    """The Bartlett weights ``max(0, 1 - |k| / (span + 1))`` of the circular lags of a
    sequence of `length`, (length, 1, 1)."""
    lag = np.arange(length)
    lag = np.minimum(lag, length - lag)  # circular |k|
    return np.clip(1.0 - lag / (span + 1.0), 0.0, None)[:, None, None]


def lag_window(rho: np.ndarray, n: int) -> np.ndarray:
    """Bartlett lag window of a segment, its length from the channels' correlation times.

    Parameters
    ----------
    rho : ndarray (L, m, m)
        Circular-lag residual correlations of the segment (lags 0 .. L-1, ``L >= 2n - 1``).
    n : int
        Samples of the segment.

    Returns
    -------
    ndarray (L, 1, 1)
        The window spans twice the latest lag at which a channel's autocorrelation first
        crosses zero (at least 2, at most n/2). One window for all channel pairs keeps the
        tapered correlation sequence positive semidefinite (the Bartlett window's transform,
        the Fejer kernel, is non-negative).
    """
    m = rho.shape[1]
    auto = np.stack([rho[:n, a, a] for a in range(m)], axis=1)  # (n, m), lags 0..n-1
    return _bartlett(rho.shape[0], _span(auto, n))


def _segment_middle(x: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``sum_i sum_j x_i^T E[v_i v_j^T] x_j`` of one segment, (q, q): `x` (n, m, q) the
    weighted sensitivities ``R^-1 S``, `r` (n, m) the residuals.

    The window's span comes from the autocorrelations alone (zero-padded to ``2n - 1``);
    the rest needs lags up to the span only, so it is transformed at a length of about
    ``n + span`` (no circular wrap of the lags the window keeps: the same sums, half the
    transform length), and only the channel-column pairs of `x` that are not all zero (an
    output that a parameter does not touch) are transformed.
    """
    n, m, q = x.shape
    full = _fast_len(2 * n - 1)
    v_full = np.fft.rfft(r, full, axis=0)
    auto = np.fft.irfft(np.conj(v_full) * v_full, full, axis=0)[:n] / n
    span = _span(auto, n)
    length = _fast_len(n + int(span))
    v_hat = np.fft.rfft(r, length, axis=0)  # (F, m)
    # rho[k, a, b] = 1/n sum_i v_a(i) v_b(i + k), circular lags, for the pairs a <= b:
    # rho[k, b, a] = rho[-k, a, b], so the tapered spectrum of (b, a) is the conjugate
    ia, ib = np.triu_indices(m)
    rho = np.fft.irfft(np.conj(v_hat[:, ia]) * v_hat[:, ib], length, axis=0) / n
    pairs = np.fft.rfft(rho * _bartlett(length, span)[:, :, 0], axis=0)  # (F, pairs)
    spec = np.empty((pairs.shape[0], m, m), dtype=complex)
    spec[:, ib, ia] = np.conj(pairs)
    spec[:, ia, ib] = pairs  # (F, m, m)
    flat = x.reshape(n, m * q)
    nz = np.flatnonzero(np.any(flat != 0.0, axis=0))
    a_hat = np.zeros((spec.shape[0], m * q), dtype=complex)
    if nz.size:
        a_hat[:, nz] = np.fft.rfft(flat[:, nz], length, axis=0)
    a_hat = a_hat.reshape(-1, m, q)  # (F, m, q)
    c = np.full(a_hat.shape[0], 2.0)
    c[0] = 1.0
    if length % 2 == 0:
        c[-1] = 1.0
    pa = np.matmul(spec, np.conj(a_hat))  # (F, m, q)
    lhs = (a_hat * c[:, None, None]).reshape(-1, q)
    return np.real(lhs.T @ pa.reshape(-1, q)) / length


def morelli_klein_middle(jac, w: np.ndarray, r: np.ndarray, segments, p: int,
                         free: np.ndarray) -> np.ndarray:
    """``sum_i sum_j S_i^T R^-1 E[v_i v_j^T] R^-1 S_j`` summed over segments (p, p).

    Parameters
    ----------
    jac : BlockJacobian or ndarray (N, m, p)
    w : ndarray (N, m)
        ``1/R_jj`` on valid samples, 0 elsewhere.
    r : ndarray (N, m)
        Residuals (0 where not valid).
    segments : sequence of (int, int)
        Independent segments (taken from `jac` when it is a BlockJacobian).
    p : int
        Number of parameters.
    free : ndarray of bool (p,)

    Notes
    -----
    ``E[v_i v_j^T]`` comes from the residual correlations of the segment, tapered by
    :func:`lag_window`; without a window the sum over all lags of the sample correlations
    collapses for slowly varying sensitivities (a residual orthogonal to a constant has a
    zero periodogram at zero frequency).
    """
    mid = np.zeros((p, p))
    block = isinstance(jac, BlockJacobian)
    ns = jac.shared.shape[2] if block else p
    offset = ns
    segs = jac.segments if block else tuple(segments)
    for seg, (a, b) in enumerate(segs):
        if block:
            nl = jac.local[seg].shape[2]
            cols = np.concatenate([np.arange(ns), offset + np.arange(nl)])
            s = segment_jacobian(jac, seg)
            offset += nl
        else:
            cols = np.arange(p)
            s = jac[a:b]
        sel = free[cols]
        cols = cols[sel]
        if cols.size == 0:
            continue
        blk = _segment_middle(s[:, :, sel] * w[a:b, :, None], r[a:b])
        mid[np.ix_(cols, cols)] += 0.5 * (blk + blk.T)
    return mid


def white_noise_levels(x: np.ndarray, segments, band: tuple[float, float] = (0.6, 1.0),
                       valid: np.ndarray | None = None, pool: str = "all") -> np.ndarray:
    """White-noise standard deviation of each column of `x` from its high-frequency power.

    Parameters
    ----------
    x : ndarray (N, k)
        Sampled signals (several segments concatenated); zeros where not `valid`.
    segments : sequence of (int, int)
        Row ranges of the segments (each analysed alone, its end-to-end trend removed).
    band : (float, float)
        Frequency band as fractions of the Nyquist frequency.
    valid : ndarray of bool (N, k), optional
        Samples that carry a value; the power is scaled up by the fraction valid.
    pool : {"all", "clean"}
        How the segments' band powers are pooled per column. ``"all"``: every segment's
        frequencies alike. ``"clean"``: only the segments whose band power is, within three
        standard errors, that of the quietest segment (see Notes).

    Returns
    -------
    ndarray (k,)
        ``sigma`` [unit of x]: for white noise of variance ``sigma^2`` the periodogram
        ``|X_f|^2 / n`` has mean ``sigma^2`` at every frequency.

    Notes
    -----
    A sensor's white noise is the same in every segment, while the motion it records adds
    power to the band, never takes it away: at a low recording rate the band reaches down
    to where the aircraft moves (at 10 Hz, 3 to 5 Hz; the vertical acceleration of a
    dynamic maneuver has there about the power of 0.011 m/s^2 white noise). ``"clean"``
    drops the segments whose band power exceeds the quietest segment's by more than
    ``3 sqrt(se_s^2 + se_min^2)`` (``se = P / sqrt(frequencies)``, the standard error of a
    mean of periodogram values), so calm segments (a steady sideslip) set the level; where
    all segments are alike it is ``"all"``.
    """
    if pool not in ("all", "clean"):
        raise ValueError(f"pool must be 'all' or 'clean', got {pool!r}")
    rows_p, rows_c = [], []
    for a, b in segments:
        n = b - a
        if n < 16:
            continue
        seg = x[a:b] - np.linspace(x[a], x[b - 1], n)
        spec = np.abs(np.fft.rfft(seg, axis=0)) ** 2 / n
        f = np.arange(spec.shape[0]) / (spec.shape[0] - 1)
        sel = (f >= band[0]) & (f <= band[1])
        frac = np.ones(x.shape[1]) if valid is None else valid[a:b].mean(axis=0)
        rows_p.append(spec[sel].sum(axis=0) / np.where(frac > 0, frac, np.inf))
        rows_c.append(int(sel.sum()) * (frac > 0))
    if not rows_p:
        return np.zeros(x.shape[1])
    power, count = np.array(rows_p), np.array(rows_c, dtype=float)  # (segments, k)
    if pool == "clean":
        with np.errstate(invalid="ignore", divide="ignore"):
            level = power / count  # mean periodogram per segment (NaN where not counted)
            se = level / np.sqrt(count)
            lo = np.argmin(np.where(count > 0, level, np.inf), axis=0)
            cols = np.arange(x.shape[1])
            tol = 3.0 * np.sqrt(se**2 + se[lo, cols] ** 2)
            keep = (count > 0) & (level - level[lo, cols] <= tol)
        power, count = np.where(keep, power, 0.0), np.where(keep, count, 0.0)
    return np.sqrt(power.sum(axis=0) / np.maximum(count.sum(axis=0), 1))


def white_floor_middle(jac, valid: np.ndarray, rr: np.ndarray, r: np.ndarray,
                       segments) -> np.ndarray:
    """``S^T R^-1 R_w R^-1 S`` (p, p): the white part ``R_w`` of the residuals.

    ``R_w`` per channel is the high-frequency level of its residuals
    (:func:`white_noise_levels`), at most the residual variance ``rr``: the measurement noise
    without the slow errors the input noise makes.
    """
    from flowangles.estimation.block_normal import BlockNormal

    r_w = np.minimum(white_noise_levels(r, segments, valid=valid) ** 2, rr)
    return BlockNormal(jac, valid * r_w / rr**2, r).dense()


def combine_covariances(cov_a: np.ndarray, cov_b: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Per parameter the larger variance of two covariance estimates, as one PSD matrix.

    ``D^1/2 C D^1/2`` with ``D = max(diag(cov_a), diag(cov_b))`` and ``C`` the correlation
    matrix of ``(cov_a + cov_b) / 2`` (positive semidefinite as a sum of such).
    """
    idx = np.flatnonzero(free)
    out = np.zeros_like(cov_a)
    a, b = cov_a[np.ix_(idx, idx)], cov_b[np.ix_(idx, idx)]
    mean = 0.5 * (a + b)
    s = np.sqrt(np.clip(np.diag(mean), 1e-300, None))
    corr = mean / np.outer(s, s)
    d = np.sqrt(np.maximum(np.diag(a), np.diag(b)).clip(0, None))
    out[np.ix_(idx, idx)] = corr * np.outer(d, d)
    return out
