"""The data of the airspeed-and-wind calibration (:mod:`flowangles.windbox.pitot_wind`): its options
(:class:`PitotWindConfig`), one maneuver at its GPS fixes (:class:`PitotWindData`, made by
:func:`pitot_wind_data` from contract channels, the other channels interpolated onto the fix
times) and the heading coverage of a set of directions (:func:`heading_coverage`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["FORMS", "OFFSET_MODES", "SIDESLIP_MODES", "PitotWindConfig", "PitotWindData",
           "heading_coverage", "pitot_wind_data"]

FORMS = ("pdyn", "vtas")
SIDESLIP_MODES = ("none", "zero", "measured")
OFFSET_MODES = ("auto", "estimate", "hold")


@dataclass(frozen=True)
class PitotWindConfig:
    """Options of :func:`calibrate_pitot_wind` (SI units unless the name says otherwise).

    ``offset``: ``"estimate"`` C_p0 (V_0), ``"hold"`` it at 0, ``"auto"`` estimate it when
    the recorded dynamic pressure (airspeed) varies by at least ``offset_min_spread`` (its
    std over its mean), else hold it: at one speed offset and scale are one number.
    ``gps_antenna_m``, ``pitot_position_m``: body-axes positions from the c.g. [m] (their
    lever arms need the attitude and the rates). ``gust_correction``: the pitot reads on
    average ``sqrt(|v_gps - wind|^2 + s^2)``, s^2 the variance of the gusts across the
    airspeed, taken as twice the variance of the coloured part of the airspeed residuals
    (isotropic turbulence); without it s^2 / (2 V) of airspeed goes into the offset. With
    ``offset="auto"`` the offset is also held when the gusts (the coloured part of the
    airspeed residuals) make more than ``max_attenuation`` of the recorded airspeed's
    variance: the gusts are in the recorded airspeed and not in the constant-wind model, and
    the slope against the speed that separates offset from scale comes out low by that share.
    """

    sideslip: str = "none"
    offset: str = "auto"
    offset_min_spread: float = 0.05
    min_heading_coverage_deg: float = 270.0
    max_scale_std: float = 0.005
    wind_drift: float | None = None      # random-walk density [m/s/sqrt(s)]
    wind_knot_s: float = 60.0
    gps_antenna_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pitot_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_correction: bool = True
    max_attenuation: float = 0.05
    max_iterations: int = 50
    tolerance: float = 1e-3              # last step in standard deviations

    def __post_init__(self) -> None:
        if self.sideslip not in SIDESLIP_MODES:
            raise ValueError(f"sideslip must be one of {SIDESLIP_MODES}, got {self.sideslip!r}")
        if self.offset not in OFFSET_MODES:
            raise ValueError(f"offset must be one of {OFFSET_MODES}, got {self.offset!r}")
        if not 0.0 < self.min_heading_coverage_deg <= 360.0:
            raise ValueError(f"min_heading_coverage_deg must be in (0, 360], got "
                             f"{self.min_heading_coverage_deg!r}")
        if not self.max_scale_std > 0:
            raise ValueError(f"max_scale_std must be > 0, got {self.max_scale_std!r}")
        if self.wind_drift is not None and not self.wind_drift > 0:
            raise ValueError(f"wind_drift must be > 0 m/s/sqrt(s) or None, got "
                             f"{self.wind_drift!r}")
        if not self.wind_knot_s >= 1.0:
            raise ValueError(f"wind_knot_s must be >= 1 s, got {self.wind_knot_s!r}")


@dataclass(frozen=True)
class PitotWindData:
    """One maneuver at its GPS fixes: time ``t`` (K,) [s], GPS velocity ``vg`` (K, 3) NED
    [m/s], the airspeed inputs of ``form`` (``pdyn``, ``pst``, ``oat`` or ``vtas``), and where
    recorded ``euler`` (K, 3), ``rates`` (K, 3) [rad, rad/s] and ``beta`` (K,) [rad]."""

    name: str
    form: str
    t: np.ndarray
    vg: np.ndarray
    pdyn: np.ndarray | None = None
    pst: np.ndarray | None = None
    oat: np.ndarray | None = None
    vtas: np.ndarray | None = None
    euler: np.ndarray | None = None
    rates: np.ndarray | None = None
    beta: np.ndarray | None = None

    @property
    def recorded(self) -> np.ndarray:
        """The recorded quantity the scale multiplies: pdyn [Pa] or vtas [m/s]."""
        return self.pdyn if self.form == "pdyn" else self.vtas


def _fix_rows(ch: Mapping[str, np.ndarray], gps_time) -> tuple[np.ndarray, np.ndarray]:
    """Rows of each new GPS fix and the fix times (``gps_time``, else the row's ``t``)."""
    t = np.asarray(ch["t"], dtype=float)
    if gps_time is not None:
        gt = np.asarray(gps_time, dtype=float)
        new = np.isfinite(gt)
        new[1:] &= gt[1:] != gt[:-1]
        rows = np.flatnonzero(new)
        return rows, gt[rows]
    v = np.stack([np.asarray(ch[c], dtype=float) for c in ("gps_vn", "gps_ve")], axis=1)
    new = np.all(np.isfinite(v), axis=1)
    new[1:] &= np.any(v[1:] != v[:-1], axis=1)
    rows = np.flatnonzero(new)
    return rows, t[rows]


def pitot_wind_data(channels: Mapping[str, np.ndarray], name: str = "maneuver",
                    gps_time: np.ndarray | None = None, form: str | None = None
                    ) -> PitotWindData:
    """The GPS fixes of one maneuver with the airspeed inputs interpolated onto their times.

    Parameters
    ----------
    channels : mapping of str to ndarray
        Contract channels (SI): ``t``, ``gps_vn``, ``gps_ve`` (``gps_vd`` optional, else
        level flight), and ``pdyn``, ``pst``, ``oat`` or ``vtas``; ``phi``, ``theta``,
        ``psi``, ``p``, ``q``, ``r`` and ``beta`` where recorded.
    gps_time : ndarray, optional
        Time of the fix each row holds [s] (GPS held between fixes); without it a row whose
        GPS velocity repeats the previous one is taken as held.
    form : {"pdyn", "vtas"}, optional
        Default: ``pdyn`` when ``pdyn``, ``pst`` and ``oat`` are recorded, else ``vtas``.

    Raises
    ------
    ValueError
        Naming the maneuver and the channel missing, or too few fixes.
    """
    have = {k for k, v in channels.items() if np.any(np.isfinite(np.asarray(v, float)))}
    for c in ("t", "gps_vn", "gps_ve"):
        if c not in have:
            raise ValueError(f"maneuver {name!r}: channel {c!r} is missing; the airspeed-and-"
                             "wind calibration needs t, gps_vn, gps_ve and an airspeed")
    if form is None:
        form = "pdyn" if {"pdyn", "pst", "oat"} <= have else "vtas"
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    need = ("pdyn", "pst", "oat") if form == "pdyn" else ("vtas",)
    missing = [c for c in need if c not in have]
    if missing:
        raise ValueError(f"maneuver {name!r}: channel(s) {', '.join(missing)} missing for the "
                         f"airspeed form {form!r} (pdyn with pst and oat: Eq. 11; or vtas)")
    t = np.asarray(channels["t"], dtype=float)
    rows, tf = _fix_rows(channels, gps_time)
    keep = (tf >= t[0]) & (tf <= t[-1])
    rows, tf = rows[keep], tf[keep]
    if rows.size < 10:
        raise ValueError(f"maneuver {name!r}: {rows.size} GPS fixes; at least 10 needed")

    def at(c):
        y = np.asarray(channels[c], dtype=float)
        ok = np.isfinite(y)
        if c == "psi":
            y = np.unwrap(np.where(ok, y, 0.0))
        return np.interp(tf, t[ok], y[ok])

    vd = (np.asarray(channels["gps_vd"], dtype=float)[rows] if "gps_vd" in have
          else np.zeros(rows.size))
    vg = np.stack([np.asarray(channels["gps_vn"], dtype=float)[rows],
                   np.asarray(channels["gps_ve"], dtype=float)[rows], vd], axis=1)
    kw: dict = {c: at(c) for c in need}
    if {"phi", "theta", "psi"} <= have:
        kw["euler"] = np.stack([at(c) for c in ("phi", "theta", "psi")], axis=1)
        if {"p", "q", "r"} <= have:
            kw["rates"] = np.stack([at(c) for c in ("p", "q", "r")], axis=1)
    if "beta" in have:
        kw["beta"] = at("beta")
    ok = np.all(np.isfinite(vg), axis=1)
    return PitotWindData(name, form, tf[ok], vg[ok], **{k: v[ok] for k, v in kw.items()})


def heading_coverage(azimuth: np.ndarray) -> float:
    """Degrees of the circle covered by the directions `azimuth` [rad]: 360 less the largest
    gap between neighbouring directions (a full circle 360, a straight leg 0)."""
    a = np.sort(np.mod(np.asarray(azimuth, dtype=float), 2 * np.pi))
    if a.size < 2:
        return 0.0
    gaps = np.diff(np.r_[a, a[0] + 2 * np.pi])
    return float(np.degrees(2 * np.pi - gaps.max()))
