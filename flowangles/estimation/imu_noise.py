"""The noise floor of a flight-path reconstruction: white output noise plus integrated input noise.

The output error method treats the measured accelerations and rates as exact, but their noise
integrates into the reconstructed velocity and attitude: random walks that colour the residuals
of even a perfect model, at low frequency, where they mimic biases and drifts. A residual-based
covariance (Morelli & Klein) underestimates that colour for slowly varying sensitivities (the
fit removes the very components of the random walk it would need), so the diagnosis also uses
this model of the floor:

- each input channel's white noise ``sigma_u = sqrt(mean((d2 u)^2) / 6)`` from its second
  differences (smooth aircraft motion barely enters them), per maneuver, for ``ax..az``,
  ``p..r`` and ``pdyn``;
- :func:`input_noise_outputs`: ``n_draws`` Monte Carlo draws of that noise added to the inputs
  and propagated through the model, ``e_k = y(u + n_k) - y(u)`` (N, m) each;
- :func:`noise_middle`: the covariance of the score ``S^T W e`` under the floor,
  ``S^T W Sigma_w W S + mean_k (S^T W e_k)(S^T W e_k)^T``, with ``Sigma_w`` the outputs' white
  noise (second differences of the residual).

The sandwich ``M^-1 [noise_middle] M^-1`` is then the covariance of the estimates under the
floor, and ``A [noise_middle] A^T`` that of an efficient score.
"""

from __future__ import annotations

import numpy as np

from flowangles.estimation.block_normal import (
    BlockJacobian,
    BlockNormal,
    jacobian_product,
    segment_jacobian,
)
from flowangles.estimation.residual_analysis import noise_floor
from flowangles.model.fpr_layout import INPUTS
from flowangles.model.fpr_model import FprModel

__all__ = ["floor_sigma", "input_noise_outputs", "jacobian_vector", "noise_middle",
           "predicted_rms", "white_variance"]

NOISY_INPUTS = tuple(INPUTS) + ("pdyn",)


def floor_sigma(x: np.ndarray) -> float:
    """White-noise standard deviation of a series from its second differences (NaN skipped;
    0 for fewer than 3 finite differences)."""
    s = noise_floor(x)
    return s if np.isfinite(s) else 0.0


def white_variance(residuals: np.ndarray, segments) -> np.ndarray:
    """Per sample and channel (N, m) the white-noise variance of the residual, per maneuver."""
    r = np.asarray(residuals, dtype=float)
    out = np.zeros(r.shape)
    for a, b in segments:
        for j in range(r.shape[1]):
            out[a:b, j] = floor_sigma(r[a:b, j]) ** 2
    return out


def input_noise_outputs(data, spec, theta_base: np.ndarray, start: dict, n_draws: int = 48,
                        seed: int = 0, keep: range | None = None) -> np.ndarray:
    """Output perturbations (n_draws, N, m) from white noise on the inputs.

    Parameters
    ----------
    data : flowangles.diagnosis.effect_models.EffectData
    spec : flowangles.diagnosis.effect_models.ModelSpec
        The model whose flight-path reconstruction propagates the noise (its extra terms
        are left out: they change the propagation only to second order).
    theta_base : ndarray
        FprModel parameter vector at which the outputs are evaluated.
    start : dict
        Start values of the FprModel's shared parameters (K ...).
    n_draws : int
    seed : int
    keep : range, optional
        Only these draws (len(keep), N, m), the same as the whole set's (every draw's noise
        is drawn in turn, the others' not propagated): parts of one set in several processes.
    """
    if int(n_draws) < 2:
        raise ValueError(f"n_draws must be >= 2, got {n_draws!r}")
    rng = np.random.default_rng(seed)
    sig = {(name, c): floor_sigma(ch[c]) for name, ch in data.maneuvers
           for c in NOISY_INPUTS if c in ch}

    # one model; each draw swaps its inputs (the layout and the delays are the draws' alike)
    base = FprModel(list(data.maneuvers), data.outputs, spec.shared, start,
                    data.probe_position_m, data.imu_position_m, data.gps_antenna_m,
                    still_air=not spec.wind, conventions=data.conventions)
    y0 = base.evaluate(theta_base, False)[0]
    keep = range(int(n_draws)) if keep is None else keep
    out = np.empty((len(keep),) + y0.shape)
    for k in range(max(keep, default=-1) + 1):
        mans = []
        for name, ch in data.maneuvers:
            ch = dict(ch)
            for c in NOISY_INPUTS:
                if c in ch:
                    ch[c] = ch[c] + rng.normal(0.0, sig[(name, c)], ch[c].shape)
            mans.append((name, ch))
        if k in keep:
            out[keep.index(k)] = base.with_inputs(mans).evaluate(theta_base, False)[0] - y0
    return out


