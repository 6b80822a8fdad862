"""Figures of the airspeed-and-wind calibration (matplotlib only here).

:func:`plot_airspeed_fit`: the corrected pitot airspeed against ``|v_gps - wind|`` over time,
and the airspeed residual against the direction flown (the heading coverage the scale rests
on). Takes a :class:`~flowangles.windbox.pitot_wind.PitotWindFit` and a figure; returns the axes.
:func:`write_figures` draws each fit of a result into the PNG files of ``flowangles windbox
--airspeed-only``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flowangles.figure_files import write_png
from flowangles.windbox.pitot_wind import PitotWindFit, PitotWindResult
from flyby.io.result_set import safe_name

__all__ = ["plot_airspeed_fit", "write_figures"]


def plot_airspeed_fit(fit: PitotWindFit, fig=None):
    """Two panels: airspeeds against time, the residual against the air-relative heading."""
    if fig is None:
        import matplotlib.pyplot as plt
        fig = plt.figure(figsize=(8.0, 6.0))
    a1, a2 = fig.subplots(2, 1)
    t = fit.t - fit.t[0]
    a1.plot(t, fit.airspeed, ".", ms=2, label="pitot, corrected")
    a1.plot(t, fit.airspeed - fit.residual_airspeed, "-", lw=0.8,
            label="|v_gps - wind| (model)")
    a1.set_xlabel("time from the first fix [s]")
    a1.set_ylabel("true airspeed [m/s]")
    k = fit.parameters["K_V"]
    a1.set_title(f"{', '.join(fit.maneuvers)}: K_V {k.value:.4f} +- {k.std:.1g}, "
                 f"{fit.status}")
    a1.legend(loc="best", fontsize="small")
    hdg = np.degrees(np.mod(fit.azimuth, 2 * np.pi))
    sc = a2.scatter(hdg, fit.residual_airspeed, c=t, s=3, cmap="viridis")
    a2.axhline(0.0, color="k", lw=0.6)
    a2.set_xlim(0.0, 360.0)
    a2.set_xlabel("direction of the air-relative velocity [deg]")
    a2.set_ylabel("airspeed residual [m/s]")
    a2.set_title(f"heading coverage {fit.observability['heading_coverage_deg']:.0f} deg")
    fig.colorbar(sc, ax=a2, label="time [s]")
    return a1, a2


def write_figures(out_dir: str | os.PathLike, result: PitotWindResult, dpi: int = 110
                  ) -> list[Path]:
    """``windbox_airspeed_<m>.png`` per maneuver (fitted alone) and, with several,
    ``windbox_airspeed_combined.png`` (:func:`plot_airspeed_fit`), in `out_dir`."""
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    used: set[str] = set()
    fits = [(m.maneuvers[0], m) for m in result.maneuvers]
    if len(fits) > 1:
        fits.append(("combined", result.combined))
    written = []
    for name, f in fits:
        fig = Figure(figsize=(8.0, 6.5), layout="constrained")
        plot_airspeed_fit(f, fig=fig)
        written.append(write_png(
            Path(out_dir) / f"windbox_airspeed_{safe_name(name, used)}.png", fig, dpi))
    return written
