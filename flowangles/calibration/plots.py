"""Figures of the output error calibration (paper Fig. 8-12). Matplotlib lives only here.

Each ``plot_*`` draws a :class:`~flowangles.calibration.fit_histories.FitHistories` (the fit's
time histories) and, for the sensitivities against Mach, the
:class:`~flowangles.calibration.estimates_file.EstimatesFile` of the result, onto `fig` (a new
figure when None), and returns the artists it made. :func:`write_figures` draws them into the
PNG files of ``flowangles calibrate`` (:data:`FIGURES`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from flowangles.calibration.estimates_file import EstimatesFile
from flowangles.calibration.fit_histories import FitHistories
from flowangles.figure_files import write_png
from flyby.io.result_set import safe_name

__all__ = ["FIGURES", "plot_delay_comparison", "plot_k_vs_mach", "plot_overview",
           "plot_sideslips", "write_figures"]

FIGURES = ("fit_{maneuver}", "overview", "sideslips", "k_vs_mach")
"""PNG files written (``fit_<maneuver>`` for up to two dynamic maneuvers, paper Fig. 8/9;
``overview`` Fig. 10; ``sideslips`` Fig. 11 when there are any; ``k_vs_mach`` Fig. 12)."""

_LABELS = {"pda": "pda [Pa]", "pdb": "pdb [Pa]", "alpha": "alpha [deg]", "beta": "beta [deg]",
           "vtas": "V [m/s]", "phi": "phi [deg]", "theta": "theta [deg]", "psi": "psi [deg]",
           "h": "h [m]", "gps_vn": "V_N [m/s]", "gps_ve": "V_E [m/s]", "gps_vd": "V_D [m/s]",
           "mach": "Mach [-]", "alpha_deg": "alpha_nb [deg]", "beta_deg": "beta_nb [deg]"}
_DEGREES = {"alpha", "beta", "phi", "theta", "psi"}


def _figure(fig, size=(8.0, 6.0)):
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=size, layout="constrained")
    return fig


def _scale(c: str) -> float:
    return 180.0 / np.pi if c in _DEGREES else 1.0


def _zoom(t: np.ndarray, y: np.ndarray, width: float = 3.0) -> tuple[float, float]:
    """A window of `width` seconds around the fastest change of `y` (the delay shows best)."""
    ok = np.isfinite(y)
    if ok.sum() < 3 or t[-1] - t[0] <= width:
        return float(t[0]), float(t[-1])
    d = np.abs(np.gradient(np.where(ok, y, np.nanmean(y)), t))
    k = int(np.argmax(d))
    lo = float(np.clip(t[k] - width / 2, t[0], t[-1] - width))
    return lo, lo + width


def plot_delay_comparison(fit: FitHistories, maneuver: str,
                          channels: Sequence[str] | None = None, fig=None):
    """Measured against estimated with and without time delays, with a zoomed window.

    The paper's Fig. 8 and 9: for each flow-angle channel (``pda``, ``pdb``, or vane
    ``alpha``, ``beta``) the record (solid), the fit with delays (dashed) and, where the file
    holds one, the fit without delays (dotted); right: 3 s around the fastest change.
    """
    fig = _figure(fig)
    chans = list(channels) if channels is not None else [
        c for c in ("pda", "pdb", "alpha", "beta") if c in fit.channels]
    if not chans:
        raise ValueError(f"channels: none of pda, pdb, alpha, beta in the fit's channels "
                         f"{list(fit.channels)}")
    rows = fit.rows(maneuver)
    t = fit.t[rows] - float(fit.t[rows][0])
    axes = fig.subplots(len(chans), 2, squeeze=False, gridspec_kw={"width_ratios": [2.2, 1]})
    art = []
    for row, c in zip(axes, chans, strict=True):
        s = _scale(c)
        meas = fit.measured[c][rows] * s
        est = fit.estimated[c][rows] * s
        nod = fit.nodelay_of(maneuver, c)
        lo, hi = _zoom(t, meas)
        for ax in row:
            art += ax.plot(t, meas, "k-", lw=1.0, label="measured")
            art += ax.plot(t, est, "r--", lw=1.0, label="estimated, with delays (Eq. 5)")
            if nod is not None:
                art += ax.plot(t, np.asarray(nod) * s, "b:", lw=1.2,
                               label="estimated, no delays (Eq. 4)")
            ax.grid(alpha=0.3)
        row[0].set_ylabel(_LABELS.get(c, c))
        row[0].axvspan(lo, hi, color="0.85", zorder=0)
        row[1].set_xlim(lo, hi)
        sel = (t >= lo) & (t <= hi)
        vals = np.concatenate([meas[sel], est[sel]])
        vals = vals[np.isfinite(vals)]
        if vals.size:
            pad = 0.05 * (vals.max() - vals.min() + 1e-9)
            row[1].set_ylim(vals.min() - pad, vals.max() + pad)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 0].set_title(f"{maneuver}: measured and estimated".replace("$", r"\$"))
    axes[0, 1].set_title("expanded time scale")
    for ax in axes[-1]:
        ax.set_xlabel("time in maneuver [s]")
    return art


def _concatenated(fit: FitHistories, names: Sequence[str]):
    """Sample axis running through the maneuvers one after another, and their boundaries."""
    xs, edges, x0 = [], [0.0], 0.0
    for m in names:
        t = fit.t[fit.rows(m)]
        xs.append(x0 + t - t[0])
        x0 = float(xs[-1][-1]) + float(np.median(np.diff(t)))
        edges.append(x0)
    return xs, edges



def _draw_channel(ax, fit: FitHistories, names, xs, edges, c: str, lw: float) -> list:
    """One row of a time-history figure: channel `c` measured (solid) and estimated (dashed)
    over the maneuvers one after another (a derived row, not a channel of `fit`, draws only
    the segment boundaries), the boundaries, the label and the grid."""
    art = []
    if c in fit.channels:
        s = _scale(c)
        for k, m in enumerate(names):
            r = fit.rows(m)
            art += ax.plot(xs[k], fit.measured[c][r] * s, "k-", lw=lw,
                           label="measured" if k == 0 else None)
            art += ax.plot(xs[k], fit.estimated[c][r] * s, "r--", lw=lw,
                           label="estimated" if k == 0 else None)
    for e in edges[1:-1]:
        art.append(ax.axvline(e, color="0.5", lw=0.6))
    ax.set_ylabel(_LABELS.get(c, c), fontsize=8)
    ax.grid(alpha=0.3)
    return art

def plot_overview(fit: FitHistories, channels: Sequence[str] | None = None,
                  maneuvers: Sequence[str] | None = None, fig=None):
    """All maneuvers analysed together, one after another, vertical lines between them.

    The paper's Fig. 10: measured (solid) and estimated (dashed) for the fitted channels
    (at most five), plus the Mach number.
    """
    fig = _figure(fig, (9.0, 8.0))
    names = [str(m) for m in (maneuvers if maneuvers is not None else fit.names)]
    chans = list(channels) if channels is not None else list(fit.channels[:5])
    rows = chans + ["mach"]
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    xs, edges = _concatenated(fit, names)
    art = []
    for ax, c in zip(axes, rows, strict=True):
        if c == "mach":
            for k, m in enumerate(names):
                art += ax.plot(xs[k], fit.mach[fit.rows(m)], "k-", lw=0.8)
        art += _draw_channel(ax, fit, names, xs, edges, c, lw=0.7)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_title(f"{len(names)} maneuvers analysed simultaneously (vertical lines: "
                      "segment boundaries)")
    axes[-1].set_xlabel("time, maneuvers concatenated [s]")
    return art


def plot_sideslips(fit: FitHistories, maneuvers: Sequence[str], fig=None):
    """Steady-heading sideslips: pdb, the reconstructed sideslip, bank and heading.

    The paper's Fig. 11: measured (solid) and estimated (dashed), maneuvers one after another.
    """
    fig = _figure(fig, (9.0, 7.0))
    if not maneuvers:
        raise ValueError("maneuvers must name at least one sideslip maneuver, got none")
    names = [str(m) for m in maneuvers]
    chans = [c for c in ("pdb", "beta", "phi", "psi") if c in fit.channels]
    rows = chans + ["beta_deg"]
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    xs, edges = _concatenated(fit, names)
    art = []
    for ax, c in zip(axes, rows, strict=True):
        if c == "beta_deg":
            for k, m in enumerate(names):
                art += ax.plot(xs[k], fit.beta_deg[fit.rows(m)], "b-", lw=0.8,
                               label="reconstructed at the probe" if k == 0 else None)
        art += _draw_channel(ax, fit, names, xs, edges, c, lw=0.8)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(("Steady-heading sideslip maneuvers: " + ", ".join(names))
                      .replace("$", r"\$"))   # a name is not math text
    axes[-1].set_xlabel("time, maneuvers concatenated [s]")
    return art


def _k_points(estimates: EstimatesFile, fit: FitHistories, which: str):
    params = estimates.parameters
    pts = []
    if which in params:
        mach = np.concatenate([fit.mach[fit.rows(m)] for m in fit.names])
        mach = mach[np.isfinite(mach)]
        lo, hi = (float(mach.min()), float(mach.max())) if mach.size else (np.nan, np.nan)
        pts.append(("all maneuvers", 0.5 * (lo + hi), lo, hi, params[which]))
    for name, e in params.items():
        m = e.details.get("mach")
        if name.startswith(which + "_mach") and m is not None:
            lo, hi = e.details.get("mach_range", [m, m])
            pts.append((name, m, lo, hi, e))
    return pts


def plot_k_vs_mach(estimates: EstimatesFile, fit: FitHistories, fig=None):
    """Sensitivities K_alpha and K_beta against Mach with the manufacturer's value (Fig. 12).

    A constant K is drawn over the Mach range of the maneuvers, a K per Mach band at the mean
    Mach of its samples with its range; error bars are 2 standard deviations.
    """
    fig = _figure(fig, (9.0, 4.0))
    axes = fig.subplots(1, 2, squeeze=False)[0]
    man = estimates.details.get("manufacturer") or {}
    art = []
    for ax, which in zip(axes, ("K_alpha", "K_beta"), strict=True):
        pts = _k_points(estimates, fit, which)
        for label, m, lo, hi, e in pts:
            std = e.std or 0.0
            art.append(ax.errorbar([m], [e.value], xerr=[[m - lo], [hi - m]],
                                   yerr=[2 * std], fmt="o", capsize=3, label=label))
        if man.get(which) is not None:
            art.append(ax.axhline(man[which], color="k", ls="--", lw=1,
                                  label=f"manufacturer {man[which]:g}"))
        if not pts:
            ax.text(0.5, 0.5, f"{which} not estimated", transform=ax.transAxes, ha="center")
        ax.set_xlabel("Mach [-]")
        ax.set_ylabel(f"{which} [1/deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return art


def write_figures(out_dir: str | os.PathLike, fit: FitHistories, estimates: EstimatesFile,
                  kinds_of: Mapping[str, str]) -> dict[str, Path]:
    """Draw the figures of a calibration (:data:`FIGURES`) into PNG files in `out_dir`.

    Parameters
    ----------
    out_dir : path-like
        An existing folder.
    fit : FitHistories
        The fit's time histories.
    estimates : EstimatesFile
        Its ``estimates.json`` (the sensitivities against Mach).
    kinds_of : mapping of str to str
        The kind of each maneuver (``dynamic``: a delay comparison each, up to two;
        ``sideslip``: the sideslip figure).

    Returns
    -------
    dict of str to Path
        By file name (``overview.png`` ...), the paths written. No pyplot: the caller's
        backend stays as it is.
    """
    from matplotlib.figure import Figure

    out = Path(out_dir)
    dynamic = [m for m in fit.names if kinds_of.get(m) == "dynamic"][:2] or list(fit.names[:1])
    side = [m for m in fit.names if kinds_of.get(m) == "sideslip"]
    used: set[str] = set()   # maneuver names are data: never a path in a file name
    jobs = [(f"fit_{safe_name(m, used)}", (7.5, 6.0),
             lambda f, m=m: plot_delay_comparison(fit, m, fig=f)) for m in dynamic]
    jobs.append(("overview", (9.0, 8.0), lambda f: plot_overview(fit, fig=f)))
    if side:
        jobs.append(("sideslips", (9.0, 7.0), lambda f: plot_sideslips(fit, side, fig=f)))
    jobs.append(("k_vs_mach", (9.0, 4.0), lambda f: plot_k_vs_mach(estimates, fit, fig=f)))
    written = {}
    for name, size, draw in jobs:
        fig = Figure(figsize=size, layout="constrained")
        draw(fig)
        written[f"{name}.png"] = write_png(out / f"{name}.png", fig)
    return written
