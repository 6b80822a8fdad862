"""The sensitivities of a model of many segments: shared and per-segment (local) parameters.

A segment's local parameters (a maneuver's initial conditions) touch only its own samples, so
the Jacobian ``dy/dtheta`` of such a model is stored as blocks: the shared columns over every
sample, and each segment's own columns on its own rows (paper Eq. 6-10: the output error
method's sensitivities; several maneuvers with their own initial conditions and shared
calibration parameters). The models (:mod:`flowangles.model.fpr_model`, the diagnosis' effect
models) return it; the estimators (:mod:`flowangles.estimation.block_normal`, which re-exports
it) use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BlockJacobian"]


@dataclass(frozen=True)
class BlockJacobian:
    """Sensitivities of a model with shared and per-segment (local) parameters.

    The parameter vector is ``[shared (n_s), local of segment 0 (n_0), local of segment 1, ...]``.

    Attributes
    ----------
    shared : ndarray, shape (N, m, n_s)
        ``dy/dtheta`` of the shared parameters at every sample.
    local : tuple of ndarray, each (stop_l - start_l, m, n_l)
        ``dy/dtheta`` of segment l's local parameters on its own rows (zero elsewhere).
    segments : tuple of (int, int)
        Row range ``[start, stop)`` of each segment; together they cover the rows in order.
    full : ndarray, shape (N, m, n_s + max n_l), optional
        One array of which ``shared`` and the ``local`` blocks are views (``shared`` its
        first n_s columns, segment l's local block the next n_l columns of its rows): lets
        a segment's rows be used without copying.
    """

    shared: np.ndarray
    local: tuple
    segments: tuple
    full: np.ndarray | None = None
