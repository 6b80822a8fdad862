"""Faults of a record: jumps (two records glued together) and stuck channels.

Part of :mod:`flowangles.calibration.data_compatibility`: a sample where an angle, vtas or h
steps by far more than its neighbours and than the other channels allow (Eq. A-C predict
the step; a heading wrapping through +-180 deg is no jump), and a channel held at one value
over most of the record while the channels it depends on move.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from flowangles.calibration.air_data_units import channel_list
from flowangles.calibration.compatibility_result import CompatibilityFinding
from flowangles.calibration.increment_fits import (
    ACCEL,
    ANGLES,
    ATTITUDE,
    DEG,
    RATES,
    Record,
    airspeed_rate,
    euler_rates,
    flow_angles,
    vertical_speed,
    wrap_angle,
)
from flyby.physics.atmosphere import P_MAX, P_MIN, pressure_altitude

JUMP_K = 12.0
"""A one-sample residual (step minus the step the other channels allow) beyond 12 robust
standard deviations (1.4826 MAD, at least the quantization step) ... (largest on clean
data: 7 simulated, with noise and severe turbulence at 10-50 Hz; 35 on ATTAS Ail1, phi in
the rolls, where the attitude lags the gyros, and JUMP_MIN holds; the ATTAS splice:
65-420)"""
JUMP_MIN = {"phi": 0.5 * DEG, "theta": 0.5 * DEG, "psi": 0.5 * DEG, "vtas": 1.0, "h": 5.0}
"""... and beyond these sizes [rad, m/s, m] is a step (largest on clean data: ATTAS phi 0.33
deg, h 2.6 m, vtas 0.7 m/s; simulated vtas in severe turbulence 11 m/s at 10 Hz, where
JUMP_K holds; the ATTAS splice Ail1|Rud1: theta 2.4 deg, psi 1 deg, vtas 4.5 m/s, h 10 m)."""
JUMP_GROUP = 3
"""Steps within 3 samples of each other are one event."""
JUMP_PERSIST_S = 0.2
"""A jump shifts the channel against its prediction for good: the medians over 0.2 s (at
least 3 samples) before and after it differ by more than the threshold; a spike that
returns (ATTAS qst02 vtas near the stall, 3 m/s for one sample) is no jump."""
MAX_JUMPS = 3
"""At most 3 jump findings per record (then a count)."""
STUCK_FRACTION = 0.8
"""A channel held at one value over 80 % of a record ..."""
STUCK_MIN_S = 2.0
"""... of at least 2 s ..."""
STUCK_MOVES = {"altitude": 15.0, "speed": 3.0, "angle": 2.0 * DEG}
"""... is stuck when a quantity it depends on moves meanwhile by more than this [m, m/s, rad]
(ATTAS h_rad at 2517.2 m while h moves by 40-110 m) ..."""
STUCK_MOVES_OAT = 300.0
"""... and the static temperature when the altitude moves by 300 m (2 K of the standard lapse
rate; a probe recorded in steps of 0.5 K stays put over 15 m)."""

_JUMPERS = ("phi", "theta", "psi", "vtas", "h")   # the channels with a predictor


# ---------------------------------------------------------------------------- jumps

def _predicted_rates(rec: Record, ch: Mapping, g: float, r_imu) -> dict[str, NDArray]:
    """The rate of each channel with a predictor, from the other channels."""
    out = {}
    if all(c in ch for c in RATES + ATTITUDE):
        rates = euler_rates(ch["p"], ch["q"], ch["r"], ch["phi"], ch["theta"])
        out.update((c, x) for c, x in zip(ANGLES, rates, strict=True) if c in ch)
    flow = flow_angles(ch)
    if "vtas" in ch and all(c in ch for c in ACCEL + RATES + ATTITUDE):
        f = np.column_stack([ch[c] for c in ACCEL])
        out["vtas"] = airspeed_rate(f, ch["phi"], ch["theta"], *(flow or (0.0, 0.0)), g=g)
    if "h" in ch and "gps_vd" in ch:
        out["h"] = -ch["gps_vd"]
    elif "h" in ch and all(c in ch for c in ("vtas", "phi", "theta")):
        out["h"] = vertical_speed(ch["vtas"], ch["phi"], ch["theta"], *(flow or (0.0, 0.0)))
    return out


def _step_residuals(rec: Record, y: NDArray, rate: NDArray, wrap: bool) -> NDArray:
    """One-sample steps of `y` minus those of the integral of `rate` (NaN across gaps)."""
    e = np.diff(y) - np.diff(rec.integral(rate))
    e = wrap_angle(e) if wrap else e
    gap = np.ones(e.size, bool)
    for s in rec.segments:
        gap[s.start:s.stop - 1] = False
    e[gap] = np.nan
    return e


def _jump_steps(rec: Record, ch: Mapping, name: str, rate: NDArray) -> dict[int, float]:
    """Steps (index of the sample before) of channel `name` beyond the jump thresholds that
    persist (a spike that returns is no jump), with their size over the threshold."""
    e = _step_residuals(rec, ch[name], rate, wrap=name in ("psi", "phi"))
    fin = np.isfinite(e)
    if fin.sum() < 10:
        return {}
    dev = np.abs(e - np.nanmedian(e))
    s = 1.4826 * np.nanmedian(dev)
    d = np.abs(np.diff(ch[name]))
    lsb = float(np.min(d[d > 0])) if np.any(d > 0) else 0.0
    limit = max(JUMP_K * max(s, lsb), JUMP_MIN[name])
    idx = np.flatnonzero(fin & (dev > limit))
    level = np.concatenate([[0.0], np.cumsum(np.where(fin, e, 0.0))])   # y - its prediction
    m = max(3, int(round(JUMP_PERSIST_S / rec.step)))
    out: dict[int, float] = {}
    for group in np.split(idx, np.flatnonzero(np.diff(idx) > JUMP_GROUP) + 1):
        if group.size == 0:
            continue
        a, b = int(group[0]), int(group[-1]) + 1
        shift = np.median(level[b:b + m]) - np.median(level[max(0, a - m + 1):a + 1])
        if abs(shift) > limit:
            out.update({int(i): float(dev[i] / limit) for i in group})
    return out


def jump_check(rec: Record, ch: Mapping, source: str, g: float, r_imu, rows, skip: set,
                notes: dict) -> list[CompatibilityFinding]:
    rates = {k: v for k, v in _predicted_rates(rec, ch, g, r_imu).items() if k not in skip}
    if not rates:
        notes["jumps"] = "skipped: no channel with a predictor"
        return []
    steps = {name: _jump_steps(rec, ch, name, rate) for name, rate in rates.items()}
    events = _group_events(steps)
    notes["jumps"] = f"ran on {', '.join(rates)}: {len(events)} event(s)"
    out = [_jump_finding(rec, ch, source, ev, rows) for ev in events[:MAX_JUMPS]]
    if len(events) > MAX_JUMPS:
        rest = events[MAX_JUMPS:]
        first = min(rest[0][c][0] for c in rest[0])
        chs = tuple(c for c in _JUMPERS if any(c in ev for ev in rest))
        out.append(CompatibilityFinding(
            "jump", chs, f"{source}: {len(rest)} more jumps of {channel_list(chs)}, the first "
            f"between {_at(rows, first)} and {_at(rows, first + 1)} (t = "
            f"{rec.t[first + 1]:.9g} s); cut the file into records without jumps", None,
            first + 1, float(rec.t[first + 1])))
    return out


def _group_events(steps: Mapping[str, dict[int, float]]) -> list[dict[str, list[int]]]:
    """Steps of all channels grouped into events (within JUMP_GROUP samples)."""
    allsteps = sorted((i, c) for c, d in steps.items() for i in d)
    events: list[dict[str, list[int]]] = []
    last = None
    for i, c in allsteps:
        if last is None or i - last > JUMP_GROUP:
            events.append({})
        events[-1].setdefault(c, []).append(i)
        last = i
    return events


def _at(rows, i: int) -> str:
    return f"row {int(rows[i])}" if rows is not None else f"sample {i + 1}"


def _jump_finding(rec: Record, ch: Mapping, source: str, ev: Mapping[str, list[int]],
                  rows) -> CompatibilityFinding:
    first = min(min(v) for v in ev.values())
    last = max(max(v) for v in ev.values())
    chs = [c for c in _JUMPERS if c in ev]
    sizes = []
    for c in chs:
        d = ch[c][last + 1] - ch[c][first]
        d = float(wrap_angle(d)) if c in ("phi", "psi") else float(d)
        sizes.append(f"{c} by {d / DEG:.3g} deg" if c in ANGLES else
                     f"{c} by {d:.3g} {'m/s' if c == 'vtas' else 'm'}")
    n = last + 1 - first
    where = (f"between {_at(rows, first)} and {_at(rows, last + 1)} (t = "
             f"{rec.t[first]:.9g} to {rec.t[last + 1]:.9g} s"
             + (f", {n} samples" if n > 1 else "") + ")")
    look = "jump" if len(chs) > 1 else "jumps"
    return CompatibilityFinding(
        "jump", tuple(chs), f"{source}: {channel_list(chs)} {look} {where}, {', '.join(sizes)}, "
        f"far beyond what the other channels allow: two records glued together, or a "
        f"recorder fault; cut the file there (t_start/t_end) or fix it", None, first + 1,
        float(rec.t[first + 1]))


# ---------------------------------------------------------------------------- stuck

_MOVERS = {   # channel: (kind of movement, channels that move it)
    "h": ("altitude", ("pst", "pst_nb", "h_rad", "gps_d")),
    "pst": ("altitude", ("h", "pst_nb", "h_rad", "gps_d")),
    "pst_nb": ("altitude", ("h", "pst", "h_rad", "gps_d")),
    "h_rad": ("altitude", ("h", "pst", "pst_nb", "gps_d")),
    "oat": ("altitude", ("h", "pst", "pst_nb", "gps_d")),
    "ptot": ("speed", ("vtas", "mach", "pdyn")),
    "pdyn": ("speed", ("vtas", "mach", "ptot")),
    "vtas": ("speed", ("mach", "pdyn", "ptot")),
    "mach": ("speed", ("vtas", "pdyn", "ptot")),
    "phi": ("angle", ("int_p",)), "theta": ("angle", ("int_q",)), "psi": ("angle", ("int_r",)),
    "p": ("angle", ("phi",)), "q": ("angle", ("theta",)), "r": ("angle", ("psi",)),
    "ax": ("angle", ("theta",)), "az": ("angle", ("theta", "phi")),
    "ay": ("angle", ("phi", "psi")),
    "alpha": ("angle", ("theta",)), "pda": ("angle", ("theta",)),
    "beta": ("angle", ("psi", "phi")), "pdb": ("angle", ("psi", "phi")),
}
"""Which channels say that a channel must move: a stuck ``h_rad`` while ``h`` climbs."""


def _as_mover(rec: Record, ch: Mapping, name: str, kind: str) -> NDArray | None:
    """Channel `name` in the unit of `kind` (altitude [m], speed [m/s], angle [rad])."""
    if name.startswith("int_"):
        return rec.integral(ch[name[4:]]) if name[4:] in ch else None
    if name not in ch:
        return None
    x = ch[name]
    if name in ("pst", "pst_nb"):
        return None if np.any(x <= P_MIN) or np.any(x >= P_MAX) else pressure_altitude(x)
    if name == "gps_d":
        return -x
    if name == "mach":
        return 340.0 * x
    if name in ("pdyn",):
        return np.sqrt(np.maximum(2.0 * x / 1.225, 0.0))
    if name == "ptot":
        return None
    return np.unwrap(x) if name == "psi" else x


def _flat_run(x: NDArray) -> tuple[int, int, str]:
    """(start, length, value) of the longest run of equal consecutive values, or the whole of
    `x` if it only toggles between two values (stuck within its quantization)."""
    change = np.flatnonzero(np.diff(x) != 0) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [x.size]]))
    k = int(np.argmax(lengths))
    if lengths[k] < STUCK_FRACTION * x.size:
        values = np.unique(x)
        if values.size == 2:
            return 0, x.size, f"{values[0]:.6g} or {values[1]:.6g}"
    return int(starts[k]), int(lengths[k]), f"{x[starts[k]]:.6g}"


def stuck_check(rec: Record, ch: dict, source: str, notes: dict
                 ) -> list[CompatibilityFinding]:
    out = []
    for name, (kind, movers) in _MOVERS.items():
        if name not in ch:
            continue
        found = _stuck_in(rec, ch, name, kind, movers)
        if found is not None:
            out.append(CompatibilityFinding("stuck", (name,), f"{source}: {name} {found}; it "
                                            f"is left out of the analysis"))
    for f in out:
        ch.pop(f.channels[0])
    notes["stuck"] = "ran: " + (", ".join(f.channels[0] for f in out) or "none")
    return out


def _stuck_in(rec: Record, ch: Mapping, name: str, kind: str, movers) -> str | None:
    """Why channel `name` is stuck (the run and what moved meanwhile), or None."""
    for s in rec.segments:
        x = ch[name][s]
        start, length, value = _flat_run(x)
        t = rec.t[s]
        span = t[min(start + length, x.size) - 1] - t[start]
        if length < STUCK_FRACTION * x.size or span < STUCK_MIN_S:
            continue
        run = slice(s.start + start, s.start + start + length)
        for m in movers:
            y = _as_mover(rec, ch, m, kind)
            if y is None or m in (name, f"int_{name}"):
                continue
            moved = float(np.ptp(y[run]))
            if moved > (STUCK_MOVES_OAT if name == "oat" else STUCK_MOVES[kind]):
                unit = {"altitude": "m", "speed": "m/s", "angle": "deg"}[kind]
                size = moved / DEG if kind == "angle" else moved
                what = f"the integral of {m[4:]}" if m.startswith("int_") else m
                return (f"holds {value} over {100 * length / x.size:.0f} % of the "
                        f"record (t = {t[start]:.9g} to {t[start] + span:.9g} s) while "
                        f"{what} moves by {size:.3g} {unit}: stuck, or out of its range")
    return None
