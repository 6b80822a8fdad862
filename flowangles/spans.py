"""Maneuver time spans proposed from a long log: turns, straight legs, loiters and wind boxes,
doublets and pulses of the control inputs (or of the rates), as ``[[maneuver]]`` entries.

Turning is read from the heading rate (``psi`` unwrapped, else the GPS track from ``gps_vn``,
``gps_ve``), smoothed over ``smooth_s``: a sample turns when its rate exceeds
``turn_rate_deg_s``, flies straight below ``straight_rate_deg_s``. Runs of turning longer than
``min_turn_s`` are turns; a turn through ``loiter_deg`` or more is a loiter (circles: kind
``windbox``, which the airspeed-and-wind calibration and the wind-box filter read). Runs of
straight flight longer than ``min_straight_s`` are legs (kind ``accel``, the calibration's
level accelerations and steady legs; the detail gives the airspeed change). A single turn is
kind ``windbox`` too, but alone too little turning for the airspeed scale. A sequence of
legs and turns whose heading coverage (:func:`flowangles.windbox.pitot_wind_data.heading_coverage`)
reaches ``box_deg`` within ``max_box_s`` is a wind box (kind ``windbox``).

Inputs: each control channel (``de``, ``da``, ``dr``; without them the rates ``q``, ``p``,
``r``) less its running median over ``baseline_s`` (which follows trims, turns and slow
ramps); an excursion beyond ``max(k_noise * noise, floor)`` with an edge faster than
``edge_rate`` (a step input's, not a trim's) is a pulse when one-signed, a doublet with one
sign change, a multistep (3-2-1-1) with more; excursions closer than ``merge_s`` are one
maneuver, padded by ``pad_before_s``/``pad_after_s`` for the response (kind ``dynamic``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter, uniform_filter1d

from flowangles.windbox.pitot_wind_data import heading_coverage

__all__ = ["Span", "SpanOptions", "propose_spans", "spans_toml"]

_DEG = np.pi / 180.0


@dataclass(frozen=True)
class Span:
    """A proposed maneuver: ``kind`` (campaign kinds), what was seen (``what``: turn,
    loiter, windbox, straight, pulse, doublet, multistep), ``t_start``/``t_end`` [s] on the
    log's clock and a one-line ``detail`` (heading change, channel, amplitude)."""

    kind: str
    what: str
    t_start: float
    t_end: float
    detail: str


