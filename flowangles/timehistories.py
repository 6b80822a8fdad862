"""The time-history files: ``fit_timehistories.npz`` and ``windbox_timehistories.npz``.

``fit_timehistories.npz`` (written beside ``estimates.json`` by the flow-angle calibration)
and ``windbox_timehistories.npz`` (beside ``windbox.json``) are optional inputs of
``flowangles report``; with them the report draws measured against estimated signals
(paper Fig. 8-11, 15). Both hold one type,
:class:`~flowangles.calibration.fit_histories.FitHistories` (the arrays of
:data:`TIMEHISTORY_KEYS`, plain ``numpy.savez``, no pickled objects): this module is the one
that writes it (:func:`write_timehistories`) and reads it back (:func:`read_timehistories`,
checked once by :meth:`FitHistories.from_arrays`, every error naming the file and the array).
"""

from __future__ import annotations

import io
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from flowangles.calibration.fit_histories import LAYOUT, FitHistories
from flyby.io.atomic import MAX_JSON_BYTES, atomic_write_bytes
from flyby.io.input_limits import clip

__all__ = ["TIMEHISTORY_KEYS", "TimeHistories", "npz_bytes", "read_timehistories",
           "write_timehistories"]

TIMEHISTORY_KEYS = LAYOUT
"""Arrays of a time-history file (:data:`flowangles.calibration.fit_histories.LAYOUT`)."""

TimeHistories = FitHistories
"""The type a time-history file is read into (another name of :class:`FitHistories`)."""


def npz_bytes(histories: FitHistories, float32: bool = False,
              extra: Mapping[str, np.ndarray] | None = None) -> bytes:
    """The compressed ``.npz`` of `histories` (and the `extra` arrays before them).

    Parameters
    ----------
    histories : FitHistories
    float32 : bool
        Store the signals (every float array but ``t``) as float32: 7 digits are plenty for
        figures, and a full campaign is then a few MB.
    extra : mapping of str to ndarray, optional
        Arrays written before those of `histories` (the wind box's per-maneuver ``<m>/...``);
        their names must not be those of the layout.
    """
    arrays = dict(extra or {})
    mine = histories.arrays()
    clash = sorted(set(arrays) & set(mine))
    if clash:
        raise ValueError(f"extra: arrays {clash} are names of the time histories' layout")
    if float32:
        mine = {k: (v.astype(np.float32) if v.dtype == np.float64 and k != "t" else v)
                for k, v in mine.items()}
    arrays.update(mine)
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    return buf.getvalue()


def write_timehistories(path: str | os.PathLike, histories: FitHistories,
                        float32: bool = False,
                        extra: Mapping[str, np.ndarray] | None = None) -> Path:
    """Write a time-history file (``fit_timehistories.npz``) atomically.

    Parameters
    ----------
    path : path-like
    histories : FitHistories
        Of :func:`~flowangles.calibration.fit_histories.fit_histories`, or from samples
        (:meth:`FitHistories.from_samples`).
    float32, extra
        As for :func:`npz_bytes`.

    Returns
    -------
    Path
        The file written.
    """
    if not isinstance(histories, FitHistories):
        raise TypeError(f"histories must be a FitHistories, got {type(histories).__name__} "
                        f"(build one with FitHistories.from_samples)")
    return atomic_write_bytes(path, npz_bytes(histories, float32, extra))


def read_timehistories(path: str | os.PathLike) -> FitHistories:
    """Read and check a time-history file (see :data:`TIMEHISTORY_KEYS`).

    Raises
    ------
    ValueError
        Naming the file: not a readable ``.npz``, too large, or (naming the array too) an
        array missing or wrong (:meth:`FitHistories.from_arrays`).
    """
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
    return FitHistories.from_arrays(arrays, str(path))
