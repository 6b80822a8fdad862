"""From photo heights and the flight log to one static-pressure comparison per flyby pass.

A pass is the set of photographs taken within a few seconds of each other (the cameras of
the tower photograph the same pass). For each pass the heights of the reference point are
combined (per camera, then fused by inverse variance), the flight log is reduced over the
pass window (averaged as in the paper, or interpolated at the photo times), and the errors
``dp = p_measured - p_ref`` of both static sources are formed (Eq. 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from flyby.messages import brief
from flyby.photogrammetry.crosschecks import radio_outliers
from flyby.physics.airdata import cas_from_impact_pressure, mach_from_impact_pressure
from flyby.physics.reference_pressure import RunwayAtmosphere, height_of_body_point
from flyby.result_fields import frozen, is_number

__all__ = ["PhotoHeight", "PassPoint", "PassWindow", "StaticSources", "RunwayAtmosphere",
           "group_passes", "reduce_log", "build_pass_points"]

SOURCES = ("noseboom", "basic")
"""The static sources of the contract."""


@dataclass(frozen=True)
class PhotoHeight:
    """One photograph's height measurement (a row of ``flybys.csv``)."""

    file: str
    camera: str
    time: float
    height_m: float
    height_std_m: float
    status: str = "ok"


def _num(x) -> float:
    return float(x) if is_number(x) else math.nan


@dataclass(frozen=True)
class PassPoint:
    """The comparison of one flyby pass: a point of ``position_error.json``.

    Built by :func:`build_pass_points`, written by :meth:`to_dict` (the pass's entry of
    ``points``) and read back by :meth:`from_dict`. Its photographs (``files``), time and
    window [s], the fused photographic height and its std [m], the height per camera and
    from the radio altimeter, the reference static pressure (Eq. 1; at each source's height:
    ``p_ref_basic``, ``p_ref_noseboom``) [Pa], the log over the pass (attitude [rad],
    pressures [Pa], ``oat`` [K], flaps [deg]), CAS [m/s], Mach and ``qc`` [Pa], the errors of
    both sources (Eq. 1: ``dp = p_measured - p_ref``) [Pa]; ``status`` says why a point is
    not used and ``outlier_in`` which fits left it out. Numbers absent are NaN; ``details``
    holds the keys of a file this type does not know.
    """

    name: str = ""
    files: tuple[str, ...] = ()
    time: float = math.nan
    t_start: float = math.nan
    t_end: float = math.nan
    vcas: float = math.nan
    mach: float = math.nan
    qc: float = math.nan
    height_m: float = math.nan
    height_std_m: float = math.nan
    heights_by_camera: Mapping[str, float] = field(default_factory=dict)
    height_radio_m: float = math.nan
    p_ref: float = math.nan
    p_ref_std: float = math.nan
    p_ref_radio: float = math.nan
    p_ref_basic: float = math.nan
    p_ref_noseboom: float = math.nan
    theta: float = math.nan
    phi: float = math.nan
    pst: float = math.nan
    pst_nb: float = math.nan
    ptot: float = math.nan
    oat: float = math.nan
    dp_noseboom: float = math.nan
    dp_basic: float = math.nan
    flaps: float | None = None
    status: str = "ok"
    outlier_in: tuple[str, ...] = ()
    file: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "files", tuple(self.files))
        object.__setattr__(self, "outlier_in", tuple(self.outlier_in))
        if not self.file and self.files:
            object.__setattr__(self, "file", self.files[0])
        object.__setattr__(self, "heights_by_camera", frozen(self.heights_by_camera))
        object.__setattr__(self, "details", frozen(self.details))

    @property
    def pass_name(self) -> str:
        """The pass's name (the key ``pass`` of the file): :attr:`name`."""
        return self.name

    @property
    def label(self) -> str:
        """The pass's name, else its photograph."""
        return self.name or self.file

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def dp(self, source: str) -> float:
        """The position error [Pa] of `source` (``noseboom`` or ``basic``) at this pass."""
        if source not in SOURCES:
            raise ValueError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
        return self.dp_noseboom if source == "noseboom" else self.dp_basic

    def to_dict(self) -> dict:
        """The pass's entry of ``points`` (numbers as written; NaN becomes null in JSON)."""
        d: dict = {"file": self.file or None, "files": list(self.files), "pass": self.name}
        for f in fields(self):
            if f.name not in ("name", "files", "file", "details"):
                d[f.name] = getattr(self, f.name)
        d["heights_by_camera"] = dict(self.heights_by_camera)
        d["outlier_in"] = list(self.outlier_in)
        return {**d, **{k: v for k, v in self.details.items() if k not in d}}

    @classmethod
    def from_dict(cls, p: Any, where: str) -> PassPoint:
        """A pass of ``points`` read back, checked.

        Raises
        ------
        ValueError
            Naming `where` and the key that is not a pass's.
        """
        if not isinstance(p, Mapping):
            raise ValueError(f"{where} must be an object of a flyby pass, got {brief(p)}")
        numbers = [f.name for f in fields(cls) if f.type == "float"]
        for k in numbers:
            if p.get(k) is not None and not is_number(p[k]):
                raise ValueError(f"{where}: {k!r} must be a number or null, got "
                                 f"{brief(p[k])}")
        cams = p.get("heights_by_camera") or {}
        if not isinstance(cams, Mapping):
            raise ValueError(f"{where}: 'heights_by_camera' must be an object, got "
                             f"{brief(cams)}")
        out = p.get("outlier_in") or []
        files = p.get("files") or []
        if not isinstance(out, list) or not isinstance(files, list):
            raise ValueError(f"{where}: 'outlier_in' and 'files' must be lists")
        status = p.get("status", "ok")
        if not isinstance(status, str):
            raise ValueError(f"{where}: 'status' must be a string, got {brief(status)}")
        known = {*numbers, "file", "files", "pass", "status", "heights_by_camera", "flaps",
                 "outlier_in"}
        return cls(str(p.get("pass") or ""), tuple(str(f) for f in files),
                   **{k: _num(p.get(k)) for k in numbers},
                   heights_by_camera={str(c): _num(h) for c, h in cams.items()},
                   flaps=float(p["flaps"]) if is_number(p.get("flaps")) else None,
                   status=status, outlier_in=tuple(str(o) for o in out),
                   file=str(p.get("file") or ""),
                   details={k: v for k, v in p.items() if k not in known})


