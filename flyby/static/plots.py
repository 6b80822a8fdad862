"""Figures of the tower flyby evaluation (paper Fig. 4-6). Matplotlib lives only here.

Each ``plot_*(result, ax=None)`` draws on `ax` (a new figure when None) and returns the
artists it made; :func:`write_figures` writes the figures of ``flyby static`` (PNG and SVG,
atomically).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["plot_heights_by_source", "plot_static_pressures", "plot_position_error",
           "draw_static_pressures", "draw_position_error", "PositionErrorCurve",
           "write_figures", "FIGURES"]

KT = 1852.0 / 3600.0

#: The figures of ``flyby static``, each written as ``<name>.png`` and ``<name>.svg``.
FIGURES = ("heights_by_source", "static_pressures", "position_error_noseboom",
           "position_error_basic")


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    return ax


def plot_heights_by_source(cal, ax=None):
    """Height of the reference point above the runway per pass, by source (Fig. 4), of a
    :class:`~flyby.static.static_calibration.StaticCalibration` or of position_error.json read
    back (:class:`~flyby.static.position_error_file.PositionErrorFile`): both hold the passes'
    :class:`~flyby.static.flyby_passes.PassPoint`."""
    ax = _axes(ax)
    pts = cal.points
    idx = np.arange(1, len(pts) + 1)
    artists = []
    cameras = sorted({c for p in pts for c in p.heights_by_camera})
    markers = "os^vD"
    for j, cam in enumerate(cameras):
        h = [np.nan if p.heights_by_camera.get(cam) is None else
             float(p.heights_by_camera[cam]) for p in pts]
        artists += ax.plot(idx, h, markers[j % 5], mfc="none", label=f"camera {cam}")
    fused = np.array([p.height_m for p in pts])
    err = np.array([p.height_std_m for p in pts])
    artists.append(ax.errorbar(idx, fused, yerr=1.96 * np.nan_to_num(err), fmt="k.", capsize=3,
                               label="fused (95 %)"))
    radio = np.array([p.height_radio_m for p in pts])
    if np.any(np.isfinite(radio)):
        artists += ax.plot(idx, radio, "x", color="tab:red", label="radio altimeter")
    ax.set_xlabel("flyby pass")
    ax.set_ylabel("height above runway [m]")
    ax.set_xticks(idx)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Height of the reference point by source")
    return artists


def draw_static_pressures(points, ax=None):
    """Static pressure per pass against speed (Fig. 5): the reference (photos, radio) and
    both sources, of `points` (each with ``vcas``, ``p_ref``, ``p_ref_radio``, ``pst``,
    ``pst_nb``: the passes of a fit or of ``position_error.json``)."""
    ax = _axes(ax)
    v = np.array([p.vcas for p in points]) / KT
    order = np.argsort(v)
    art = []
    for attr, style, label in (("p_ref", "ko", "reference (photographs, Eq. 1)"),
                               ("p_ref_radio", "rx", "reference (radio altimeter)"),
                               ("pst", "bs", "basic system pst"),
                               ("pst_nb", "g^", "noseboom pst_nb")):
        y = np.array([getattr(p, attr) for p in points]) / 100.0
        if np.any(np.isfinite(y)):
            art += ax.plot(v[order], y[order], style, mfc="none", label=label)
    ax.set_xlabel("calibrated airspeed [kt]")
    ax.set_ylabel("static pressure [hPa]")
    ax.grid(alpha=0.3)
    if art:
        ax.legend(fontsize=8)
    ax.set_title("Static pressures during the tower flybys")
    return art


def plot_static_pressures(cal, ax=None):
    """Static pressure per pass: reference (photos, radio) and both sources (Fig. 5)."""
    return draw_static_pressures([p for p in cal.points if p.status == "ok"], ax)


@dataclass(frozen=True)
class PositionErrorCurve:
    """A fitted position error over speed, as drawn: the polynomial's `coefficients` (in
    m/s), its value `y` and the (low, high) confidence and prediction bands [Pa] at the
    speeds `v` [m/s], at the confidence `level`."""

    coefficients: tuple
    level: float
    v: np.ndarray
    y: np.ndarray
    confidence: tuple
    prediction: tuple


def draw_position_error(curve: PositionErrorCurve, source: str, passes, outliers, ax=None):
    """Position error dp against calibrated airspeed (Fig. 6): the fit `curve` with its
    bands, the used `passes` and the `outliers` (each ``(v [m/s], dp [Pa])`` arrays)."""
    ax = _axes(ax)
    vv = curve.v / KT
    pct = f"{100 * curve.level:.0f} %"
    art = [ax.fill_between(vv, *curve.prediction, color="tab:blue", alpha=0.12,
                           label=f"prediction band {pct}"),
           ax.fill_between(vv, *curve.confidence, color="tab:blue", alpha=0.3,
                           label=f"confidence band {pct}")]
    art += ax.plot(vv, curve.y, "b-", label="fit " + " ".join(
        f"{c:+.3g}·V^{k}" if k else f"{c:.3g}" for k, c in enumerate(curve.coefficients)))
    art += ax.plot(passes[0] / KT, passes[1], "ko", label="flyby passes")
    if np.size(outliers[0]):
        art += ax.plot(outliers[0] / KT, outliers[1], "rx", ms=9, label="outliers")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("calibrated airspeed [kt]  (fit in m/s)")
    ax.set_ylabel("dp = p_measured - p_ref [Pa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Position error of the {source} static source")
    return art


def plot_position_error(cal, source: str = "noseboom", ax=None):
    """Position error dp against calibrated airspeed with its fit and bands (Fig. 6)."""
    fit = cal.speed_fits[source]
    vv = np.linspace(fit.x.min(), fit.x.max(), 100)
    curve = PositionErrorCurve(tuple(fit.coefficients), cal.level, vv, fit.predict(vv),
                               fit.confidence_band(vv, cal.level),
                               fit.prediction_band(vv, cal.level))
    return draw_position_error(curve, source, (fit.x[fit.used], fit.y[fit.used]),
                               (fit.x[~fit.used], fit.y[~fit.used]), ax)


def write_figures(out_dir: str | os.PathLike, cal) -> dict[str, Path]:
    """Write the :data:`FIGURES` of the static calibration `cal` into `out_dir`.

    Parameters
    ----------
    out_dir : path-like   folder (made when missing).
    cal : flyby.static.static_calibration.StaticCalibration

    Returns
    -------
    dict   ``"<name>.png"`` and ``"<name>.svg"`` -> the file written (7 x 4.2 in, 120 dpi;
    each written whole or not at all, :func:`flyby.io.atomic.atomic_write_bytes`).
    """
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    from flyby.io.atomic import atomic_write_bytes

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    draw = {"heights_by_source": lambda ax: plot_heights_by_source(cal, ax),
            "static_pressures": lambda ax: plot_static_pressures(cal, ax),
            "position_error_noseboom": lambda ax: plot_position_error(cal, "noseboom", ax),
            "position_error_basic": lambda ax: plot_position_error(cal, "basic", ax)}
    written = {}
    for name in FIGURES:
        fig = Figure(figsize=(7, 4.2), layout="constrained")
        draw[name](fig.subplots())
        for ext in ("png", "svg"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=120)
            written[f"{name}.{ext}"] = atomic_write_bytes(out / f"{name}.{ext}", buf.getvalue())
    return written
