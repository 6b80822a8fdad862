"""Where a model misses the data: residual statistics against the noise floor, and score tests.

Localisation (:func:`localise`), per output channel and maneuver, of the residuals
``r = z - y`` (NaN where not compared):

- **noise floor** ``sigma_w = sqrt(mean((d2 r)^2) / 6)`` from the second differences: the
  white part of the residual (a smooth model error barely changes from sample to sample);
  ``excess = rms / sigma_w`` is 1 for white residuals and grows with everything the model
  leaves out; the coloured part is
  ``sigma_c = sqrt(rms^2 - sigma_w^2)``. With a noise-floor model (white noise plus the
  integrated input noise, :mod:`flowangles.estimation.imu_noise`) also ``excess_model = rms /
  rms_predicted``. Threshold: ``excess_model > 2`` (without the model ``excess > 2``) is
  *above the floor*. Integrated IMU noise alone gives ``excess`` 1.1-2.5 on the simulated
  campaigns (longer maneuvers more): a coloured residual alone is not yet a finding.
- **Ljung-Box** ``Q = n (n + 2) sum_{k=1}^{L} rho_k^2 / (n - k)``, L = 20 lags, against
  chi-square(L) (p < 0.01: not white), and the **effective sample size**
  ``n_eff = n / (1 + 2 sum_k rho_k)`` (sum up to the first zero crossing of rho).
- **Theil's U** ``rms(z - y) / (rms z + rms y)`` with the bias / variance / covariance
  proportions ``U_M = (mean y - mean z)^2 / MSE``, ``U_S = (s_y - s_z)^2 / MSE``,
  ``U_C = 2 (1 - rho) s_y s_z / MSE`` (they add to 1; a good fit has most in U_C).
- **time windows** of 5 s: the window whose rms is furthest above the floor;
- **frequency bands** 0-0.1, 0.1-0.5, 0.5-2 Hz and 2 Hz-Nyquist: Welch power against the
  white floor's (ratio 1 for white noise), the band with the largest ratio;
- **inputs**: the largest magnitude-squared coherence (Welch, below 2 Hz) and normalized
  cross-correlation (lags within +/-2 s) of the residual with each input channel; coherence
  above ``1 - 0.01^(1/(K-1))`` (K Welch segments) is significant at 1 %.

The score tests of candidate effects against the residual are in
:mod:`flowangles.diagnosis.steps`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["BANDS", "EXCESS_THRESHOLD", "LocalRow", "RecordLayout", "effective_sample_size",
           "ljung_box", "localise", "noise_floor", "theil_split"]

BANDS = ((0.0, 0.1), (0.1, 0.5), (0.5, 2.0), (2.0, np.inf))
EXCESS_THRESHOLD = 2.0
_LB_LAGS = 20


def noise_floor(r: np.ndarray) -> float:
    """White-noise level ``sqrt(mean((d2 r)^2) / 6)`` of a series from its second differences
    (of the finite samples in order: a channel recorded at a lower rate, as held GPS fixes
    masked to their fresh rows, is taken at its own rate): smooth model errors barely enter
    them."""
    r = np.asarray(r, dtype=float)
    d = np.diff(r[np.isfinite(r)], 2)
    return float(np.sqrt(np.mean(d * d) / 6.0)) if d.size > 2 else np.nan


def _acf(r: np.ndarray, nlags: int) -> np.ndarray:
    x = r - r.mean()
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[: nlags + 1]
    return ac / ac[0] if ac[0] > 0 else np.zeros(nlags + 1)


def ljung_box(r: np.ndarray, lags: int = _LB_LAGS) -> tuple[float, float]:
    """Ljung-Box statistic of `r` over `lags` lags and its chi-square p-value."""
    r = np.asarray(r, dtype=float)
    r = r[np.isfinite(r)]
    n = r.size
    if n <= lags + 1:
        raise ValueError(f"r needs more than {lags + 1} finite samples, got {n}")
    rho = _acf(r, lags)[1:]
    q = float(n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, lags + 1))))
    from scipy.stats import chi2  # here: scipy.stats costs 0.3 s to import

    return q, float(chi2.sf(q, lags))


def effective_sample_size(r: np.ndarray) -> float:
    """``n / (1 + 2 sum rho_k)``, the sum up to the first zero crossing of the autocorrelation."""
    r = np.asarray(r, dtype=float)
    r = r[np.isfinite(r)]
    n = r.size
    if n < 3:
        return float(n)
    rho = _acf(r, n - 1)[1:]
    neg = np.flatnonzero(rho <= 0)
    k = neg[0] if neg.size else rho.size
    return float(n / max(1.0, 1.0 + 2.0 * rho[:k].sum()))


def theil_split(z: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Theil's U and its bias, variance and covariance proportions (NaN in z skipped)."""
    ok = np.isfinite(z)
    z, y = np.asarray(z, float)[ok], np.asarray(y, float)[ok]
    mse = float(np.mean((z - y) ** 2))
    den = np.sqrt(np.mean(z * z)) + np.sqrt(np.mean(y * y))
    u = np.sqrt(mse) / den if den > 0 else 0.0
    if mse <= 0:
        return 0.0, 0.0, 0.0, 1.0
    sz, sy = z.std(), y.std()
    rho = float(np.corrcoef(z, y)[0, 1]) if sz > 0 and sy > 0 else 0.0
    um = (y.mean() - z.mean()) ** 2 / mse
    us = (sy - sz) ** 2 / mse
    return float(u), float(um), float(us), float(2 * (1 - rho) * sy * sz / mse)