@dataclass(frozen=True)
class PassWindow:
    """How the flight log is reduced over a pass.

    Attributes
    ----------
    length_s : float
        Length [s] of the flight-log window centred on the pass (extended to cover all of
        the pass's photos).
    method : {'mean', 'interp'}
        Average over the window (the paper), or interpolate at the pass time.
    max_gap_s : float
        Photos closer than this in time [s] belong to one pass (:func:`group_passes`).
    """

    length_s: float = 4.0
    method: str = "mean"
    max_gap_s: float = 10.0

    def __post_init__(self):
        if self.method not in ("mean", "interp"):
            raise ValueError(f"method must be 'mean' or 'interp', got {self.method!r}")
        if not self.length_s >= 0:
            raise ValueError(f"window must be >= 0 s, got {self.length_s}")


@dataclass(frozen=True)
class StaticSources:
    """Where the static sources sit relative to the aircraft's reference point.

    Attributes
    ----------
    basic_m, noseboom_m : array_like, shape (3,), optional
        The basic static ports and the noseboom static orifices relative to the reference
        point, body axes [m]. Given, a source is compared with the free-stream pressure at
        its own height (the log's ``theta`` and ``phi`` over the pass); otherwise with the
        pressure at the reference point.
    """

    basic_m: Any = None
    noseboom_m: Any = None

    def offsets(self) -> dict[str, Any]:
        """``{"basic": basic_m, "noseboom": noseboom_m}``."""
        return {"basic": self.basic_m, "noseboom": self.noseboom_m}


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


def build_pass_points(photos: list[PhotoHeight], log: dict[str, np.ndarray],
                      atmosphere: RunwayAtmosphere, *, window: PassWindow = PassWindow(),
                      sources: StaticSources = StaticSources(), radio_height=None,
                      radio_check: bool = True, height_error_floor_m: float = 0.0
                      ) -> list[PassPoint]:
    """One :class:`PassPoint` per pass of `photos`, with the flight log reduced over it.

    Parameters
    ----------
    photos : list of PhotoHeight
        The photographs; those whose status is not ``ok`` carry no height.
    log : dict
        Flight-log channels: ``t``, ``pst``, ``pst_nb``, ``ptot``, ``oat`` [SI] and
        optionally ``theta``, ``phi`` [rad], ``flaps`` [deg].
    atmosphere : RunwayAtmosphere
        Eq. 1's test-day atmosphere (runway elevation [m], QNH [Pa], t0 [K]).
    window : PassWindow
        The flight-log window of a pass and how it is reduced, and how photos are grouped.
    sources : StaticSources
        The static sources' positions relative to the reference point (they need the log's
        ``theta``).
    radio_height : callable, optional
        ``radio_height(t_start, t_end) -> height of the reference point [m]`` from the
        radio altimeter, for the comparison of sources.
    radio_check : bool
        With `radio_height`: a pass whose camera height disagrees with the radio altimeter
        beyond 3 sigma (:func:`flyby.photogrammetry.crosschecks.radio_outliers`, the paper's Fig.
        4) gets that as its status and is left out of the fits (its heights stay in the point).
    height_error_floor_m : float
        Added in quadrature to each pass's height std (unmodelled flight path deviation
        between exposures).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 20.0, 0.1)
    >>> log = {"t": t, "pst": np.full_like(t, 100_150.0), "pst_nb": np.full_like(t, 100_160.0),
    ...        "ptot": np.full_like(t, 104_000.0), "oat": np.full_like(t, 290.0)}
    >>> [p] = build_pass_points([PhotoHeight("a.jpg", "east", 10.0, 30.0, 0.3)], log,
    ...                         RunwayAtmosphere(83.0, 101_200.0, 291.15))
    >>> p.name, p.status, round(p.dp_basic - p.dp_noseboom, 6)
    ('pass01', 'ok', -10.0)
    """
    if any(v is not None for v in sources.offsets().values()) and "theta" not in log:
        raise ValueError("the flight log has no 'theta': the static source positions of the "
                         "site need the pitch attitude to move the reference height to them")
    labels = group_passes([p.time for p in photos], window.max_gap_s)
    points = [_pass_point(f"pass{k + 1:02d}",
                          [p for p, lab in zip(photos, labels, strict=True) if lab == k],
                          log, atmosphere, window, sources, radio_height, height_error_floor_m)
              for k in range(labels.max() + 1 if labels.size else 0)]
    if radio_check and radio_height is not None:
        ok = [i for i, p in enumerate(points) if p.ok and np.isfinite(p.height_radio_m)]
        statuses, _ = radio_outliers([points[i].height_m for i in ok],
                                     [points[i].height_std_m for i in ok],
                                     [points[i].height_radio_m for i in ok])
        for i, st in zip(ok, statuses, strict=True):
            if st != "ok":
                points[i] = replace(points[i], status=st)
    return points


