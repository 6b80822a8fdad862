"""The time histories of a flow-angle calibration: measured and model outputs of every maneuver.

:func:`fit_histories` takes a :class:`~flowangles.calibration.calibrator.CalibrationResult`
(or the two-step result), the recorded channels and, optionally, the fit without time delays
(paper Eq. 4, the comparison of Fig. 8) and returns one frozen :class:`FitHistories`: the
concatenated samples of the maneuvers, measured (as recorded) and estimated per fitted channel,
the Mach number and the flow angles reconstructed at the probe. The figures
(:mod:`flowangles.calibration.plots`, paper Fig. 8-12) draw it; ``fit_timehistories.npz`` is its
:meth:`FitHistories.arrays` (:func:`flowangles.timehistories.read_timehistories` reads it).
No files here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from flyby.result_fields import frozen

__all__ = ["FitHistories", "fit_histories"]


@dataclass(frozen=True)
class FitHistories:
    """Measured against model outputs of a calibration, the maneuvers one after another.

    Attributes
    ----------
    t : ndarray (N,)
        Sample times [s], increasing within each maneuver.
    names : tuple of str
        Maneuver names, in the order of their rows.
    segments : tuple of (int, int)
        Rows ``[start, stop)`` of each maneuver.
    channels : tuple of str
        The fitted output channels.
    measured, estimated : mapping of str to ndarray (N,)
        Per channel, the recorded signal (NaN where a maneuver does not record it) and the
        model output at the final estimates [SI].
    mach : ndarray (N,)
        Mach number [-] (NaN where it could not be had).
    alpha_deg, beta_deg : ndarray (N,)
        Flow angles reconstructed at the probe [deg].
    nodelay : mapping of str to ndarray (N,)
        Per channel the model output of the fit without time delays (Eq. 4), NaN outside the
        maneuvers it covers; empty without that fit.
    nodelay_names : tuple of str
        The maneuvers the fit without delays covers.
    """

    t: np.ndarray
    names: tuple[str, ...]
    segments: tuple[tuple[int, int], ...]
    channels: tuple[str, ...]
    measured: Mapping[str, np.ndarray]
    estimated: Mapping[str, np.ndarray]
    mach: np.ndarray
    alpha_deg: np.ndarray
    beta_deg: np.ndarray
    nodelay: Mapping[str, np.ndarray] = field(default_factory=dict)
    nodelay_names: tuple[str, ...] = ()

    def __post_init__(self):
        for name in ("measured", "estimated", "nodelay"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    def rows(self, maneuver: str) -> slice:
        """The rows of `maneuver`, else ValueError naming the maneuvers there are."""
        if maneuver not in self.names:
            raise ValueError(f"maneuver {maneuver!r} is not in the time histories "
                             f"({', '.join(self.names)})")
        a, b = self.segments[self.names.index(maneuver)]
        return slice(a, b)

    def nodelay_of(self, maneuver: str, channel: str) -> np.ndarray | None:
        """The fit without delays of `channel` on `maneuver`, or None where it has none."""
        if maneuver not in self.nodelay_names or channel not in self.nodelay:
            return None
        return self.nodelay[channel][self.rows(maneuver)]

    @property
    def nodelay_label(self) -> str | None:
        """How the fit without delays was made (None without one)."""
        if not self.nodelay_names:
            return None
        return f"fit without time delays (Eq. 4), {len(self.nodelay_names)} maneuvers"

    def arrays(self) -> dict[str, np.ndarray]:
        """The layout of ``fit_timehistories.npz``
        (:data:`flowangles.timehistories.TIMEHISTORY_KEYS`): ``t``, ``maneuver``, ``mach``,
        ``alpha_deg``, ``beta_deg``, ``measured_<c>``, ``estimated_<c>``, ``nodelay_<c>``
        and ``nodelay_label`` with the fit without delays, ``maneuvers``, ``channels``."""
        maneuver = np.empty(self.t.size, dtype=object)
        for m, (a, b) in zip(self.names, self.segments, strict=True):
            maneuver[a:b] = m
        out = {"t": self.t.copy(), "maneuver": maneuver.astype(str), "mach": self.mach.copy(),
               "alpha_deg": self.alpha_deg, "beta_deg": self.beta_deg}
        for c in self.channels:
            out[f"measured_{c}"] = self.measured[c]
            out[f"estimated_{c}"] = self.estimated[c]
            if c in self.nodelay:
                out[f"nodelay_{c}"] = self.nodelay[c]
        if self.nodelay_label is not None:
            out["nodelay_label"] = np.asarray(self.nodelay_label)
        out["maneuvers"] = np.asarray(self.names, dtype=str)
        out["channels"] = np.asarray(self.channels, dtype=str)
        return out


def fit_histories(result, maneuvers: Mapping[str, Mapping[str, np.ndarray]],
                  nodelay=None) -> FitHistories:
    """The time histories of `result` against the recorded `maneuvers`.

    Parameters
    ----------
    result : CalibrationResult
        Of :func:`~flowangles.calibration.calibrator.calibrate` or
        :func:`~flowangles.calibration.two_step.two_step_calibrate`.
    maneuvers : mapping of str to mapping of str to ndarray
        The channels the result was estimated from, per maneuver [SI].
    nodelay : CalibrationResult, optional
        The fit without time delays of some of the maneuvers
        (:func:`flowangles.calibration.io.fit_without_delays`).

    Raises
    ------
    ValueError
        A maneuver of the result (or of `nodelay`) missing from `maneuvers`.
    """
    missing = [m for m in result.maneuver_names if m not in maneuvers]
    if missing:
        raise ValueError(f"maneuvers lacks {missing}, maneuvers of the result")
    n = result.t.size
    chans = tuple(result.outputs)
    meas = {c: np.full(n, np.nan) for c in chans}
    for m, (a, b) in zip(result.maneuver_names, result.segments, strict=True):
        for c in chans:
            raw = maneuvers[m].get(c)
            if raw is not None:
                meas[c][a:b] = raw
    est = {c: result.estimation.outputs[:, j] for j, c in enumerate(chans)}
    nod: dict[str, np.ndarray] = {}
    names: tuple[str, ...] = ()
    if nodelay is not None:
        rows = dict(zip(result.maneuver_names, result.segments, strict=True))
        unknown = [m for m in nodelay.maneuver_names if m not in rows]
        if unknown:
            raise ValueError(f"nodelay: maneuvers {unknown} are not in the result")
        names = tuple(nodelay.maneuver_names)
        for c in chans:
            if c not in nodelay.outputs:
                continue
            nod[c] = np.full(n, np.nan)
            j = nodelay.outputs.index(c)
            for m, (a, b) in zip(nodelay.maneuver_names, nodelay.segments, strict=True):
                ra, rb = rows[m]
                nod[c][ra:rb] = nodelay.estimation.outputs[a:b, j]
    return FitHistories(result.t, tuple(result.maneuver_names), tuple(result.segments), chans,
                        meas, est, result.mach, np.degrees(result.reconstructed["alpha"]),
                        np.degrees(result.reconstructed["beta"]), nod, names)