@dataclass(frozen=True)
class LocalRow:
    """Residual statistics of one channel in one maneuver (see the module docstring)."""

    channel: str
    maneuver: str
    n: int
    rms: float
    floor: float
    excess: float
    coloured: float
    ljung_box: float
    p_white: float
    n_eff: float
    theil: float
    u_bias: float
    u_variance: float
    u_covariance: float
    window: tuple[float, float]
    window_excess: float
    band: tuple[float, float]
    band_excess: float
    input: str
    coherence: float
    coherence_limit: float
    xcorr: float
    xcorr_lag: float
    floor_model: float = float("nan")

    @property
    def excess_model(self) -> float:
        """``rms / floor_model``: against the noise-floor model (white noise plus the
        integrated input noise), NaN without one."""
        return float(self.rms / self.floor_model) if self.floor_model > 0 else float("nan")

    @property
    def above_floor(self) -> bool:
        """``excess_model > 2`` (``excess > 2`` without a noise-floor model)."""
        e = self.excess_model
        return bool((e if np.isfinite(e) else self.excess) > EXCESS_THRESHOLD)

    def as_dict(self) -> dict:
        """JSON-ready form (``band`` upper edge ``None`` for the Nyquist frequency)."""
        out = dict(self.__dict__)
        out["band"] = [self.band[0], None if np.isinf(self.band[1]) else self.band[1]]
        out["window"] = list(self.window)
        out["above_floor"] = self.above_floor
        out["excess_model"] = self.excess_model
        return out


@dataclass(frozen=True)
class RecordLayout:
    """What the rows and columns of a fit's samples are.

    Attributes
    ----------
    t : ndarray (N,)
        Time [s].
    outputs : sequence of str
        The output channels, one per column.
    segments : sequence of (int, int)
        Rows of each maneuver.
    names : sequence of str
        Maneuver names.
    """

    t: np.ndarray
    outputs: Sequence[str]
    segments: Sequence[tuple[int, int]]
    names: Sequence[str]


def localise(layout: RecordLayout, z: np.ndarray, y: np.ndarray, inputs: dict | None = None,
             window_s: float = 5.0, floor_model: np.ndarray | None = None
             ) -> tuple[LocalRow, ...]:
    """Residual statistics per channel and maneuver.

    Parameters
    ----------
    layout : RecordLayout
        Time, output channels, maneuver rows and names (any object with ``t``, ``outputs``,
        ``segments`` and ``names``, as the diagnosis's ``EffectData``).
    z, y : ndarray (N, m)
        Recorded (NaN where not compared) and model outputs.
    inputs : dict of str to ndarray (N,), optional
        Input channels for the coherence and cross-correlation (``q``, ``de`` ...).
    window_s : float
        Window length [s].
    floor_model : ndarray (n_maneuvers, m), optional
        Residual RMS the noise-floor model predicts per maneuver and channel
        (:func:`flowangles.estimation.imu_noise.predicted_rms`).
    """
    t, outputs, segments, names = layout.t, layout.outputs, layout.segments, layout.names
    z, y = np.asarray(z, float), np.asarray(y, float)
    if z.shape != y.shape or z.ndim != 2 or z.shape[1] != len(outputs):
        raise ValueError(f"z and y must have the same shape (N, {len(outputs)}), got "
                         f"{z.shape} and {y.shape}")
    rows = []
    for s_i, ((a, b), man) in enumerate(zip(segments, names, strict=True)):
        tt = t[a:b]
        dt = float(np.median(np.diff(tt)))
        for j, c in enumerate(outputs):
            r = z[a:b, j] - y[a:b, j]
            idx = np.flatnonzero(np.isfinite(r))
            if idx.size < 4 * _LB_LAGS:
                continue
            lo, hi = idx[0], idx[-1] + 1
            rr = r[idx]
            if idx.size > 0.9 * (hi - lo):  # (nearly) every sample: gaps as zeros
                seg, tt_s, dt_s = np.where(np.isfinite(r[lo:hi]), r[lo:hi], 0.0), tt[lo:hi], dt
                sel = slice(lo, hi)
            else:  # a channel at a lower rate (fresh GPS fixes): its own samples
                seg, tt_s = rr, tt[idx]
                dt_s = float(np.median(np.diff(tt_s)))
                sel = idx
            rms = float(np.sqrt(np.mean(rr**2)))
            fl = noise_floor(r)
            fl = fl if fl > 0 else max(rms, 1e-300) * 1e-6
            q, pw = ljung_box(rr)
            u, um, us, uc = theil_split(z[a:b, j], y[a:b, j])
            win = _worst_window(tt_s, seg, fl, window_s)
            band = _worst_band(seg, dt_s, fl)
            inp = _inputs(seg, {k: v[a:b][sel] for k, v in (inputs or {}).items()}, dt_s)
            rows.append(LocalRow(c, man, int(rr.size), rms, fl, rms / fl,
                                 float(np.sqrt(max(rms**2 - fl**2, 0.0))), q, pw,
                                 effective_sample_size(rr), u, um, us, uc, *win, *band, *inp,
                                 float("nan") if floor_model is None else
                                 float(floor_model[s_i, j])))
    return tuple(rows)


