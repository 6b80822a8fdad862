"""From photo heights and the flight log to one static-pressure comparison per flyby pass.

A pass is the set of photographs taken within a few seconds of each other (the cameras of
the tower photograph the same pass). For each pass the heights of the reference point are
combined (per camera, then fused by inverse variance), the flight log is reduced over the
pass window (averaged as in the paper, or interpolated at the photo times), and the errors
``dp = p_measured - p_ref`` of both static sources are formed (Eq. 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flyby.photogrammetry.crosschecks import radio_outliers
from flyby.physics.airdata import cas_from_impact_pressure, mach_from_impact_pressure
from flyby.physics.reference_pressure import height_of_body_point, pressure_from_height_above_runway

__all__ = ["PhotoHeight", "PassPoint", "group_passes", "reduce_log", "build_pass_points"]


@dataclass(frozen=True)
class PhotoHeight:
    """One photograph's height measurement (a row of ``flybys.csv``)."""

    file: str
    camera: str
    time: float
    height_m: float
    height_std_m: float
    status: str = "ok"


@dataclass
class PassPoint:
    """The comparison of one flyby pass; ``status`` says why a point is not used."""

    name: str
    files: list[str]
    time: float
    t_start: float
    t_end: float
    height_m: float = np.nan
    height_std_m: float = np.nan
    heights_by_camera: dict[str, float] = field(default_factory=dict)
    height_radio_m: float = np.nan
    p_ref: float = np.nan
    p_ref_std: float = np.nan
    p_ref_radio: float = np.nan
    p_ref_basic: float = np.nan
    p_ref_noseboom: float = np.nan
    phi: float = np.nan
    theta: float = np.nan
    pst: float = np.nan
    pst_nb: float = np.nan
    ptot: float = np.nan
    oat: float = np.nan
    vcas: float = np.nan
    mach: float = np.nan
    qc: float = np.nan
    dp_basic: float = np.nan
    dp_noseboom: float = np.nan
    flaps: float | None = None
    status: str = "ok"

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def group_passes(times, max_gap: float = 10.0) -> np.ndarray:
    """Pass index of each photo: photos closer than `max_gap` [s] in time share a pass."""
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        return np.zeros(0, int)
    order = np.argsort(times)
    labels = np.empty(times.size, int)
    labels[order] = np.concatenate([[0], np.cumsum(np.diff(times[order]) > max_gap)])
    return labels


def reduce_log(t_log, values, t_start, t_end, method: str = "mean"):
    """A flight-log channel over a pass: mean over ``[t_start, t_end]`` or value at the middle.

    Returns NaN when the window is not inside the log.
    """
    t_log = np.asarray(t_log, dtype=float)
    values = np.asarray(values, dtype=float)
    if t_start < t_log[0] or t_end > t_log[-1]:
        return np.nan
    if method == "interp" or t_end - t_start <= 0:
        return float(np.interp(0.5 * (t_start + t_end), t_log, values))
    if method != "mean":
        raise ValueError(f"method must be 'mean' or 'interp', got {method!r}")
    # Trapezoidal mean over the window, with the end values interpolated.
    inside = (t_log > t_start) & (t_log < t_end)
    tt = np.concatenate([[t_start], t_log[inside], [t_end]])
    yy = np.concatenate([[np.interp(t_start, t_log, values)], values[inside],
                         [np.interp(t_end, t_log, values)]])
    return float(np.trapezoid(yy, tt) / (t_end - t_start))


