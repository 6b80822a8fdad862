"""The result of the aircraft detection
(:func:`flyby.photogrammetry.aircraft_detect.detect_aircraft`): the fuselage tips, axis and
reference point in the image, with their covariances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AircraftDetection", "DeclaredFuselage", "not_found"]


@dataclass(frozen=True)
class DeclaredFuselage:
    """The fuselage the detection looks for, as the user declared it (issue 16: these
    travel together through the detection's internal steps).

    Attributes
    ----------
    length_m : float
        Nose tip to tail-cone tip [m].
    diameter_m : float
        Fuselage diameter [m].
    reference_station_m : float
        The reference point on the axis, this far aft of the nose tip [m].
    nose_direction : float or None
        Sign of the image u-component from tail to nose, when known (+1: nose right).
    """

    length_m: float
    diameter_m: float
    reference_station_m: float
    nose_direction: float | None = None


@dataclass(frozen=True)
class AircraftDetection:
    """What was found of the aircraft.

    Attributes
    ----------
    found : bool
    message : str
    nose_px, tail_px, reference_px : ndarray (2,) [px]
    axis_direction : ndarray (2,)   unit image vector from tail to nose.
    length_px, diameter_px : float   apparent fuselage length and diameter [px].
    nose_cov_px2, tail_cov_px2, reference_cov_px2 : ndarray (2, 2) [px^2]
    axis_rms_px : float   scatter of the fuselage midpoints about the axis [px].
    n_axis_columns : int   columns that defined the axis.
    bbox : tuple (u0, v0, u1, v1)   of the silhouette crop [px].
    mask : ndarray bool   silhouette within `bbox`.
    nose_evidence : str   what told the nose from the tail: ``fin``, ``taper`` (the tail
        cone's, seen from the side), ``fin and taper``, ``direction of flight``, or
        ``ambiguous: ...`` (then the nose is a guess, to be settled by the pass).
    """

    found: bool
    message: str
    nose_px: np.ndarray
    tail_px: np.ndarray
    reference_px: np.ndarray
    axis_direction: np.ndarray
    length_px: float
    diameter_px: float
    nose_cov_px2: np.ndarray
    tail_cov_px2: np.ndarray
    reference_cov_px2: np.ndarray
    axis_rms_px: float
    n_axis_columns: int
    bbox: tuple[int, int, int, int]
    mask: np.ndarray
    nose_evidence: str = ""


def not_found(msg: str) -> AircraftDetection:
    """A detection that found nothing, saying why (`msg`)."""
    nan2 = np.full(2, np.nan)
    return AircraftDetection(False, msg, nan2, nan2, nan2, nan2, np.nan, np.nan,
                             np.full((2, 2), np.nan), np.full((2, 2), np.nan),
                             np.full((2, 2), np.nan), np.nan, 0, (0, 0, 0, 0),
                             np.zeros((0, 0), bool))

