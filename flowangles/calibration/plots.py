"""Figures of the output error calibration (paper Fig. 8-12). Matplotlib lives only here.

Each ``plot_*`` draws the arrays of ``fit_timehistories.npz``
(:func:`flowangles.calibration.io.timehistory_arrays`: ``<m>/t``, ``<m>/<c>/measured``, ...)
and, for the sensitivities against Mach, the ``estimates.json`` document, onto `fig` (a new
figure when None) or `ax`, and returns the artists it made.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["plot_delay_comparison", "plot_k_vs_mach", "plot_overview", "plot_sideslips"]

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


def _channels(th: Mapping) -> list[str]:
    return [str(c) for c in th["channels"]]


def _zoom(t: np.ndarray, y: np.ndarray, width: float = 3.0) -> tuple[float, float]:
    """A window of `width` seconds around the fastest change of `y` (the delay shows best)."""
    ok = np.isfinite(y)
    if ok.sum() < 3 or t[-1] - t[0] <= width:
        return float(t[0]), float(t[-1])
    d = np.abs(np.gradient(np.where(ok, y, np.nanmean(y)), t))
    k = int(np.argmax(d))
    lo = float(np.clip(t[k] - width / 2, t[0], t[-1] - width))
    return lo, lo + width


def plot_delay_comparison(th: Mapping, maneuver: str, channels: Sequence[str] | None = None,
                          fig=None):
    """Measured against estimated with and without time delays, with a zoomed window.

    The paper's Fig. 8 and 9: for each flow-angle channel (``pda``, ``pdb``, or vane
    ``alpha``, ``beta``) the record (solid), the fit with delays (dashed) and, where the file
    holds one, the fit without delays (dotted); right: 3 s around the fastest change.
    """
    fig = _figure(fig)
    chans = list(channels) if channels is not None else [
        c for c in ("pda", "pdb", "alpha", "beta") if c in _channels(th)]
    if not chans:
        raise ValueError(f"channels: none of pda, pdb, alpha, beta in the file's channels "
                         f"{_channels(th)}")
    if f"{maneuver}/t" not in th:
        raise ValueError(f"maneuver {maneuver!r} is not in the time histories "
                         f"({', '.join(map(str, th['maneuvers']))})")
    t = np.asarray(th[f"{maneuver}/t"]) - float(th[f"{maneuver}/t"][0])
    axes = fig.subplots(len(chans), 2, squeeze=False, gridspec_kw={"width_ratios": [2.2, 1]})
    art = []
    for row, c in zip(axes, chans, strict=True):
        s = _scale(c)
        meas = np.asarray(th[f"{maneuver}/{c}/measured"]) * s
        est = np.asarray(th[f"{maneuver}/{c}/estimated"]) * s
        nod = th.get(f"{maneuver}/{c}/nodelay")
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


def _concatenated(th: Mapping, names: Sequence[str]):
    """Sample axis running through the maneuvers one after another, and their boundaries."""
    xs, edges, x0 = [], [0.0], 0.0
    for m in names:
        t = np.asarray(th[f"{m}/t"], dtype=float)
        xs.append(x0 + t - t[0])
        x0 = float(xs[-1][-1]) + float(np.median(np.diff(t)))
        edges.append(x0)
    return xs, edges


def plot_overview(th: Mapping, channels: Sequence[str] | None = None,
                  maneuvers: Sequence[str] | None = None, fig=None):
    """All maneuvers analysed together, one after another, vertical lines between them.

    The paper's Fig. 10: measured (solid) and estimated (dashed) for the fitted channels
    (at most five), plus the Mach number.
    """
    fig = _figure(fig, (9.0, 8.0))
    names = [str(m) for m in (maneuvers if maneuvers is not None else th["maneuvers"])]
    chans = list(channels) if channels is not None else _channels(th)[:5]
    rows = chans + (["mach"] if all(f"{m}/mach" in th for m in names) else [])
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    xs, edges = _concatenated(th, names)
    art = []
    for ax, c in zip(axes, rows, strict=True):
        for k, m in enumerate(names):
            if c == "mach":
                art += ax.plot(xs[k], th[f"{m}/mach"], "k-", lw=0.8)
                continue
            s = _scale(c)
            art += ax.plot(xs[k], np.asarray(th[f"{m}/{c}/measured"]) * s, "k-", lw=0.7,
                           label="measured" if k == 0 else None)
            art += ax.plot(xs[k], np.asarray(th[f"{m}/{c}/estimated"]) * s, "r--", lw=0.7,
                           label="estimated" if k == 0 else None)
        for e in edges[1:-1]:
            art.append(ax.axvline(e, color="0.5", lw=0.6))
        ax.set_ylabel(_LABELS.get(c, c), fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_title(f"{len(names)} maneuvers analysed simultaneously (vertical lines: "
                      "segment boundaries)")
    axes[-1].set_xlabel("time, maneuvers concatenated [s]")
    return art


def plot_sideslips(th: Mapping, maneuvers: Sequence[str], fig=None):
    """Steady-heading sideslips: pdb, the reconstructed sideslip, bank and heading.

    The paper's Fig. 11: measured (solid) and estimated (dashed), maneuvers one after another.
    """
    fig = _figure(fig, (9.0, 7.0))
    if not maneuvers:
        raise ValueError("maneuvers must name at least one sideslip maneuver, got none")
    names = [str(m) for m in maneuvers]
    chans = [c for c in ("pdb", "beta", "phi", "psi") if c in _channels(th)]
    rows = chans + ["beta_deg"]
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    xs, edges = _concatenated(th, names)
    art = []
    for ax, c in zip(axes, rows, strict=True):
        for k, m in enumerate(names):
            if c == "beta_deg":
                art += ax.plot(xs[k], th[f"{m}/beta_deg"], "b-", lw=0.8,
                               label="reconstructed at the probe" if k == 0 else None)
                continue
            s = _scale(c)
            art += ax.plot(xs[k], np.asarray(th[f"{m}/{c}/measured"]) * s, "k-", lw=0.8,
                           label="measured" if k == 0 else None)
            art += ax.plot(xs[k], np.asarray(th[f"{m}/{c}/estimated"]) * s, "r--", lw=0.8,
                           label="estimated" if k == 0 else None)
        for e in edges[1:-1]:
            art.append(ax.axvline(e, color="0.5", lw=0.6))
        ax.set_ylabel(_LABELS.get(c, c), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(("Steady-heading sideslip maneuvers: " + ", ".join(names))
                      .replace("$", r"\$"))   # a name is not math text
    axes[-1].set_xlabel("time, maneuvers concatenated [s]")
    return art


def _k_points(doc: Mapping, th: Mapping, which: str):
    params = doc.get("parameters", {})
    pts = []
    if which in params:
        mach = np.concatenate([np.asarray(th[f"{m}/mach"]) for m in th["maneuvers"]])
        mach = mach[np.isfinite(mach)]
        lo, hi = (float(mach.min()), float(mach.max())) if mach.size else (np.nan, np.nan)
        pts.append(("all maneuvers", 0.5 * (lo + hi), lo, hi, params[which]))
    for name, e in params.items():
        if name.startswith(which + "_mach") and "mach" in e:
            lo, hi = e.get("mach_range", [e["mach"], e["mach"]])
            pts.append((name, e["mach"], lo, hi, e))
    return pts


def plot_k_vs_mach(doc: Mapping, th: Mapping, fig=None):
    """Sensitivities K_alpha and K_beta against Mach with the manufacturer's value (Fig. 12).

    A constant K is drawn over the Mach range of the maneuvers, a K per Mach band at the mean
    Mach of its samples with its range; error bars are 2 standard deviations.
    """
    fig = _figure(fig, (9.0, 4.0))
    axes = fig.subplots(1, 2, squeeze=False)[0]
    man = doc.get("manufacturer", {})
    art = []
    for ax, which in zip(axes, ("K_alpha", "K_beta"), strict=True):
        pts = _k_points(doc, th, which)
        for label, m, lo, hi, e in pts:
            std = e.get("std") or 0.0
            art.append(ax.errorbar([m], [e["value"]], xerr=[[m - lo], [hi - m]],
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