def build_pass_points(photos: list[PhotoHeight], log: dict[str, np.ndarray], *,
                      runway_elevation: float, qnh: float, t0: float,
                      window: float = 4.0, method: str = "mean", max_gap: float = 10.0,
                      radio_height=None, height_error_floor_m: float = 0.0,
                      static_port_m=None, noseboom_static_m=None,
                      radio_check: bool = True) -> list[PassPoint]:
    """One :class:`PassPoint` per pass of `photos`, with the flight log reduced over it.

    Parameters
    ----------
    photos : list of PhotoHeight
        The photographs; those whose status is not ``ok`` carry no height.
    log : dict
        Flight-log channels: ``t``, ``pst``, ``pst_nb``, ``ptot``, ``oat`` [SI] and
        optionally ``flaps`` [deg] and ``h_rad`` with `radio_height`.
    runway_elevation, qnh, t0 : float
        [m], [Pa], [K]: Eq. 1's test-day atmosphere.
    window : float
        Length [s] of the flight-log window centred on the pass (extended to cover all of
        the pass's photos).
    method : {'mean', 'interp'}
        Average over the window (the paper), or interpolate at the pass time.
    radio_height : callable, optional
        ``radio_height(t_start, t_end) -> height of the reference point [m]`` from the
        radio altimeter, for the comparison of sources.
    height_error_floor_m : float
        Added in quadrature to each pass's height std (unmodelled flight path deviation
        between exposures).
    static_port_m, noseboom_static_m : array_like, shape (3,), optional
        The basic static ports and the noseboom static orifices relative to the reference
        point, body axes [m]. Given, each source is compared with the free-stream pressure at
        its own height (the log's ``theta`` and ``phi`` averaged over the pass); otherwise
        with the pressure at the reference point.
    radio_check : bool
        With `radio_height`: a pass whose camera height disagrees with the radio altimeter
        beyond 3 sigma (:func:`flyby.photogrammetry.crosschecks.radio_outliers`, the paper's Fig.
        4) gets that as its status and is left out of the fits (its heights stay in the point).
    """
    offsets = {"basic": static_port_m, "noseboom": noseboom_static_m}
    if any(v is not None for v in offsets.values()) and "theta" not in log:
        raise ValueError("the flight log has no 'theta': the static source positions of the "
                         "site need the pitch attitude to move the reference height to them")
    if method not in ("mean", "interp"):
        raise ValueError(f"method must be 'mean' or 'interp', got {method!r}")
    if window < 0:
        raise ValueError(f"window must be >= 0 s, got {window}")
    labels = group_passes([p.time for p in photos], max_gap)
    points = []
    t_log = np.asarray(log["t"], dtype=float)
    step = float(np.median(np.diff(t_log))) if t_log.size > 1 else np.inf
    for k in range(labels.max() + 1 if labels.size else 0):
        members = [p for p, lab in zip(photos, labels, strict=True) if lab == k]
        times = np.array([p.time for p in members])
        tc = float(times.mean())
        t_start = min(tc - window / 2, times.min())
        t_end = max(tc + window / 2, times.max())
        pt = PassPoint(name=f"pass{k + 1:02d}", files=[p.file for p in members], time=tc,
                       t_start=t_start, t_end=t_end)
        points.append(pt)
        good = [p for p in members if p.status == "ok" and np.isfinite(p.height_m)
                and np.isfinite(p.height_std_m) and p.height_std_m > 0]
        by_cam: dict[str, list[PhotoHeight]] = {}
        for p in good:
            by_cam.setdefault(p.camera, []).append(p)
        for cam, ps in by_cam.items():
            pt.heights_by_camera[cam] = float(np.mean([p.height_m for p in ps]))
        if radio_height is not None:
            pt.height_radio_m = float(radio_height(t_start, t_end))
        if t_start < t_log[0] or t_end > t_log[-1]:
            pt.status = (f"pass time {t_start:.1f}-{t_end:.1f} s is outside the flight log "
                         f"({t_log[0]:.1f}-{t_log[-1]:.1f} s)")
            continue
        inside = t_log[(t_log >= t_start - step) & (t_log <= t_end + step)]
        if inside.size < 2 or np.max(np.diff(inside)) > 5 * step:
            pt.status = f"the flight log has a gap during the pass ({t_start:.1f}-{t_end:.1f} s)"
            continue
        for name in ("pst", "pst_nb", "ptot", "oat"):
            setattr(pt, name, reduce_log(t_log, log[name], t_start, t_end, method))
        if "theta" in log:
            pt.theta = reduce_log(t_log, log["theta"], t_start, t_end, method)
            pt.phi = (reduce_log(t_log, log["phi"], t_start, t_end, method) if "phi" in log
                      else 0.0)
        if "flaps" in log:
            pt.flaps = float(np.round(reduce_log(t_log, log["flaps"], t_start, t_end, method)))
        if not good:
            reasons = sorted({p.status for p in members if p.status != "ok"}) or ["no height"]
            pt.status = "no height from any photo: " + "; ".join(reasons)
            continue
        w = np.array([1 / p.height_std_m**2 for p in good])
        h = np.array([p.height_m for p in good])
        pt.height_m = float(np.sum(w * h) / np.sum(w))
        pt.height_std_m = float(np.sqrt(1 / np.sum(w) + height_error_floor_m**2))
        pt.p_ref = float(pressure_from_height_above_runway(pt.height_m, runway_elevation,
                                                           qnh, t0))  # Eq. 1
        dpdh = abs(float(pressure_from_height_above_runway(pt.height_m + 0.5, runway_elevation,
                                                           qnh, t0)) - pt.p_ref) / 0.5
        pt.p_ref_std = dpdh * pt.height_std_m
        for src, off in offsets.items():
            h_src = pt.height_m if off is None else float(height_of_body_point(
                pt.height_m, pt.phi, pt.theta, np.zeros(3), off))
            setattr(pt, f"p_ref_{src}", float(pressure_from_height_above_runway(
                h_src, runway_elevation, qnh, t0)))  # Eq. 1 at the source's height
        if np.isfinite(pt.height_radio_m):
            pt.p_ref_radio = float(pressure_from_height_above_runway(
                pt.height_radio_m, runway_elevation, qnh, t0))
        pt.qc = pt.ptot - pt.p_ref
        pt.vcas = float(cas_from_impact_pressure(max(pt.qc, 0.0)))
        pt.mach = float(mach_from_impact_pressure(max(pt.qc, 0.0), pt.p_ref))
        pt.dp_basic = pt.pst - pt.p_ref_basic
        pt.dp_noseboom = pt.pst_nb - pt.p_ref_noseboom
    if radio_check and radio_height is not None:
        ok = [p for p in points if p.status == "ok" and np.isfinite(p.height_radio_m)]
        statuses, _ = radio_outliers([p.height_m for p in ok], [p.height_std_m for p in ok],
                                     [p.height_radio_m for p in ok])
        for p, st in zip(ok, statuses, strict=True):
            if st != "ok":
                p.status = st
    return points
