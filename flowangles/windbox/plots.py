"""Figures of the wind-box calibration (matplotlib only here).

* :func:`plot_track`: horizontal track of each box, GPS fixes against the reconstruction, and
  the estimated wind (paper Fig. 13);
* :func:`plot_time_histories`: measured and reconstructed antenna position, the flow angles
  of Eq. 12 and the true airspeed of Eq. 11 against time (paper Fig. 15);
* :func:`plot_innovations`: the filter's innovations with their predicted +/-2 sigma;
* :func:`plot_delay_profile`: the log-likelihood over the delay of ``pda``/``pdb`` and how
  C_A1 (C_B1) moves with it.

Each takes a result object and an ``ax`` (or ``fig``) and returns the artists (or axes);
:func:`write_figures` draws them all into the PNG files of ``flowangles windbox``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flowangles.figure_files import write_png
from flowangles.windbox.results import ManeuverResult, WindboxResult
from flyby.io.result_set import safe_name

__all__ = ["plot_delay_profile", "plot_innovations", "plot_time_histories", "plot_track",
           "write_figures"]


def _axes(ax):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt
    return plt.figure().add_subplot()


_MOST = 4000
"""Points per drawn line at most (a 700 s box at 25 Hz holds 17500; the figure shows no more
and draws in a fraction of the time)."""


def _thin(n: int) -> slice:
    return slice(None, None, max(1, -(-n // _MOST)))


def _figure(fig):
    if fig is not None:
        return fig
    import matplotlib.pyplot as plt
    return plt.figure()


def plot_track(result: WindboxResult, ax=None):
    """North against east [km] of every box: GPS fixes (dots), reconstruction (line), the
    start (black dot) and the combined wind (arrow); paper Fig. 13.

    Returns
    -------
    list
        The artists drawn.
    """
    ax = _axes(ax)
    art = []
    for m in result.maneuvers:
        f, d = _thin(m.t.size), _thin(m.t_data.size)
        art += ax.plot(m.gps[f, 1] / 1e3, m.gps[f, 0] / 1e3, ".", ms=1.5, alpha=0.5,
                       label=f"{m.name} GPS")
        art += ax.plot(m.nav_antenna[d, 1] / 1e3, m.nav_antenna[d, 0] / 1e3, "-", lw=0.8,
                       label=f"{m.name} reconstructed")
        art += ax.plot(m.gps[:1, 1] / 1e3, m.gps[:1, 0] / 1e3, "ko", ms=4)
    p = result.parameters
    wn, we = p["wind_n"].value, p["wind_e"].value
    speed = float(np.hypot(wn, we))
    if speed > 0:
        art.append(ax.annotate("", xy=(0.88 + 0.09 * we / speed, 0.88 + 0.09 * wn / speed),
                               xytext=(0.88, 0.88), xycoords="axes fraction",
                               arrowprops={"arrowstyle": "->", "lw": 2, "color": "tab:red"}))
        to = np.degrees(np.arctan2(we, wn)) % 360.0
        art.append(ax.text(0.88, 0.74, f"wind {speed:.1f} m/s\ntowards {to:.0f} deg",
                           transform=ax.transAxes, ha="center", fontsize=8, color="tab:red"))
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left", markerscale=4)
    ax.set_title("Wind box: GPS track and air-data navigation (Fig. 13)", fontsize=10)
    return art


def plot_time_histories(m: ManeuverResult, fig=None):
    """Measured (dots) and reconstructed (line) antenna position north/east/down [m],
    alpha and beta [deg] (Eq. 12) and true airspeed [m/s] (Eq. 11) of one box; Fig. 15.

    Returns
    -------
    ndarray of Axes
    """
    fig = _figure(fig)
    axes = fig.subplots(6, 1, sharex=True)
    t0 = m.t_data[0]
    f, d = _thin(m.t.size), _thin(m.t_data.size)
    for j, (ax, x) in enumerate(zip(axes[:3], ("north", "east", "down"), strict=True)):
        ax.plot(m.t[f] - t0, m.gps[f, j], "k.", ms=1.5, label="GPS")
        ax.plot(m.t_data[d] - t0, m.nav_antenna[d, j], "r-", lw=0.8, label="reconstructed")
        ax.set_ylabel(f"{x} [m]", fontsize=8)
    axes[0].legend(fontsize=7, loc="best")
    for ax, y, lab in ((axes[3], m.alpha, "alpha [deg]"), (axes[4], m.beta, "beta [deg]")):
        ax.plot(m.t_data[d] - t0, np.degrees(y[d]), "b-", lw=0.8)
        ax.set_ylabel(lab, fontsize=8)
    axes[5].plot(m.t_data[d] - t0, m.vtas[d], "b-", lw=0.8)
    axes[5].set_ylabel("V_TAS [m/s]", fontsize=8)
    axes[5].set_xlabel(f"time from {t0:.1f} s [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{m.name}: measured and reconstructed (Fig. 15)", fontsize=10)
    return axes


def plot_innovations(m: ManeuverResult, fig=None):
    """Innovations of the GPS position (and velocity) [m, m/s] against time, with the
    filter's predicted +/-2 standard deviations; the NIS summary in the title.

    Returns
    -------
    ndarray of Axes
    """
    fig = _figure(fig)
    k = m.innovations.shape[1]
    axes = fig.subplots(k, 1, sharex=True, squeeze=False)[:, 0]
    t = m.t - m.t[0]
    labels = ("north [m]", "east [m]", "down [m]", "v north [m/s]", "v east [m/s]",
              "v down [m/s]")
    f = _thin(t.size)
    for j, ax in enumerate(axes):
        s = 2.0 * m.innovation_std[:, j]
        ax.fill_between(t[f], -s[f], s[f], color="0.85", label="+/-2 sigma")
        ax.plot(t[f], m.innovations[f, j], "k-", lw=0.5, label="innovation")
        ax.set_ylabel(labels[j], fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        # the prior makes the first innovations large: scale to the settled filter
        lim = max(3.0 * float(np.nanmedian(s)), float(np.nanpercentile(
            np.abs(m.innovations[:, j]), 99.5)))
        ax.set_ylim(-lim, lim)
        inside = np.mean(np.abs(m.innovations[:, j]) <= s)
        ax.text(0.99, 0.95, f"{100 * inside:.1f} % inside", transform=ax.transAxes,
                ha="right", va="top", fontsize=7)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[-1].set_xlabel("time from the first fix [s]")
    n = m.nis_statistics
    fig.suptitle(f"{m.name}: innovations; mean NIS {n['mean']:.2f} (expected "
                 f"{n['expected']:.0f}, bounds {n['lower']:.2f}-{n['upper']:.2f})", fontsize=10)
    return axes


def plot_delay_profile(m: ManeuverResult, fig=None):
    """Log-likelihood over the delay of each profiled channel (relative to its maximum),
    the adopted delay, and the sensitivity coefficient C_A1 / C_B1 over the same grid.

    Returns
    -------
    ndarray of Axes
    """
    fig = _figure(fig)
    if not m.profiles:
        raise ValueError(f"maneuver {m.name!r} has no delay profile (delays were not profiled)")
    axes = fig.subplots(len(m.profiles), 1, squeeze=False)[:, 0]
    for ax, p in zip(axes, m.profiles, strict=True):
        c = "C_A1" if p.channel == "pda" else "C_B1"
        ax.plot(p.tau, p.loglik - p.loglik.max(), "ko-", ms=3, label="log-likelihood")
        ax.axvline(p.tau_best, color="tab:red", lw=1,
                   label=f"tau = {p.tau_best:.3f}" + (f" +- {p.tau_std:.3f} s"
                                                     if np.isfinite(p.tau_std) else " s"))
        ax.set_xlabel(f"delay of {p.channel} [s]", fontsize=8)
        ax.set_ylabel("log L - max", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        ax2 = ax.twinx()
        ax2.plot(p.tau, p.coefficient(c), "b--", lw=1)
        ax2.set_ylabel(f"{c} [deg]", color="tab:blue", fontsize=8)
        for a in (ax, ax2):
            a.tick_params(labelsize=7)
    fig.suptitle(f"{m.name}: likelihood of the recording delays", fontsize=10)
    return axes


def write_figures(out_dir: str | os.PathLike, result: WindboxResult, dpi: int = 110
                  ) -> list[Path]:
    """PNG figures of `result` in `out_dir`: ``windbox_track.png`` (paper Fig. 13), and per
    maneuver ``windbox_<m>_timehistories.png`` (Fig. 15), ``windbox_<m>_innovations.png`` and,
    with delay profiles, ``windbox_<m>_delay_profile.png``. No pyplot: the caller's backend
    stays as it is."""
    from matplotlib.figure import Figure

    out = Path(out_dir)
    used: set[str] = set()   # maneuver names are data: never a path in a file name
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    plot_track(result, ax=fig.add_subplot())
    written = [write_png(out / "windbox_track.png", fig, dpi)]
    for m in result.maneuvers:
        name = safe_name(m.name, used)
        fig = Figure(figsize=(8.0, 9.0), layout="constrained")
        plot_time_histories(m, fig=fig)
        written.append(write_png(out / f"windbox_{name}_timehistories.png", fig, dpi))
        fig = Figure(figsize=(8.0, 6.0), layout="constrained")
        plot_innovations(m, fig=fig)
        written.append(write_png(out / f"windbox_{name}_innovations.png", fig, dpi))
        if m.profiles:
            fig = Figure(figsize=(8.0, 3.6 * len(m.profiles)), layout="constrained")
            plot_delay_profile(m, fig=fig)
            written.append(write_png(out / f"windbox_{name}_delay_profile.png", fig, dpi))
    return written