def _worst_window(t, r, floor, window_s):
    n = max(4, int(round(window_s / float(np.median(np.diff(t))))))
    best = ((float(t[0]), float(t[-1])), 0.0)
    for k in range(0, max(1, r.size - n + 1), max(1, n // 2)):
        part = r[k:k + n]
        ratio = float(np.sqrt(np.mean(part**2)) / floor)
        if ratio > best[1]:
            best = ((float(t[k]), float(t[min(k + n, r.size) - 1])), ratio)
    return best


def _welch(r: np.ndarray, fs: float, nper: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power density of `r` (as ``scipy.signal.welch``'s defaults: periodic
    Hann window, half-overlapping segments of `nper`, each less its mean), by numpy's FFT:
    frequencies [Hz] and density [unit^2/Hz]."""
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nper) / nper)
    step = nper - nper // 2
    starts = np.arange(0, r.size - nper + 1, step)
    seg = r[starts[:, None] + np.arange(nper)]
    seg = seg - seg.mean(axis=1, keepdims=True)
    pxx = (np.abs(np.fft.rfft(seg * win, axis=1)) ** 2).mean(axis=0) / (fs * (win * win).sum())
    pxx[1:-1 if nper % 2 == 0 else None] *= 2.0
    return np.fft.rfftfreq(nper, 1.0 / fs), pxx


def _worst_band(r, dt, floor):
    fs = 1.0 / dt
    f, pxx = _welch(r, fs, min(512, r.size))
    white = 2.0 * floor**2 / fs  # one-sided density of white noise of variance floor^2
    best = (BANDS[0], 0.0)
    for lo, hi in BANDS:
        sel = (f >= lo) & (f < min(hi, fs / 2 + 1e-9))
        if sel.any():
            ratio = float(np.mean(pxx[sel]) / white)
            if ratio > best[1]:
                best = ((lo, hi), ratio)
    return best


def _segments_fft(x: np.ndarray, nper: int) -> np.ndarray:
    """Hann-windowed FFTs of half-overlapping segments of the rows of x (k, n): (k, K, F)."""
    step = nper // 2
    starts = np.arange(0, x.shape[1] - nper + 1, step)
    idx = starts[:, None] + np.arange(nper)
    seg = x[:, idx]
    seg = seg - seg.mean(axis=2, keepdims=True)
    return np.fft.rfft(seg * np.hanning(nper), axis=2)


def _inputs(r, inputs, dt):
    """Largest coherence (below 2 Hz) and cross-correlation of `r` with the inputs."""
    usable = {k: np.asarray(u, float) for k, u in inputs.items()
              if np.size(u) == r.size and np.all(np.isfinite(u)) and np.std(u) > 0}
    if not usable:
        return "", 0.0, 1.0, 0.0, 0.0
    names = list(usable)
    u = np.stack([usable[k] for k in names])
    nper = min(256, max(16, r.size // 8))
    fr = _segments_fft(r[None], nper)[0]
    fu = _segments_fft(u, nper)
    k_seg = fr.shape[0]
    limit = 1.0 - 0.01 ** (1.0 / max(k_seg - 1, 1))
    f = np.fft.rfftfreq(nper, dt)
    band = (f > 0) & (f < 2.0)
    sxy = np.abs(np.sum(fu * np.conj(fr)[None], axis=1)) ** 2
    sxx = np.sum(np.abs(fu) ** 2, axis=1) * np.sum(np.abs(fr) ** 2, axis=0)[None]
    coh = np.where(sxx > 0, sxy / np.where(sxx > 0, sxx, 1.0), 0.0)[:, band]
    best = int(np.argmax(coh.max(axis=1))) if coh.size else 0
    c_best = float(coh[best].max()) if coh.size else 0.0
    maxlag = int(round(2.0 / dt))
    n = r.size
    rz = r - r.mean()
    uz = u - u.mean(axis=1, keepdims=True)
    size = int(2 ** np.ceil(np.log2(2 * n)))
    full = np.fft.irfft(np.fft.rfft(rz, size)[None] * np.conj(np.fft.rfft(uz, size, axis=1)),
                        size, axis=1)
    lags = np.arange(-maxlag, maxlag + 1)
    part = full[:, lags % size] / (np.linalg.norm(rz) * np.linalg.norm(uz, axis=1)[:, None]
                                   + 1e-300)
    i, k = np.unravel_index(np.argmax(np.abs(part)), part.shape)
    return names[best], c_best, float(limit), float(part[i, k]), float(lags[k] * dt)