def _pass_point(name, members, log, atm, window, sources, radio_height, floor_m
                ) -> PassPoint:
    """The :class:`PassPoint` of one pass's photos `members`, built at once."""
    t_log = np.asarray(log["t"], dtype=float)
    step = float(np.median(np.diff(t_log))) if t_log.size > 1 else np.inf
    times = np.array([p.time for p in members])
    tc = float(times.mean())
    t_start = min(tc - window.length_s / 2, times.min())
    t_end = max(tc + window.length_s / 2, times.max())
    good = [p for p in members if p.status == "ok" and np.isfinite(p.height_m)
            and np.isfinite(p.height_std_m) and p.height_std_m > 0]
    by_cam: dict[str, list[PhotoHeight]] = {}
    for p in good:
        by_cam.setdefault(p.camera, []).append(p)
    base = {"name": name, "files": [p.file for p in members], "time": tc, "t_start": t_start,
            "t_end": t_end,
            "heights_by_camera": {cam: float(np.mean([p.height_m for p in ps]))
                                  for cam, ps in by_cam.items()}}
    if radio_height is not None:
        base["height_radio_m"] = float(radio_height(t_start, t_end))
    if t_start < t_log[0] or t_end > t_log[-1]:
        return PassPoint(**base, status=f"pass time {t_start:.1f}-{t_end:.1f} s is outside "
                                        f"the flight log ({t_log[0]:.1f}-{t_log[-1]:.1f} s)")
    inside = t_log[(t_log >= t_start - step) & (t_log <= t_end + step)]
    if inside.size < 2 or np.max(np.diff(inside)) > 5 * step:
        return PassPoint(**base, status=f"the flight log has a gap during the pass "
                                        f"({t_start:.1f}-{t_end:.1f} s)")

    def over_pass(channel: str) -> float:
        return reduce_log(t_log, log[channel], t_start, t_end, window.method)

    read = {name: over_pass(name) for name in ("pst", "pst_nb", "ptot", "oat")}
    if "theta" in log:
        read["theta"] = over_pass("theta")
        read["phi"] = over_pass("phi") if "phi" in log else 0.0
    if "flaps" in log:
        read["flaps"] = float(np.round(over_pass("flaps")))
    if not good:
        reasons = sorted({p.status for p in members if p.status != "ok"}) or ["no height"]
        return PassPoint(**base, **read, status="no height from any photo: "
                                                + "; ".join(reasons))
    w = np.array([1 / p.height_std_m**2 for p in good])
    h = np.array([p.height_m for p in good])
    height = float(np.sum(w * h) / np.sum(w))
    height_std = float(np.sqrt(1 / np.sum(w) + floor_m**2))
    p_ref = float(atm.pressure(height))  # Eq. 1
    dpdh = abs(float(atm.pressure(height + 0.5)) - p_ref) / 0.5
    phi, theta = read.get("phi", np.nan), read.get("theta", np.nan)
    at_source = {}
    for src, off in sources.offsets().items():
        h_src = height if off is None else float(height_of_body_point(
            height, phi, theta, np.zeros(3), off))
        at_source[f"p_ref_{src}"] = float(atm.pressure(h_src))  # Eq. 1 at the source's height
    h_radio = base.get("height_radio_m", np.nan)
    qc = read["ptot"] - p_ref
    return PassPoint(**base, **read, **at_source, height_m=height, height_std_m=height_std,
                     p_ref=p_ref, p_ref_std=dpdh * height_std,
                     p_ref_radio=(float(atm.pressure(h_radio)) if np.isfinite(h_radio)
                                  else np.nan),
                     qc=qc, vcas=float(cas_from_impact_pressure(max(qc, 0.0))),
                     mach=float(mach_from_impact_pressure(max(qc, 0.0), p_ref)),
                     dp_basic=read["pst"] - at_source["p_ref_basic"],
                     dp_noseboom=read["pst_nb"] - at_source["p_ref_noseboom"])
