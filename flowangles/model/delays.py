"""Continuous time delays: a signal evaluated at ``t - tau`` (the paper's delay matrices, Eq. 9).

A recorded signal that lags by ``tau > 0`` is modelled as ``y_recorded(t) = y(t - tau)``. The
model output ``y`` is known on the sample grid ``t``; its value between samples comes from a
cubic Hermite interpolant (Catmull-Rom slopes, C1) or from linear interpolation. The delay is
a linear operator on the samples, so the same operator applies to the sensitivities of ``y``,
and its derivative with respect to ``tau`` is another linear operator.

Queries before the first sample (or after the last, for ``tau < 0``) hold the end value; there
the derivative with respect to ``tau`` is zero.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DelayOperator", "delay_signal"]

_METHODS = ("cubic", "linear")


class DelayOperator:
    """Linear operator ``y -> y(t - tau)`` on a sample grid, with its ``tau`` derivative.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s], strictly increasing within each segment.
    tau : float
        Time delay [s]; positive means the recorded signal lags.
    starts : sequence of int, optional
        First sample index of each segment (maneuver) of a concatenated grid; the delay never
        reaches across a segment boundary. Default: one segment.
    method : {"cubic", "linear"}
        Interpolation between samples.
    """

    def __init__(self, t: np.ndarray, tau: float, starts=None, method: str = "cubic") -> None:
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"t must be a 1-D array of at least 2 samples, got shape {t.shape}")
        if not np.isfinite(tau):
            raise ValueError(f"tau must be finite, got {tau!r}")
        if method not in _METHODS:
            raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
        n = t.size
        starts = np.array([0] if starts is None else list(starts), dtype=int)
        bounds = np.append(starts, n)
        if starts[0] != 0 or np.any(np.diff(bounds) < 2):
            raise ValueError(
                f"starts must begin at 0 and leave >= 2 samples per segment, got {starts}")
        lo = np.repeat(bounds[:-1], np.diff(bounds))  # first index of each sample's segment
        hi = np.repeat(bounds[1:] - 1, np.diff(bounds))  # last index
        if np.any(np.diff(t)[np.diff(lo) == 0] <= 0):
            raise ValueError("t must be strictly increasing within each segment")
        t_lo, t_hi = t[lo], t[hi]
        s = t - float(tau)
        inside = (s > t_lo) & (s < t_hi)
        s = np.clip(s, t_lo, t_hi)
        # interval i with t[i] <= s < t[i+1], looked up within each segment: the clocks of
        # concatenated maneuvers may restart, overlap or run backwards between segments
        i = np.empty(n, dtype=int)
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            i[a:b] = a + np.searchsorted(t[a:b], s[a:b], side="right") - 1
        i = np.clip(i, lo, hi - 1)
        i1 = i + 1
        t_i, t_i1 = t[i], t[i1]
        h = t_i1 - t_i
        u = (s - t_i) / h
        self.tau = float(tau)
        self.n = n
        # weights and indices (k, N): one contiguous row per interpolation node
        if method == "linear":
            self._idx = np.stack([i, i1])
            self._w = np.stack([1.0 - u, u])
            dw = np.stack([-1.0 / h, 1.0 / h])
        else:
            a = np.maximum(i - 1, lo)
            b = np.minimum(i + 2, hi)
            u2 = u * u
            u3 = u2 * u
            h00, h01 = 2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2
            h10, h11 = u3 - 2 * u2 + u, u3 - u2
            d00, d01 = (6 * u2 - 6 * u) / h, (-6 * u2 + 6 * u) / h
            d10, d11 = (3 * u2 - 4 * u + 1) / h, (3 * u2 - 2 * u) / h
            c1 = h / (t_i1 - t[a])  # slope at i uses samples a, i+1
            c2 = h / (t[b] - t_i)  # slope at i+1 uses samples i, b
            self._idx = np.stack([a, i, i1, b])
            self._w = np.stack([-h10 * c1, h00 - h11 * c2, h01 + h10 * c1, h11 * c2])
            dw = np.stack([-d10 * c1, d00 - d11 * c2, d01 + d10 * c1, d11 * c2])
        # d/dtau = -d/ds; zero where the query was clamped to an end of the segment
        self._dw = -dw * inside

    def _gather(self, w: np.ndarray, y: np.ndarray, scale=None) -> np.ndarray:
        """Rows ``sum_k w[k, i] y[idx[k, i]]``: a banded operator of a few weights a row
        (times ``scale[i]`` when given, folded into the weights)."""
        y = np.asarray(y, dtype=float)
        if y.shape[0] != self.n:
            raise ValueError(f"y must have {self.n} samples on its first axis, got {y.shape}")
        if scale is not None:
            scale = np.asarray(scale, dtype=float)
            if scale.shape != (self.n,):
                raise ValueError(f"scale must have shape ({self.n},), got {scale.shape}")
            w = w * scale
        flat = y.reshape(self.n, -1)
        # np.take of whole rows: a third of the time of fancy indexing
        out = w[0, :, None] * np.take(flat, self._idx[0], axis=0)
        for k in range(1, w.shape[0]):
            out += w[k, :, None] * np.take(flat, self._idx[k], axis=0)
        return out.reshape(y.shape)

    def apply(self, y: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """Return ``y(t - tau)`` for samples on the first axis of ``y`` (any trailing shape);
        with `scale` (N,), ``scale[i] * y(t_i - tau)`` in the same pass."""
        return self._gather(self._w, y, scale)

    def derivative(self, y: np.ndarray) -> np.ndarray:
        """Return ``d y(t - tau) / d tau`` [units of y per s] (``-dy/dt`` at ``t - tau``)."""
        return self._gather(self._dw, y)


def delay_signal(
    t: np.ndarray, y: np.ndarray, tau: float, method: str = "cubic"
) -> tuple[np.ndarray, np.ndarray]:
    """Delay a sampled signal: ``y(t - tau)`` and its derivative with respect to ``tau``.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s], strictly increasing.
    y : ndarray, shape (N, ...)
        Signal samples (any unit).
    tau : float
        Delay [s]; ``tau > 0`` means the returned signal lags ``y``.
    method : {"cubic", "linear"}
        Interpolation between samples.

    Returns
    -------
    delayed : ndarray, shape of ``y``
        ``y(t - tau)``, holding the end value outside the record.
    d_dtau : ndarray, shape of ``y``
        Derivative of ``delayed`` with respect to ``tau`` [unit of y / s].
    """
    op = DelayOperator(t, tau, method=method)
    return op.apply(y), op.derivative(y)