@dataclass(frozen=True)
class SpanOptions:
    """Thresholds of :func:`propose_spans` (rates [deg/s], times [s], speeds [m/s])."""

    smooth_s: float = 3.0
    turn_rate_deg_s: float = 1.0
    straight_rate_deg_s: float = 0.4
    min_turn_s: float = 8.0
    loiter_deg: float = 330.0
    min_straight_s: float = 20.0
    box_deg: float = 330.0
    max_box_s: float = 1800.0
    baseline_s: float = 10.0
    k_noise: float = 8.0
    floor_deg: float = 1.0          # controls [deg]; rates: [deg/s]
    edge_rate_deg_s: float = 5.0    # controls [deg/s]; rates: [deg/s^2]
    merge_s: float = 4.0
    pad_before_s: float = 2.0
    pad_after_s: float = 8.0


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of the runs of True."""
    m = np.r_[False, mask, False].astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def _heading(ch: Mapping[str, np.ndarray]) -> tuple[np.ndarray, str]:
    if "psi" in ch and np.all(np.isfinite(ch["psi"])):
        return np.unwrap(np.asarray(ch["psi"], dtype=float)), "psi"
    if "gps_vn" in ch and "gps_ve" in ch:
        vn, ve = (np.asarray(ch[c], dtype=float) for c in ("gps_vn", "gps_ve"))
        ok = np.isfinite(vn) & np.isfinite(ve)
        t = np.asarray(ch["t"], dtype=float)
        trk = np.unwrap(np.arctan2(ve[ok], vn[ok]))
        return np.interp(t, t[ok], trk), "GPS track"
    raise ValueError("spans: neither 'psi' nor 'gps_vn', 'gps_ve' recorded: no heading to "
                     "find turns in")


def _turns_and_legs(t, psi, ch, o: SpanOptions) -> list[Span]:
    dt = float(np.median(np.diff(t)))
    w = max(1, int(round(o.smooth_s / dt)))
    rate = uniform_filter1d(np.gradient(psi, t), w, mode="nearest") / _DEG
    out = []
    for sign in (1.0, -1.0):
        for a, b in _runs(sign * rate > o.turn_rate_deg_s):
            if t[b] - t[a] < o.min_turn_s:
                continue
            turn = float(np.degrees(psi[b] - psi[a]))
            loiter = abs(turn) >= o.loiter_deg
            out.append(Span("windbox", "loiter" if loiter else "turn",
                            float(t[a]), float(t[b]),
                            f"{'loiter' if loiter else 'turn'} of {turn:+.0f} deg "
                            f"({'right' if turn > 0 else 'left'}) at "
                            f"{np.mean(np.abs(rate[a:b + 1])):.1f} deg/s"))
    v = next((np.asarray(ch[c], dtype=float) for c in ("vtas", "vias") if c in ch), None)
    for a, b in _runs(np.abs(rate) < o.straight_rate_deg_s):
        if t[b] - t[a] < o.min_straight_s:
            continue
        dv = float(np.ptp(v[a:b + 1])) if v is not None else float("nan")
        hdg = round(float(np.degrees(np.mean(psi[a:b + 1])))) % 360
        speed = f", airspeed varies by {dv:.1f} m/s" if np.isfinite(dv) else ""
        out.append(Span("accel", "straight", float(t[a]), float(t[b]),
                        f"straight leg, heading {hdg} deg{speed}"))
    return sorted(out, key=lambda s: s.t_start)


def _boxes(t, psi, segs: list[Span], o: SpanOptions) -> list[Span]:
    """Wind boxes: from each turn on, legs and turns until the heading coverage reaches
    ``box_deg``; greedy, not overlapping."""
    turns = [s for s in segs if s.what in ("turn", "loiter")]
    out, i = [], 0
    while i < len(turns):
        start = turns[i].t_start
        j = i
        while j < len(turns) and turns[j].t_end - start <= o.max_box_s:
            sel = (t >= start) & (t <= turns[j].t_end)
            cov = heading_coverage(psi[sel])
            if cov >= o.box_deg and j > i:
                # the box from one leg before its first turn to one leg after its last, a
                # leg being the box's own median between its turns (a longer straight
                # before or after it belongs to other maneuvers)
                gaps = [turns[k + 1].t_start - turns[k].t_end for k in range(i, j)]
                leg = float(np.median(gaps))
                t0 = max(float(t[0]), start - leg)
                t1 = min(float(t[-1]), turns[j].t_end + leg)
                out.append(Span("windbox", "windbox", float(t0), float(t1),
                                f"wind box: {j - i + 1} turns, heading coverage {cov:.0f} deg"))
                i = j
                break
            j += 1
        i += 1
    return out


def _pulses(t, ch, o: SpanOptions) -> list[Span]:
    names = [c for c in ("de", "da", "dr") if c in ch]
    unit = "deg"
    if not names:
        names, unit = [c for c in ("q", "p", "r") if c in ch], "deg/s"
    dt = float(np.median(np.diff(t)))
    win = max(3, int(round(o.baseline_s / dt)) | 1)
    bursts = []
    for c in names:
        x = np.degrees(np.asarray(ch[c], dtype=float))
        dev = x - median_filter(x, size=win, mode="nearest")
        noise = 1.4826 * np.median(np.abs(np.diff(x) - np.median(np.diff(x)))) / np.sqrt(2)
        thr = max(o.k_noise * noise, o.floor_deg)
        edge = np.abs(np.gradient(uniform_filter1d(x, max(1, int(round(0.1 / dt))),
                                                   mode="nearest"), t))
        for a, b in _runs(np.abs(dev) > thr):
            lo, hi = max(0, a - int(1.0 / dt)), min(t.size, b + int(1.0 / dt) + 1)
            if edge[lo:hi].max() < o.edge_rate_deg_s:
                continue
            bursts.append((float(t[a]), float(t[b]), c, dev[a:b + 1]))
    bursts.sort(key=lambda x: x[0])
    groups: list[list] = []
    for b in bursts:
        if groups and b[0] - groups[-1][-1][1] <= o.merge_s:
            groups[-1].append(b)
        else:
            groups.append([b])
    out = []
    for g in groups:
        parts = []
        for c in dict.fromkeys(b[2] for b in g):
            devs = np.concatenate([b[3] for b in g if b[2] == c])
            signs = np.sign(devs[np.abs(devs) > 0.3 * np.abs(devs).max()])
            flips = int(np.sum(signs[1:] != signs[:-1]))
            what = "pulse" if flips == 0 else "doublet" if flips == 1 else "multistep"
            parts.append((what, f"{what} on {c} ({np.abs(devs).max():.1f} {unit})"))
        what = parts[0][0] if len({p[0] for p in parts}) == 1 else "inputs"
        t0 = max(float(t[0]), g[0][0] - o.pad_before_s)
        t1 = min(float(t[-1]), max(b[1] for b in g) + o.pad_after_s)
        out.append(Span("dynamic", what, t0, t1, ", ".join(p[1] for p in parts)))
    return out


def propose_spans(channels: Mapping[str, np.ndarray], options: SpanOptions = SpanOptions()
                  ) -> list[Span]:
    """Maneuver spans of a long log (module docstring), in time order.

    Parameters
    ----------
    channels : mapping of str to ndarray
        Contract channels (SI, radians): ``t`` and ``psi`` (or ``gps_vn``, ``gps_ve``);
        ``vtas``/``vias``, ``de``, ``da``, ``dr`` or ``p``, ``q``, ``r`` where recorded.

    Raises
    ------
    ValueError
        Without ``t``, with fewer than 20 samples or without a heading (named).
    """
    if "t" not in channels:
        raise ValueError("spans: channel 't' is missing")
    t = np.asarray(channels["t"], dtype=float)
    if t.size < 20:
        raise ValueError(f"spans: {t.size} samples; at least 20 needed")
    psi, _ = _heading(channels)
    segs = _turns_and_legs(t, psi, channels, options)
    spans = segs + _boxes(t, psi, segs, options) + _pulses(t, channels, options)
    return sorted(spans, key=lambda s: (s.t_start, s.t_end))


def spans_toml(spans: list[Span], file: str, prefix: str = "") -> str:
    """``[[maneuver]]`` entries of `spans` for campaign.toml (file relative to the folder)."""
    count: dict[str, int] = {}
    lines = []
    for s in spans:
        count[s.what] = count.get(s.what, 0) + 1
        name = f"{prefix}{s.what}_{count[s.what]:02d}"
        lines += [f"# {s.detail}, {s.t_end - s.t_start:.1f} s", "[[maneuver]]",
                  f'file = "{file}"', f'kind = "{s.kind}"', f'name = "{name}"',
                  f"t_start = {s.t_start:.3f}", f"t_end = {s.t_end:.3f}", ""]
    return "\n".join(lines)