def _jt(jac, draws: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``S^T (W e_k)`` for the draws ``e_k`` (K, N, m), NaN taken as 0: (K, p); segment by
    segment, one matrix product each (no copy of the draws)."""
    k = draws.shape[0]
    if not isinstance(jac, BlockJacobian):
        v = np.nan_to_num(draws) * w[None]
        return v.reshape(k, -1) @ jac.reshape(-1, jac.shape[2])
    ns = jac.shared.shape[2]
    shared, local = np.zeros((k, ns)), []
    for seg, (a, b) in enumerate(jac.segments):
        s = segment_jacobian(jac, seg)
        v = np.nan_to_num(draws[:, a:b]) * w[None, a:b]
        prod = v.reshape(k, -1) @ s.reshape(-1, s.shape[2])
        shared += prod[:, :ns]
        local.append(prod[:, ns:])
    return np.concatenate([shared, *local], axis=1)


def noise_middle(jac, w: np.ndarray, white: np.ndarray, draws: np.ndarray | None) -> np.ndarray:
    """Covariance (p, p) of ``S^T W e`` under the floor (see the module docstring).

    Parameters
    ----------
    jac : BlockJacobian or ndarray (N, m, p)
    w : ndarray (N, m)
        Weights ``1/R_jj`` on compared samples, 0 elsewhere.
    white : ndarray (N, m)
        White output-noise variances.
    draws : ndarray (K, N, m), optional
        Input-noise output perturbations (:func:`input_noise_outputs`).
    """
    mid = BlockNormal(jac, w * w * white, np.zeros_like(w)).dense()
    if draws is not None and len(draws):
        b = _jt(jac, draws, w)
        b = b - b.mean(axis=0)
        mid = mid + b.T @ b / (len(draws) - 1)
    return mid


def predicted_rms(jac, w: np.ndarray, cov: np.ndarray, white: np.ndarray,
                  draws: np.ndarray, segments) -> np.ndarray:
    """Residual RMS (n_segments, m) the noise floor predicts after the fit.

    Each draw ``e_k`` less its least-squares projection on the model, ``e_k - S M^-1 S^T W
    e_k``, plus the white variance.

    Parameters
    ----------
    jac : BlockJacobian or ndarray (N, m, p)
        Sensitivities at the fit.
    w : ndarray (N, m)
        ``1/R_jj`` on compared samples, 0 elsewhere.
    cov : ndarray (p, p)
        ``M^-1`` on the free parameters (0 elsewhere).
    white : ndarray (N, m)
    draws : ndarray (K, N, m)
    segments : sequence of (int, int)
    """
    d = _jt(jac, draws, w) @ cov.T  # (K, p): the fitted parameter change of each draw
    fitted = jacobian_product(jac, d.T)  # (N, m, K): all draws in one product
    ok = w > 0
    out = np.zeros((len(segments), w.shape[1]))
    for s, (a, b) in enumerate(segments):
        n = np.maximum(ok[a:b].sum(axis=0), 1)
        res = np.nan_to_num(draws[:, a:b]) - np.moveaxis(fitted[a:b], 2, 0)
        var = (np.where(ok[a:b][None], res, 0.0) ** 2).sum(axis=(0, 1)) / (
            n * draws.shape[0])
        out[s] = np.sqrt(var + (np.where(ok[a:b], white[a:b], 0.0)).sum(axis=0) / n)
    return out


def jacobian_vector(jac, d: np.ndarray) -> np.ndarray:
    """``S d`` (N, m) for a BlockJacobian or a dense (N, m, p) Jacobian and a parameter
    vector `d` (p,) (:func:`flowangles.estimation.block_normal.jacobian_product`)."""
    return jacobian_product(jac, d)
