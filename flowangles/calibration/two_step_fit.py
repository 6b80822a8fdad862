"""Second step of the two-step method: Eq. 5 on the smoothed flow angles, and its covariance.

:class:`Eq5Model` is the model the maximum-likelihood estimator fits
(``pda = K_alpha pdyn(t - tau_q) alpha_deg(t - tau_alpha) + bias_pda``, pdb alike, K per Mach
band optional). :func:`fit_covariance` gives the standard deviations an engineer can stand
behind: the errors of the smoothed flow angles are correlated over each maneuver (their part
common to a maneuver is absorbed by the fitted bias and hides from the residuals), so the
smoother's error covariance (:func:`propagated_covariance`, by the Markov structure of the
smoothed errors) is propagated into the estimates beside the Morelli-Klein correction from the
residuals. The recorded pdyn is a noisy regressor: the tau_q sensitivity ``K alpha dpdyn/dt``
carries the derivative of its smoothed noise, information that is not there (errors in
variables); :func:`pdyn_rate_noise` gives that part's variance, which the covariance takes off
the information (a sandwich about the noise-free information). Arrays in, arrays out.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

from flowangles.calibration.two_step_filter import FlightPathEstimate
from flowangles.estimation.output_error import OutputErrorResult
from flowangles.estimation.residual_colour import morelli_klein_middle
from flowangles.model.delays import DelayOperator
from flowangles.model.fpr_layout import band_name
from flowangles.model.probe import DEG

__all__ = ["Eq5Model", "fit_covariance", "grid_weights", "pdyn_rate_noise",
           "propagated_covariance"]


class Eq5Model:
    """Eq. 5 on the smoothed flow angles: ``theta -> (y (N, 2), dy/dtheta (N, 2, p))``.

    Parameters
    ----------
    t : ndarray (N,)
        Sample times of the concatenated maneuvers [s].
    starts : ndarray of int
        First sample of each maneuver.
    alpha_deg, beta_deg : ndarray (N,)
        Smoothed flow angles at the probe [deg].
    pdyn : ndarray (N,)
        Dynamic pressure [Pa] (smoothed).
    names : sequence of str
        Parameters: ``K_alpha`` (or its Mach bands ``K_alpha_mach1`` ...), ``K_beta``,
        ``bias_pda``, ``bias_pdb`` and optionally ``tau_alpha``, ``tau_beta``, ``tau_q``.
    band : ndarray of int (N,)
        Mach band of each sample (0 without bands).
    method : {"cubic", "linear"}
        Interpolation of the delays.
    """

    def __init__(self, t, starts, alpha_deg, beta_deg, pdyn, names, band, method):
        self.t, self.starts, self.method = t, starts, method
        self.ang = {"alpha": alpha_deg, "beta": beta_deg}
        self.pdyn, self.names, self.band = pdyn, tuple(names), band
        self.col = {n: i for i, n in enumerate(self.names)}
        self.k_cols = {}
        for base in ("K_alpha", "K_beta"):
            cols = [self.col[band_name(base, b)] for b in range(int(band.max()) + 1)
                    if band_name(base, b) in self.col]
            if cols:
                self.k_cols[base] = np.array(cols)

    def gain(self, theta, ang: str) -> np.ndarray:
        """``K * pdyn`` of each sample [Pa/deg] (no delays): d(pda)/d(alpha_deg)."""
        kname = f"K_{ang}"
        k = theta[self.k_cols[kname]][self.band] if kname in self.k_cols else theta[
            self.col[kname]]
        return k * self.pdyn

    def pdyn_gain(self, theta) -> np.ndarray:
        """``d(pda, pdb) / d pdyn`` (N, 2): ``K * alpha_deg(t - tau_alpha)``, beta alike."""
        out = np.zeros((self.t.size, 2))
        for j, ang in enumerate(("alpha", "beta")):
            name = f"tau_{ang}"
            a = (DelayOperator(self.t, theta[self.col[name]], self.starts, self.method).apply(
                self.ang[ang]) if name in self.col else self.ang[ang])
            out[:, j] = self.gain(theta, ang) / self.pdyn * a
        return out

    def __call__(self, theta):
        n, p = self.t.size, len(self.names)
        y, jac = np.zeros((n, 2)), np.zeros((n, 2, p))
        ops = {}

        def op(name):
            if name not in ops:
                ops[name] = DelayOperator(self.t, theta[self.col[name]], self.starts,
                                          self.method) if name in self.col else None
            return ops[name]

        oq = op("tau_q")
        q = oq.apply(self.pdyn) if oq else self.pdyn
        for j, (ang, ch) in enumerate((("alpha", "pda"), ("beta", "pdb"))):
            kname, oa = f"K_{ang}", op(f"tau_{ang}")
            a = oa.apply(self.ang[ang]) if oa else self.ang[ang]
            if kname in self.k_cols:
                k = theta[self.k_cols[kname]][self.band]
                for b, c in enumerate(self.k_cols[kname]):
                    jac[:, j, c] = np.where(self.band == b, q * a, 0.0)
            else:
                k = theta[self.col[kname]]
                jac[:, j, self.col[kname]] = q * a
            y[:, j] = k * q * a + theta[self.col[f"bias_{ch}"]]                  # Eq. 5
            jac[:, j, self.col[f"bias_{ch}"]] = 1.0
            if oa is not None:
                jac[:, j, self.col[f"tau_{ang}"]] = k * q * oa.derivative(self.ang[ang])
            if oq is not None:
                jac[:, j, self.col["tau_q"]] = k * a * oq.derivative(self.pdyn)
        return y, jac


def pdyn_rate_noise(sigma: float, dt: float, window: int, tau: float, method: str) -> float:
    """Variance of ``d pdyn_s(t - tau) / d tau`` due to white noise of std `sigma` [Pa] on the
    recorded pdyn [Pa^2/s^2]: the impulse response of the Savitzky-Golay smoothing (cubic,
    `window` samples; below 5 none) followed by the delay's derivative (:class:`DelayOperator`,
    `method`), squared and summed, times ``sigma^2`` (samples `dt` [s] apart)."""
    w = int(window) if window >= 5 else 1
    n = 4 * w + 9
    h = np.zeros(n)
    h[n // 2] = 1.0
    if w >= 5:
        h = savgol_filter(h, w, 3)
    d = DelayOperator(np.arange(n) * dt, tau, None, method).derivative(h)
    return float(sigma**2 * np.sum(d * d))


def grid_weights(t: np.ndarray, tg: np.ndarray):
    """Indices and weights of the linear interpolation from the steps ``tg`` to ``t``."""
    j = np.clip(np.searchsorted(tg, t, side="right") - 1, 0, max(tg.size - 2, 0))
    if tg.size == 1:
        return j, j, np.zeros(t.size)
    lam = np.clip((t - tg[j]) / (tg[j + 1] - tg[j]), 0.0, 1.0)
    return j, j + 1, lam


def propagated_covariance(js, w, dy, fp: FlightPathEstimate) -> np.ndarray:
    """``sum_ij B_i cov(e_i, e_j) B_j'`` over the filter steps of one maneuver, with
    ``B_j`` the sensitivities ``S' W dy/de`` gathered onto the steps (the interpolation
    weights): the errors of the smoothed flight path propagated into the normal equations."""
    hs = np.einsum("nip,ni,nic->npc", js, w, dy)                        # (N, p, n)
    j0, j1, lam = grid_weights(fp.t, fp.t_filter)
    b = np.zeros((fp.t_filter.size,) + hs.shape[1:])
    np.add.at(b, j0, (1.0 - lam)[:, None, None] * hs)
    np.add.at(b, j1, lam[:, None, None] * hs)
    P, A = fp.smoothed_cov, fp.smoother_gain
    u = np.zeros_like(b[0])
    tot = np.zeros((b.shape[1], b.shape[1]))
    diag = np.zeros_like(tot)
    for k in range(b.shape[0]):
        u = (u @ A[k - 1] if k else u) + b[k]
        bp = b[k] @ P[k]
        tot += u @ P[k] @ b[k].T
        diag += bp @ b[k].T
    return tot + tot.T - diag


def fit_covariance(model: Eq5Model, est: OutputErrorResult, segments, fps, colored: bool,
                   pdyn_rate_var: np.ndarray | None = None):
    """Covariance of the Eq. 5 fit, honest about the errors of the smoothed flow angles.

    The residual ``pda - model`` is the pressure noise plus ``K pdyn`` times the error of the
    smoothed alpha, which is correlated over the whole maneuver (the part common to a
    maneuver is absorbed by the fitted bias and does not show in the residuals). Propagated:
    ``M^-1 [sum_t S_t' W R_noise W S_t + sum_ij B_i cov(e_i, e_j) B_j'] M^-1`` with the
    smoother's error covariances (:func:`propagated_covariance`) and ``R_noise`` the residual
    variance less the flow-angle part. Beside it the Morelli-Klein correction from the
    residuals (what the first step's model does not know); ``std`` is the larger of the two.
    `pdyn_rate_var` (N,) [Pa^2/s^2], the variance of the smoothed pdyn noise's derivative at
    each sample (:func:`pdyn_rate_noise`): the tau_q column's part of the information ``M``
    that comes from it, ``D = sum w (K alpha)^2 var``, is not information about tau_q; the
    outer factors of both sandwiches are ``(M - D)^-1`` (D at most 99 % of M's tau_q term),
    the variance of the estimate linearized about the noise-free sensitivity (Fuller,
    Measurement Error Models).
    Returns the covariance (NaN rows for held parameters) and the parts' standard deviations.
    """
    free = est.free
    th = est.params
    _, jac = model(th)
    valid = np.isfinite(est.residuals)
    w = valid / est.R
    js = jac[:, :, free]
    m_info = np.einsum("nip,ni,niq->pq", js, w, js)
    m_inv = np.linalg.inv(m_info)
    m_out = m_inv                                    # outer factor of the sandwiches
    fnames = [n for n, f in zip(model.names, free, strict=True) if f]
    if pdyn_rate_var is not None and "tau_q" in fnames:
        k = fnames.index("tau_q")
        g = model.pdyn_gain(th)
        fake = float(np.sum(w * g * g * pdyn_rate_var[:, None]))
        m_true = m_info.copy()
        m_true[k, k] -= min(fake, 0.99 * m_info[k, k])
        m_out = np.linalg.inv(m_true)
    gains = np.stack([model.gain(th, "alpha"), model.gain(th, "beta")], axis=1) / DEG
    mid_fp = np.zeros_like(m_inv)
    flow_var = np.zeros(2)
    for (a, b), fp in zip(segments, fps, strict=True):
        dy = gains[a:b, :, None] * fp.flow_jacobian                    # d(pda, pdb) / de
        mid_fp += propagated_covariance(js[a:b], w[a:b], dy, fp)
        j0, j1, lam = grid_weights(fp.t, fp.t_filter)
        pt = ((1.0 - lam)[:, None, None] * fp.smoothed_cov[j0]
              + lam[:, None, None] * fp.smoothed_cov[j1])
        flow_var += np.where(valid[a:b], np.einsum("nij,njk,nik->ni", dy, pt, dy), 0.0).sum(0)
    r_noise = np.maximum(est.R - flow_var / np.maximum(valid.sum(axis=0), 1), 0.05 * est.R)
    mid_noise = np.einsum("nip,ni,niq->pq", js, w * w * r_noise, js)
    c_prop = m_out @ (mid_noise + mid_fp) @ m_out
    if colored:
        r = np.where(valid, est.residuals, 0.0)
        c_mk = m_out @ morelli_klein_middle(js, w, r, segments, int(free.sum()),
                                            np.ones(int(free.sum()), bool)) @ m_out
    else:
        c_mk = m_out @ m_info @ m_out
    s_prop, s_mk = np.sqrt(np.diag(c_prop)), np.sqrt(np.diag(c_mk))
    s = np.maximum(s_prop, s_mk)
    corr = c_prop / np.outer(s_prop, s_prop)
    cov = np.full((th.size, th.size), np.nan)
    cov[np.ix_(free, free)] = corr * np.outer(s, s)
    parts = {"propagated": s_prop, "residuals": s_mk, "cramer_rao": np.sqrt(np.diag(m_inv))}
    return cov, parts
