"""Time histories of a fit, for the report: measured and model outputs of every maneuver.

``fit_timehistories.npz`` (written beside ``estimates.json`` by the flow-angle calibration)
and ``windbox_timehistories.npz`` (beside ``windbox.json``) are optional inputs of
``flowangles report``; with them the report draws measured against estimated signals
(paper Fig. 8-11, 15). The format is plain ``numpy.savez`` (no pickled objects), see
:data:`TIMEHISTORY_KEYS`; write it with :func:`write_timehistories`.
"""

from __future__ import annotations

import io
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flyby.atomic import MAX_JSON_BYTES, atomic_write_bytes
from flyby.input_limits import clip

__all__ = ["TIMEHISTORY_KEYS", "TimeHistories", "read_timehistories", "write_timehistories"]

TIMEHISTORY_KEYS = {
    "t": "time on the flight-data clock (N,) [s], increasing within each maneuver",
    "maneuver": "maneuver name of each sample (N,), str (as in campaign.toml)",
    "measured_<channel>": "recorded output (N,) [SI], e.g. measured_pda",
    "estimated_<channel>": "model output at the final estimates (N,) [SI]",
    "nodelay_<channel>": "optional: model output without time delays (N,) [SI]",
    "nodelay_label": "optional scalar str: how nodelay_* was made",
    "mach": "optional (N,) [-]: Mach number, for the overview",
}
"""Arrays of ``fit_timehistories.npz`` / ``windbox_timehistories.npz`` (``numpy.savez``,
no pickled objects). A channel is drawn when both its ``measured_`` and ``estimated_`` are
there; NaN marks samples without a value."""


@dataclass(frozen=True)
class TimeHistories:
    """Content of a time-history file: samples of each maneuver, measured and model."""

    path: Path
    t: np.ndarray
    maneuver: np.ndarray
    measured: dict[str, np.ndarray]
    estimated: dict[str, np.ndarray]
    nodelay: dict[str, np.ndarray] = field(default_factory=dict)
    nodelay_label: str = "without time delays"
    mach: np.ndarray | None = None

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self.measured)

    @property
    def maneuvers(self) -> tuple[str, ...]:
        """Maneuver names in order of first appearance."""
        _, first = np.unique(self.maneuver, return_index=True)
        return tuple(str(self.maneuver[i]) for i in sorted(first))

    def rows(self, name: str) -> np.ndarray:
        """Sample indices of maneuver `name`."""
        return np.flatnonzero(self.maneuver == name)


def write_timehistories(path: str | os.PathLike, t, maneuver, measured: Mapping[str, Any],
                        estimated: Mapping[str, Any], nodelay: Mapping[str, Any] | None = None,
                        nodelay_label: str = "without time delays", mach=None) -> Path:
    """Write a time-history file (``fit_timehistories.npz``) for the report, atomically.

    Parameters
    ----------
    path : path-like
    t : array_like (N,)
        Sample times [s].
    maneuver : array_like of str (N,)
        Maneuver name of each sample.
    measured, estimated : dict of str to array_like (N,)
        Recorded and model outputs per channel [SI]; the same channels in both.
    nodelay : dict, optional
        Model outputs without time delays, for channels of `measured`.
    nodelay_label : str
        How `nodelay` was obtained (shown in the figure legend).
    mach : array_like (N,), optional
        Mach number [-].
    """
    arrays: dict[str, np.ndarray] = {"t": np.asarray(t, dtype=float),
                                     "maneuver": np.asarray(maneuver, dtype=str),
                                     "nodelay_label": np.asarray(str(nodelay_label))}
    if set(measured) != set(estimated):
        raise ValueError(f"measured and estimated must name the same channels, got "
                         f"{sorted(measured)} and {sorted(estimated)}")
    for prefix, d in (("measured_", measured), ("estimated_", estimated),
                      ("nodelay_", nodelay or {})):
        for k, v in d.items():
            arrays[prefix + k] = np.asarray(v, dtype=float)
    if mach is not None:
        arrays["mach"] = np.asarray(mach, dtype=float)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    data = buf.getvalue()
    _validate_timehistories(Path(path), {k: v for k, v in arrays.items()})
    return atomic_write_bytes(path, data)


def _validate_timehistories(path: Path, z: Mapping[str, np.ndarray]) -> TimeHistories:
    for k in ("t", "maneuver"):
        if k not in z:
            raise ValueError(f"{path}: array {k!r} missing (a time-history file holds t, "
                             f"maneuver, measured_<channel>, estimated_<channel>)")
    t = np.asarray(z["t"], dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"{path}: 't' must be 1-D with at least 2 samples, got shape {t.shape}")
    man = np.asarray(z["maneuver"]).astype(str)
    if man.shape != t.shape:
        raise ValueError(f"{path}: 'maneuver' has shape {man.shape}, 't' has {t.shape}")
    out: dict[str, dict[str, np.ndarray]] = {"measured_": {}, "estimated_": {}, "nodelay_": {}}
    for k in z:
        for prefix, d in out.items():
            if k.startswith(prefix) and k != "nodelay_label":
                a = np.asarray(z[k], dtype=float)
                if a.shape != t.shape:
                    raise ValueError(f"{path}: {k!r} has shape {a.shape}, 't' has {t.shape}")
                d[k[len(prefix):]] = a
    meas, est = out["measured_"], out["estimated_"]
    both = [c for c in meas if c in est]
    if not both:
        raise ValueError(f"{path}: no channel with both measured_<channel> and "
                         f"estimated_<channel> (arrays: {', '.join(z)})")
    label = str(np.asarray(z["nodelay_label"])) if "nodelay_label" in z else \
        "without time delays"
    mach = np.asarray(z["mach"], dtype=float) if "mach" in z else None
    if mach is not None and mach.shape != t.shape:
        raise ValueError(f"{path}: 'mach' has shape {mach.shape}, 't' has {t.shape}")
    return TimeHistories(path, t, man, {c: meas[c] for c in both}, {c: est[c] for c in both},
                         {c: v for c, v in out["nodelay_"].items() if c in both}, label, mach)


def read_timehistories(path: str | os.PathLike) -> TimeHistories:
    """Read and validate a time-history file (see :data:`TIMEHISTORY_KEYS`)."""
    path = Path(path)
    try:   # the arrays' sizes from the zip directory, before anything is decompressed
        with zipfile.ZipFile(path) as zf:
            total = sum(i.file_size for i in zf.infolist())
        if total > MAX_JSON_BYTES:
            raise ValueError(f"{total / 2**20:.0f} MiB of arrays, more than the "
                             f"{MAX_JSON_BYTES / 2**20:.0f} MiB accepted")
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile,
            zipfile.LargeZipFile) as exc:
        raise ValueError(f"{path}: not a readable .npz time-history file "
                         f"({clip(str(exc), 200)})") from None
    return _validate_timehistories(path, arrays)
