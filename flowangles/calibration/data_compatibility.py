"""Data-compatibility checks: are the channels of a flight-data file what their names say?

The checks a flight-test engineer runs before flight-path reconstruction (the "data
compatibility check" of Jategaonkar, Flight Vehicle System Identification), made robust and
automatic. Each compares a channel with what the other channels say it must be, on increments over
windows of :data:`WINDOW_S` (a least-squares fit with a free bias rate, windows with outliers
left out), and names the channel, the likely unit and the fix when the two differ by a unit
factor (57.3, 3.28, 9.81, 1.94, ...), never for a few percent:

* attitude: increments of phi, theta, psi against the integrated kinematic Euler rates of
  p, q, r (Eq. A below); every hypothesis of rates and angles in degrees or radians is tried,
  the consistent and plausible one wins;
* specific force: the mean magnitude of (ax, ay, az) is 1 g in flight (Eq. D);
* airspeed: vtas against the true airspeed of the pressures (impact pressure -> Mach -> TAS)
  or of Mach and temperature, and its increments against the acceleration along the
  airspeed (Eq. C);
* altitude: h against the pressure altitude of the static pressure, and its increments
  against the vertical speed of the attitude and airspeed or of GPS (Eq. B);
* jumps: a sample where an angle, vtas or h steps by far more than its neighbours and than
  the other channels allow (two records glued with re-stamped time); heading wrapping
  through +-180 deg is no jump;
* stuck channels: a measured channel held at one value over most of the record while the
  channels it depends on move (a radio altimeter out of range) -- to be left out, not an
  error.

Equations (body axes x forward, y right, z down; SI units and radians)::

    (A) phi'   = p + (q sin phi + r cos phi) tan theta
        theta' = q cos phi - r sin phi
        psi'   = (q sin phi + r cos phi) / cos theta
    (B) h'     = u sin theta - v sin phi cos theta - w cos phi cos theta,
        u = V cos alpha cos beta, v = V sin beta, w = V sin alpha cos beta   (or -gps_vd)
    (C) V'     = (f + g_b) . e_V,  e_V = (cos alpha cos beta, sin beta, sin alpha cos beta),
        g_b = g (-sin theta, sin phi cos theta, cos phi cos theta), f the specific force at
        the c.g. (f_imu - omega' x r_imu - omega x (omega x r_imu))
    (D) |f| ~ g on average over a record of flight

This module runs the checks in order (stuck channels, units of the specific force, the
attitude, the airspeed, the altitude, then jumps on the channels as corrected); the checks
live in their rooms: :mod:`~flowangles.calibration.increment_fits` (Eq. A-C, the record's
windows, the robust fits and the factor they decide for),
:mod:`~flowangles.calibration.attitude_units` (Eq. A),
:mod:`~flowangles.calibration.air_data_units` (Eq. B-D, and the table of unit factors),
:mod:`~flowangles.calibration.record_faults` (jumps, stuck channels), and the result types
:mod:`~flowangles.calibration.compatibility_result` (all importable from here).

Layer: estimator (arrays in, a frozen result out; no files, no printing). The io layer
(:func:`flowangles.calibration.io.load_maneuvers`) refuses data with errors and leaves stuck
channels out. Thresholds are module constants of those rooms; they were set on the small
simulated campaigns of ``flowangles simulate`` (seeds 1, 3, 5-10 and 2003: noise or none,
light to severe turbulence, vanes, wind, GPS; 50 Hz and decimated to 25 and 10 Hz) and on
the ATTAS recordings of FVSysID (25 Hz); ``tests/test_data_compatibility.py`` proves them on seeds
11 and up.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from flowangles.calibration.air_data_units import accel_check, altitude_check, speed_check
from flowangles.calibration.attitude_units import attitude_check
from flowangles.calibration.compatibility_result import (
    KINDS,
    CompatibilityFinding,
    CompatibilityResult,
)
from flowangles.calibration.increment_fits import (
    VERTICAL_WINDOW_S,
    WINDOW_S,
    Record,
    airspeed_rate,
    euler_rates,
    vertical_speed,
)
from flowangles.calibration.record_faults import jump_check, stuck_check
from flyby.physics.atmosphere import G0

__all__ = ["KINDS", "CompatibilityFinding", "CompatibilityResult", "check_compatibility",
           "euler_rates", "vertical_speed", "airspeed_rate"]


def _validated(channels: Mapping, rows) -> tuple[dict, NDArray | None]:
    if "t" not in channels:
        raise ValueError(f"channels must hold the time 't', got {', '.join(channels) or 'none'}")
    t = np.asarray(channels["t"], dtype=float)
    if t.ndim != 1 or t.size < 3 or not np.all(np.isfinite(t)):
        raise ValueError(f"channels['t'] must be 1-D and finite with at least 3 samples, got "
                         f"shape {t.shape}")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise ValueError(f"channels['t'] must increase strictly; t[{i}] = {t[i]:.9g} s follows "
                         f"t[{i - 1}] = {t[i - 1]:.9g} s")
    ch = {}
    for k, v in channels.items():
        a = np.asarray(v)
        if a.dtype.kind not in "fiu":
            continue
        a = a.astype(float)
        if a.shape != t.shape:
            raise ValueError(f"channels[{k!r}] has shape {a.shape}, t has {t.shape}")
        if np.all(np.isfinite(a)):
            ch[k] = a
    if rows is not None:
        rows = np.asarray(rows)
        if rows.shape != t.shape:
            raise ValueError(f"rows must give one row number per sample ({t.size}), got "
                             f"shape {rows.shape}")
    return ch, rows


def check_compatibility(channels: Mapping[str, NDArray], *, source: str,
                        imu_position_m: Sequence[float] = (0.0, 0.0, 0.0), g: float = G0,
                        rows: Sequence[int] | None = None) -> CompatibilityResult:
    """Check that the channels of one record agree with each other (see the module).

    Parameters
    ----------
    channels : mapping of str to ndarray
        Contract names in SI units and radians: ``t`` [s] (required, strictly increasing;
        gaps split the record), ``ax, ay, az`` [m/s^2], ``p, q, r`` [rad/s], ``phi, theta,
        psi`` [rad], ``vtas`` [m/s], ``h`` [m], and optionally ``alpha, beta`` [rad],
        ``pdyn, ptot, pst, pst_nb`` [Pa], ``oat`` [K], ``mach`` [-], ``h_rad`` [m],
        ``gps_vd`` [m/s], ``pda, pdb`` [Pa]. Any may be absent: each check runs where its
        channels are present. Channels with non-finite values are not used.
    source : str
        What the channels are (a file name): the head of every message.
    imu_position_m : 3 floats
        Accelerometer position from the c.g., body axes [m].
    g : float
        Gravity [m/s^2].
    rows : sequence of int, optional
        The row (line) of the file of each sample, for the messages of jumps; without it they
        name samples counted from 1.

    Returns
    -------
    CompatibilityResult
        The findings; ``errors`` must refuse the data, ``stuck`` channels be left out.

    Raises
    ------
    ValueError
        If ``t`` is missing or not strictly increasing, or a channel's length differs.
    """
    ch, rows = _validated(channels, rows)
    r_imu = np.asarray(imu_position_m, dtype=float)
    if r_imu.shape != (3,) or not np.all(np.isfinite(r_imu)):
        raise ValueError(f"imu_position_m must be 3 finite numbers [m], got {imu_position_m!r}")
    if not (isinstance(g, (int, float)) and 9.0 < g < 10.5):
        raise ValueError(f"g must be the gravity in m/s^2 (about 9.81), got {g!r}")
    rec, rec_v = Record.of(ch["t"], WINDOW_S), Record.of(ch["t"], VERTICAL_WINDOW_S)
    notes: dict[str, str] = {}
    findings = stuck_check(rec, ch, source, notes)
    units = accel_check(rec, ch, source, g, r_imu, notes)
    units += attitude_check(rec, rec_v, ch, source, notes)
    units += speed_check(rec, ch, source, g, r_imu, notes)
    units += altitude_check(rec_v, ch, source, notes)
    skip = {c for f in units for c in f.channels}
    findings += units
    findings += jump_check(rec, ch, source, g, r_imu, rows, skip, notes)
    return CompatibilityResult(source, tuple(findings), notes)
