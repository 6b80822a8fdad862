"""The time histories of a flow-angle calibration: measured and model outputs of every maneuver.

:func:`fit_histories` takes a :class:`~flowangles.calibration.calibrator.CalibrationResult`
(or the two-step result), the recorded channels and, optionally, the fit without time delays
(paper Eq. 4, the comparison of Fig. 8) and returns one frozen :class:`FitHistories`: the
concatenated samples of the maneuvers, measured (as recorded) and estimated per fitted channel,
the Mach number and the flow angles reconstructed at the probe. The figures
(:mod:`flowangles.calibration.plots`, paper Fig. 8-12) and the report draw it. It is the one
type of the time-history files, ``fit_timehistories.npz`` and the wind box's
``windbox_timehistories.npz``: :meth:`FitHistories.arrays` gives a file's arrays and
:meth:`FitHistories.from_arrays` checks them and builds the type back;
:mod:`flowangles.timehistories` writes and reads the files. No files here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flyby.result_fields import frozen

__all__ = ["LAYOUT", "FitHistories", "fit_histories"]


LAYOUT = {
    "t": "time on the flight-data clock (N,) [s], increasing within each maneuver",
    "maneuver": "maneuver name of each sample (N,), str (as in campaign.toml); each maneuver "
                "one run of rows",
    "measured_<channel>": "recorded output (N,) [SI], e.g. measured_pda",
    "estimated_<channel>": "model output at the final estimates (N,) [SI]",
    "nodelay_<channel>": "optional: model output without time delays (N,) [SI]",
    "nodelay_label": "optional scalar str: how nodelay_* was made",
    "mach": "optional (N,) [-]: Mach number, for the overview",
    "alpha_deg": "optional (N,) [deg]: angle of attack reconstructed at the probe",
    "beta_deg": "optional (N,) [deg]: angle of sideslip reconstructed at the probe",
    "maneuvers": "optional (M,) str: the maneuver names in the order of their rows",
    "channels": "optional (C,) str: the channel order",
}
"""Arrays of ``fit_timehistories.npz`` / ``windbox_timehistories.npz`` (:meth:`FitHistories.
arrays` and :meth:`FitHistories.from_arrays`; ``numpy.savez``, no pickled objects). A channel
is drawn when both its ``measured_`` and ``estimated_`` are there; NaN marks samples without
a value. Other arrays (the wind box's per-maneuver ``<m>/...``) may stand beside them."""

_OPTIONAL_SAMPLES = ("mach", "alpha_deg", "beta_deg")


@dataclass(frozen=True)
class FitHistories:
    """Measured against model outputs of a fit, the maneuvers one after another.

    The one type of ``fit_timehistories.npz`` (the flow-angle calibration) and
    ``windbox_timehistories.npz`` (the wind box): built from a result by :func:`fit_histories`
    (or by :func:`flowangles.windbox.io.timehistory_arrays`), written and read back by
    :mod:`flowangles.timehistories`, drawn by :mod:`flowangles.calibration.plots` and the report.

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
    mach : ndarray (N,) or None
        Mach number [-] (NaN where it could not be had).
    alpha_deg, beta_deg : ndarray (N,) or None
        Flow angles reconstructed at the probe [deg].
    nodelay : mapping of str to ndarray (N,)
        Per channel the model output of the fit without time delays (Eq. 4), NaN outside the
        maneuvers it covers; empty without that fit.
    nodelay_names : tuple of str
        The maneuvers the fit without delays covers.
    nodelay_label : str or None
        How the fit without delays was made (the figures' legend); None without one.
    """

    t: np.ndarray
    names: tuple[str, ...]
    segments: tuple[tuple[int, int], ...]
    channels: tuple[str, ...]
    measured: Mapping[str, np.ndarray]
    estimated: Mapping[str, np.ndarray]
    mach: np.ndarray | None = None
    alpha_deg: np.ndarray | None = None
    beta_deg: np.ndarray | None = None
    nodelay: Mapping[str, np.ndarray] = field(default_factory=dict)
    nodelay_names: tuple[str, ...] = ()
    nodelay_label: str | None = None

    def __post_init__(self):
        for name in ("measured", "estimated", "nodelay"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    @property
    def maneuvers(self) -> tuple[str, ...]:
        """The maneuver names in the order of their rows (:attr:`names`)."""
        return self.names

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

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of the file (:data:`LAYOUT`), in this order: ``t``, ``maneuver``,
        ``mach``, ``alpha_deg``, ``beta_deg`` (those there are), per channel ``measured_<c>``,
        ``estimated_<c>`` and ``nodelay_<c>``, then ``nodelay_label`` (with a label),
        ``maneuvers`` and ``channels``."""
        maneuver = np.empty(self.t.size, dtype=object)
        for m, (a, b) in zip(self.names, self.segments, strict=True):
            maneuver[a:b] = m
        out = {"t": self.t.copy(), "maneuver": maneuver.astype(str)}
        for k in _OPTIONAL_SAMPLES:
            if getattr(self, k) is not None:
                out[k] = getattr(self, k).copy()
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

    @classmethod
    def from_samples(cls, t, maneuver, measured: Mapping[str, Any],
                     estimated: Mapping[str, Any], nodelay: Mapping[str, Any] | None = None,
                     nodelay_label: str | None = None, mach=None) -> FitHistories:
        """Time histories from samples: `maneuver` names the maneuver of each sample.

        Parameters
        ----------
        t : array_like (N,)
            Sample times [s].
        maneuver : array_like of str (N,)
            Maneuver name of each sample; each maneuver one run of consecutive samples.
        measured, estimated : dict of str to array_like (N,)
            Recorded and model outputs per channel [SI]; the same channels in both.
        nodelay : dict, optional
            Model outputs without time delays [SI], for channels of `measured`; NaN outside
            the maneuvers they cover.
        nodelay_label : str, optional
            How `nodelay` was made (the figures' legend); default "without time delays".
        mach : array_like (N,), optional
            Mach number [-].

        Raises
        ------
        ValueError
            Naming the argument: channels that differ, an array of another length than `t`,
            a maneuver whose samples are not consecutive.
        """
        if set(measured) != set(estimated):
            raise ValueError(f"measured and estimated must name the same channels, got "
                             f"{sorted(measured)} and {sorted(estimated)}")
        arrays: dict[str, Any] = {"t": t, "maneuver": maneuver}
        if mach is not None:
            arrays["mach"] = mach
        for prefix, d in (("measured_", measured), ("estimated_", estimated),
                          ("nodelay_", nodelay or {})):
            arrays.update((prefix + k, v) for k, v in d.items())
        if nodelay:
            arrays["nodelay_label"] = nodelay_label or "without time delays"
        return cls.from_arrays(arrays, "time histories")

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Any], source: str = "time histories"
                    ) -> FitHistories:
        """The time histories of the arrays of a file (:data:`LAYOUT`), checked once.

        Parameters
        ----------
        arrays : mapping of str to array_like
            As :meth:`arrays` gives them (others, such as the wind box's ``<m>/...``, are
            left alone).
        source : str
            What the arrays are (the file's path), named in every error.

        Raises
        ------
        ValueError
            Naming `source` and the array that is missing or wrong: no ``t`` or
            ``maneuver``, a shape unlike that of ``t``, a maneuver whose rows are not
            consecutive, ``maneuvers`` or ``channels`` not matching the rest, no channel with
            both ``measured_`` and ``estimated_``.
        """
        for k in ("t", "maneuver"):
            if k not in arrays:
                raise ValueError(f"{source}: array {k!r} missing (time histories hold t, "
                                 f"maneuver, measured_<channel>, estimated_<channel>)")
        t = np.asarray(arrays["t"], dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"{source}: 't' must be 1-D with at least 2 samples, got shape "
                             f"{t.shape}")

        def samples(k: str) -> np.ndarray:
            try:
                a = np.asarray(arrays[k], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{source}: {k!r} is not numeric") from None
            if a.shape != t.shape:
                raise ValueError(f"{source}: {k!r} has shape {a.shape}, 't' has {t.shape}")
            return a

        man = np.asarray(arrays["maneuver"]).astype(str)
        if man.shape != t.shape:
            raise ValueError(f"{source}: 'maneuver' has shape {man.shape}, 't' has {t.shape}")
        starts = np.flatnonzero(np.r_[True, man[1:] != man[:-1]])
        names = tuple(man[starts].tolist())
        if len(set(names)) != len(names):
            again = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"{source}: 'maneuver': the rows of {', '.join(again)} are not "
                             f"consecutive (each maneuver one run of rows)")
        segments = tuple(zip(starts.tolist(), np.r_[starts[1:], t.size].tolist(), strict=True))
        listed = tuple(np.atleast_1d(arrays.get("maneuvers", names)).astype(str).tolist())
        if listed != names:
            raise ValueError(f"{source}: 'maneuvers' lists {list(listed)}, the rows of "
                             f"'maneuver' hold {list(names)}")
        found: dict[str, dict[str, np.ndarray]] = {"measured_": {}, "estimated_": {},
                                                   "nodelay_": {}}
        for k in arrays:
            for prefix, d in found.items():
                if k.startswith(prefix) and k != "nodelay_label":
                    d[k[len(prefix):]] = samples(k)
        meas, est = found["measured_"], found["estimated_"]
        chans = tuple(c for c in meas if c in est)
        if "channels" in arrays:
            listed = tuple(np.atleast_1d(arrays["channels"]).astype(str).tolist())
            if set(listed) != set(chans):
                raise ValueError(f"{source}: 'channels' lists {list(listed)}, the arrays "
                                 f"measured_/estimated_ hold {list(chans)}")
            chans = listed
        if not chans:
            raise ValueError(f"{source}: no channel with both measured_<channel> and "
                             f"estimated_<channel> (arrays: {', '.join(arrays)})")
        nodelay = {c: found["nodelay_"][c] for c in chans if c in found["nodelay_"]}
        covered = tuple(n for n, (a, b) in zip(names, segments, strict=True)
                        if any(np.isfinite(v[a:b]).any() for v in nodelay.values()))
        label = str(np.asarray(arrays["nodelay_label"])) if "nodelay_label" in arrays \
            else ("without time delays" if nodelay else None)
        opt = {k: samples(k) if k in arrays else None for k in _OPTIONAL_SAMPLES}
        return cls(t, names, segments, chans, {c: meas[c] for c in chans},
                   {c: est[c] for c in chans}, nodelay=nodelay, nodelay_names=covered,
                   nodelay_label=label, **opt)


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
    label = f"fit without time delays (Eq. 4), {len(names)} maneuvers" if names else None
    return FitHistories(result.t, tuple(result.maneuver_names), tuple(result.segments), chans,
                        meas, est, mach=result.mach,
                        alpha_deg=np.degrees(result.reconstructed["alpha"]),
                        beta_deg=np.degrees(result.reconstructed["beta"]), nodelay=nod,
                        nodelay_names=names, nodelay_label=label)
