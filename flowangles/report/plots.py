"""Figures of the calibration report, drawn from the result files' objects and flight data.

Matplotlib lives only here. Every ``plot_*`` draws on the axes it is given (a new figure
when None) and returns the artists it made; multi-panel figures take a Figure (or
SubFigure) and return their axes. Units shown: knots, hPa, degrees where a flight-test
engineer reads them; the data are SI.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

# the flyby's Fig. 4, drawn by the one function flyby static uses
from flyby.static.plots import plot_heights_by_source

__all__ = [
    "KT",
    "KPoint",
    "plot_cost_history",
    "plot_envelope",
    "plot_flow_angles",
    "plot_heights_by_source",
    "plot_k_vs_mach",
    "plot_overview",
    "plot_photo",
    "plot_photo_heights",
    "plot_position_error",
    "plot_static_pressures",
    "plot_timehistories",
    "plot_windbox_track",
    "polynomial_bands",
]

KT = 1852.0 / 3600.0
KIND_COLORS = {"dynamic": "tab:blue", "sideslip": "tab:orange", "accel": "tab:green",
               "windbox": "tab:purple", "flyby": "tab:red"}


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    return ax


def _figure(fig):
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(7, 6), layout="constrained")
    return fig


def _f(x) -> float:
    return np.nan if x is None else float(x)


def plot_envelope(summaries: Sequence, ax=None):
    """Mach range against pressure altitude of each maneuver, coloured by kind.

    `summaries` are objects with ``kind``, ``mach`` (lo, mean, hi) and ``altitude`` (lo,
    mean, hi) [m].
    """
    ax = _axes(ax)
    art, seen = [], set()
    for s in summaries:
        if not np.all(np.isfinite(s.mach)) or not np.all(np.isfinite(s.altitude)):
            continue
        c = KIND_COLORS.get(s.kind, "0.3")
        label = s.kind if s.kind not in seen else None
        seen.add(s.kind)
        h = np.array(s.altitude) / 0.3048
        art += ax.plot([s.mach[0], s.mach[2]], [h[1], h[1]], "-", color=c, lw=2, alpha=0.7)
        art += ax.plot([s.mach[1]], [h[1]], "o", color=c, label=label)
    ax.set_xlabel("Mach number [-]")
    ax.set_ylabel("pressure altitude [ft]")
    ax.grid(alpha=0.3)
    if seen:
        ax.legend(fontsize=8)
    ax.set_title("Test points: Mach range and altitude of every maneuver")
    return art


def plot_photo(image: np.ndarray, title: str = "", ax=None):
    """A photograph (array from :func:`matplotlib.image.imread`) without axes."""
    ax = _axes(ax)
    art = [ax.imshow(image)]
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)
    return art


def plot_photo_heights(rows: Sequence, ax=None):
    """Height per photograph of ``flybys.csv`` rows, by camera, against time."""
    ax = _axes(ax)
    art = []
    for j, cam in enumerate(sorted({r.camera for r in rows})):
        rr = [r for r in rows if r.camera == cam and r.status == "ok"]
        t = np.array([r.time for r in rr])
        h = np.array([r.height_m for r in rr])
        s = np.nan_to_num(np.array([r.height_std_m for r in rr]))
        art.append(ax.errorbar(t, h, yerr=1.96 * s, fmt="os^vD"[j % 5], mfc="none", capsize=2,
                               label=f"camera {cam}"))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("height above runway [m]")
    ax.grid(alpha=0.3)
    if art:
        ax.legend(fontsize=8)
    ax.set_title("Heights from the photographs (flybys.csv)")
    return art


def plot_static_pressures(pe, ax=None):
    """Static pressure per pass: reference and both sources against speed (paper Fig. 5)."""
    from flyby.static.plots import draw_static_pressures

    return draw_static_pressures(pe.used_points, ax)


def polynomial_bands(fit, v: np.ndarray, residuals: np.ndarray | None = None):
    """Fit value and the half-widths of its confidence and prediction bands at speeds `v`.

    From the ``coefficients``, ``covariance``, ``dof`` and ``level`` of a
    :class:`~flyby.static.position_error_file.SourceFit`; the prediction band adds the scatter of
    `residuals` (the used passes about the fit) [Pa]. Returns ``(y, half_conf, half_pred)``.
    """
    from scipy import stats

    c = np.asarray(fit.coefficients, dtype=float)
    cov = fit.covariance
    a = np.vander(np.asarray(v, dtype=float), c.size, increasing=True)
    dof, level = fit.dof, fit.level
    q = stats.t.ppf(0.5 + level / 2, dof) if dof > 0 else stats.norm.ppf(0.5 + level / 2)
    var = np.einsum("ij,jk,ik->i", a, cov, a)
    s2 = 0.0
    if residuals is not None and residuals.size > c.size:
        s2 = float(np.sum(residuals**2) / (residuals.size - c.size))
    return a @ c, q * np.sqrt(var), q * np.sqrt(var + s2)


def plot_position_error(pe, source: str = "noseboom", ax=None):
    """Position error dp against calibrated airspeed with fit and bands (paper Fig. 6)."""
    from flyby.static.plots import PositionErrorCurve, draw_position_error

    fit = pe.fits[source]
    pts = pe.used_points
    v = np.array([p.vcas for p in pts])
    dp = np.array([p.dp(source) for p in pts])
    out = np.array([source in p.outlier_in for p in pts], dtype=bool)
    ok = np.isfinite(v) & np.isfinite(dp)
    used = ok & ~out
    c = np.asarray(fit.coefficients, dtype=float)
    resid = dp[used] - np.vander(v[used], c.size, increasing=True) @ c
    vv = np.linspace(np.min(v[ok]), np.max(v[ok]), 100) if ok.any() else np.linspace(50, 130)
    y, hc, hp = polynomial_bands(fit, vv, resid)
    curve = PositionErrorCurve(tuple(c), fit.level, vv, y, (y - hc, y + hc), (y - hp, y + hp))
    return draw_position_error(curve, source, (v[used], dp[used]),
                               (v[ok & out], dp[ok & out]), ax)


def _zoom_window(t: np.ndarray, y: np.ndarray, width: float) -> tuple[float, float]:
    """A window of `width` [s] around the fastest change of `y`."""
    ok = np.isfinite(y)
    if ok.sum() < 3 or t[-1] - t[0] <= width:
        return float(t[0]), float(t[-1])
    i = int(np.nanargmax(np.abs(np.gradient(np.where(ok, y, np.nanmean(y)), t))))
    lo = min(max(t[i] - width / 2, t[0]), t[-1] - width)
    return float(lo), float(lo + width)


def plot_timehistories(th, maneuver: str, channels: Sequence[str],
                       units: Mapping[str, str] | None = None, fig=None, zoom_s: float = 4.0):
    """Measured (solid) against estimated (dashed) and, if present, the model without
    delays (dotted) of one maneuver: full record left, an expanded time scale right
    (paper Fig. 8-9). `th` is a :class:`~flowangles.calibration.fit_histories.FitHistories`."""
    fig = _figure(fig)
    rows = th.rows(maneuver)
    t = th.t[rows]
    axes = fig.subplots(len(channels), 2, squeeze=False,
                        gridspec_kw={"width_ratios": [2.2, 1]})
    for k, ch in enumerate(channels):
        m, e = th.measured[ch][rows], th.estimated[ch][rows]
        nd = th.nodelay.get(ch)
        lo, hi = _zoom_window(t, m, zoom_s)
        for j, ax in enumerate(axes[k]):
            ax.plot(t, m, "k-", lw=1.0, label="measured")
            ax.plot(t, e, "r--", lw=1.0, label="estimated")
            if nd is not None:
                ax.plot(t, nd[rows], ":", color="tab:blue", lw=1.2, label=th.nodelay_label)
            if j == 1:
                ax.set_xlim(lo, hi)
                sel = (t >= lo) & (t <= hi)
                if sel.any() and np.any(np.isfinite(m[sel])):
                    span = np.nanmax(m[sel]) - np.nanmin(m[sel])
                    pad = 0.1 * span if span > 0 else 1.0
                    ax.set_ylim(np.nanmin(m[sel]) - pad, np.nanmax(m[sel]) + pad)
                ax.set_title("expanded time scale", fontsize=8)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        u = (units or {}).get(ch, "")
        axes[k][0].set_ylabel(f"{ch} [{u}]" if u else ch, fontsize=8)
    axes[0][0].legend(fontsize=7, loc="best")
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("time [s]")
    fig.suptitle(f"Maneuver {maneuver}: measured and estimated", fontsize=10)
    return axes


def plot_overview(segments: Sequence[tuple[str, np.ndarray, Mapping[str, tuple]]],
                  channels: Sequence[str], units: Mapping[str, str] | None = None, fig=None):
    """Several maneuvers side by side (paper Fig. 10): one panel per channel, segments
    concatenated, vertical lines between them.

    `segments` are ``(name, t, {channel: (measured, estimated or None)})``; the time axis
    is the elapsed time over the concatenated segments [s]. Segments are labelled by name,
    or by number (in order) when there are more than 12.
    """
    fig = _figure(fig)
    units = units or {}
    axes = fig.subplots(len(channels), 1, sharex=True, squeeze=False)[:, 0]
    start = 0.0
    many = len(segments) > 12                   # then numbers, not names, above the panels
    for k, (name, t, data) in enumerate(segments, 1):
        x = start + (t - t[0])
        for ax, ch in zip(axes, channels, strict=True):
            if ch in data:
                m, e = data[ch]
                ax.plot(x, m, "k-", lw=0.7)
                if e is not None:
                    ax.plot(x, e, "r--", lw=0.7)
            ax.axvline(start, color="0.6", lw=0.6)
        axes[0].text(start, 1.02, str(k) if many else name, fontsize=6, ha="left",
                     va="bottom", rotation=0 if many else 60,
                     transform=axes[0].get_xaxis_transform())
        start = x[-1] + 0.02 * max(x[-1] - x[0], 1.0)
    for ax, ch in zip(axes, channels, strict=True):
        u = units.get(ch, "")
        ax.set_ylabel(f"{ch} [{u}]" if u else ch, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("elapsed time over the maneuvers [s]  (solid measured, dashed "
                        "estimated)", fontsize=8)
    return axes


@dataclass(frozen=True)
class KPoint:
    """One estimate of a sensitivity (or a vane's scale factor) at a Mach number: where it
    comes from (`label`: the legend entry), the Mach number and the range of the maneuvers
    behind it, the value and its std (None when the source states none)."""

    label: str
    mach: float
    mach_lo: float
    mach_hi: float
    value: float
    std: float | None = None


def plot_k_vs_mach(points: Sequence[KPoint], manufacturer: float | None, name: str,
                   ax=None, unit: str = "1/deg"):
    """Sensitivity K [1/deg] against Mach with 95 % bars and the manufacturer's value
    (paper Fig. 12), one bar per :class:`KPoint`; `unit` that of the values (``"-"`` for
    the scale factor of a vane)."""
    ax = _axes(ax)
    art = []
    styles = {}
    for p in points:
        st = styles.setdefault(p.label, "osD^v"[len(styles) % 5])
        xerr = [[p.mach - p.mach_lo], [p.mach_hi - p.mach]]
        yerr = None if p.std is None else 1.96 * p.std
        lab = p.label if not any(a.get_label() == p.label for a in art) else None
        art.append(ax.errorbar([p.mach], [p.value], xerr=xerr, yerr=yerr, fmt=st,
                               capsize=3, label=lab))
    if manufacturer is not None:
        art.append(ax.axhline(manufacturer, color="k", ls="--", lw=1,
                              label=f"manufacturer {manufacturer:g}"
                                    + (" /deg" if unit == "1/deg" else "")))
    ax.set_xlabel("Mach number [-]")
    ax.set_ylabel(f"{name} [{unit}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{name} against Mach (bars: 95 %, Mach range)", fontsize=9)
    return art


def plot_windbox_track(tracks: Sequence[tuple[str, np.ndarray, np.ndarray]],
                       wind: tuple[float, float] | None = None, ax=None):
    """Horizontal GPS track of each wind box (north against east) [m] (paper Fig. 13),
    with the estimated wind as an arrow (`wind` = (north, east) [m/s])."""
    ax = _axes(ax)
    art = []
    for name, n, e in tracks:
        ok = np.isfinite(n) & np.isfinite(e)          # GPS fixes only (NaN between them)
        n, e = n[ok], e[ok]
        art += ax.plot(e / 1000.0, n / 1000.0, lw=1.0, label=name)
        art += ax.plot(e[:1] / 1000.0, n[:1] / 1000.0, "ko", ms=4)
    if wind is not None and tracks and np.all(np.isfinite(wind)):
        speed = float(np.hypot(*wind))
        if speed > 0:
            ax.annotate("", xy=(0.85 + 0.1 * wind[1] / speed, 0.85 + 0.1 * wind[0] / speed),
                        xytext=(0.85, 0.85), xycoords="axes fraction",
                        arrowprops={"arrowstyle": "->", "lw": 2, "color": "tab:red"})
            ax.text(0.85, 0.72, f"wind {speed:.1f} m/s", transform=ax.transAxes,
                    ha="center", fontsize=8, color="tab:red")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    if tracks:
        ax.legend(fontsize=8, loc="lower left")
    ax.set_title("Wind-box flight track (GPS)")
    return art


def plot_flow_angles(t: np.ndarray, curves: Mapping[str, Mapping[str, np.ndarray]],
                     title: str = "", fig=None):
    """Flow angles [deg] from several sources against time: one panel per angle;
    `curves` maps the angle name to ``{label: values [deg]}``."""
    fig = _figure(fig)
    names = list(curves)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    styles = ("k-", "r--", "b:", "g-.")
    for ax, nm in zip(axes, names, strict=True):
        for j, (label, y) in enumerate(curves[nm].items()):
            ax.plot(t, y, styles[j % 4], lw=1.0, label=label)
        ax.set_ylabel(f"{nm} [deg]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    return axes


def plot_cost_history(diagnosis, ax=None):
    """Cost of the starting model and after each accepted finding (a
    :class:`~flowangles.diagnosis.results_file.DiagnosisFile`)."""
    ax = _axes(ax)
    labels = ["starting model"]
    costs = [_f(diagnosis.initial_cost)]
    for f in diagnosis.findings:
        labels.append(f"+ {f.effect}" + (f" ({f.channel})" if f.channel else ""))
        costs.append(_f(f.details.get("cost_after")))
    if len(costs) == 1 or not np.isfinite(costs[-1]):
        labels.append("final")
        costs.append(_f(diagnosis.final_cost))
    x = np.arange(len(costs))
    art = [ax.bar(x, costs, color=["0.6"] + ["tab:blue"] * (len(costs) - 1))]
    ax.set_xticks(x, labels, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("cost J (Eq. 10)")
    ax.grid(alpha=0.3, axis="y")
    ax.set_title("Cost before and after each finding")
    return art
