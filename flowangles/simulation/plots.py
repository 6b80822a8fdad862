"""Time histories of flight-test maneuvers as a flight-test engineer checks them first.

Each figure is a column of panels against the time from the maneuver's first sample [s]:
the pilot input on top, then the responses it should excite. The data (a
:class:`~flyby.io.flightdata.FlightData` or a mapping of channel arrays, contract names, SI
units, radians) are shown in degrees, deg/s and g where an engineer reads them. The flow
angles are the *indicated* ones of the five-hole probe, ``pd / (K pdyn)`` with the
manufacturer's K (paper Eq. 3, biases and delays not removed): what the calibration corrects.

Matplotlib lives only here. Every ``plot_*`` draws on the figure (or subfigure) or axes it is
given (a new one when None) and returns the artists it made, panel by panel (``artist.axes``
is its panel).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flowangles.model.probe import angles_from_pressures
from flyby.physics.atmosphere import G0

__all__ = ["plot_panels", "plot_elevator_multistep", "plot_rudder_doublet",
           "plot_difference_pressures", "plot_steady_sideslip", "plot_ground_track"]

Panel = tuple[str, Sequence[tuple[str, NDArray]]]
"""A panel: y-axis label and its curves as (legend, values) pairs."""

_XLABEL = "time from maneuver start [s]"


def _new_figure(n_panels: int):
    import matplotlib.pyplot as plt

    return plt.figure(figsize=(7.5, 1.45 * n_panels + 0.7), layout="constrained")


def _channels(data: Any, names: Sequence[str], what: str) -> dict[str, NDArray]:
    """The channels `names` of `data` as float arrays; ValueError naming the missing ones."""
    if hasattr(data, "require"):            # FlightData: its own message names the file
        data.require(list(names), what)
    else:
        missing = [n for n in names if n not in data]
        if missing:
            raise ValueError(f"{what} needs the channels {', '.join(missing)}; got "
                             f"{', '.join(data) or 'none'}")
    return {n: np.asarray(data[n], dtype=float) for n in names}


def _optional(data: Any, name: str, keep: NDArray) -> NDArray | None:
    """Channel `name` of `data` in the window `keep`, or None if `data` has no such column."""
    if name not in data:
        return None
    return np.asarray(data[name], dtype=float)[keep]


def _window(t: NDArray, window: tuple[float, float] | None) -> tuple[NDArray, NDArray]:
    """Local time ``t - t[0]`` [s] and the mask of the samples inside `window` [s]."""
    local = t - t[0]
    if window is None:
        return local, np.ones(t.size, dtype=bool)
    try:
        t0, t1 = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be (t_start, t_end) in seconds from the maneuver start, "
                         f"got {window!r}") from None
    keep = (local >= t0) & (local <= t1)
    if not t0 < t1 or keep.sum() < 2:
        raise ValueError(f"window {window!r} must have t_start < t_end and hold at least two "
                         f"samples of the maneuver (0 to {local[-1]:.1f} s)")
    return local, keep


def _indicated_deg(pd: NDArray, pdyn: NDArray, k_per_deg: float) -> NDArray:
    """Indicated flow angle [deg] of difference pressure `pd` [Pa] (Eq. 3, bias not removed)."""
    angle, _ = angles_from_pressures(pd, pd, pdyn, k_per_deg, k_per_deg)
    return np.degrees(angle)


def plot_panels(t: NDArray, panels: Sequence[Panel], fig=None, *, title: str | None = None,
                xlabel: str = _XLABEL) -> list:
    """Stacked time histories: one panel per entry of `panels`, sharing the time axis `t`.

    Parameters
    ----------
    t : ndarray
        Time [s], shape (n,).
    panels : sequence of (str, sequence of (str, ndarray))
        Per panel its y label and curves (legend, values of shape (n,)); a legend is drawn
        when a panel has more than one curve.
    fig : matplotlib Figure or SubFigure, optional
        Where to draw (a new figure when None).
    title, xlabel : str
        Figure title and time-axis label.

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    if not panels:
        raise ValueError("panels must hold at least one (label, curves) pair")
    t = np.asarray(t, dtype=float)
    for label, curves in panels:
        for name, y in curves:
            if np.shape(y) != t.shape:
                raise ValueError(f"panel {label!r}: curve {name!r} has shape {np.shape(y)}, "
                                 f"the time {t.shape}")
    fig = _new_figure(len(panels)) if fig is None else fig
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    lines = []
    for ax, (label, curves) in zip(axes, panels, strict=True):
        for name, y in curves:
            lines += ax.plot(t, y, lw=1.0, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if len(curves) > 1:
            ax.legend(loc="upper right", fontsize="small", ncols=len(curves))
    axes[-1].set_xlabel(xlabel)
    axes[-1].set_xlim(t[0], t[-1])
    if title:
        fig.suptitle(title)
    return lines


def _surfaces(data: Any, keep: NDArray, names: Sequence[str], label: str) -> list[Panel]:
    """The panel of the control surfaces `names` [deg] that `data` records (none: no panel)."""
    curves = [(n, np.degrees(y)) for n in names
              if (y := _optional(data, n, keep)) is not None]
    return [(label, curves)] if curves else []


def plot_elevator_multistep(data: Any, k_alpha_per_deg: float,
                            window: tuple[float, float] | None = None, fig=None, *,
                            title: str | None = "Elevator 3-2-1-1") -> list:
    """The longitudinal response to an elevator multistep: elevator (if recorded), indicated
    angle of attack, pitch rate, pitch attitude and load factor ``n_z = -a_z / g``.

    `window` (t_start, t_end) [s] from the maneuver's first sample selects the part shown;
    `k_alpha_per_deg` [1/deg] is the sensitivity for the indicated alpha (the manufacturer's).
    Returns the lines drawn (see :func:`plot_panels`).
    """
    c = _channels(data, ("t", "pda", "pdyn", "q", "theta", "az"), "plot_elevator_multistep")
    local, keep = _window(c["t"], window)
    alpha = _indicated_deg(c["pda"][keep], c["pdyn"][keep], k_alpha_per_deg)
    panels = _surfaces(data, keep, ("de",), "elevator [deg]") + [
        ("indicated alpha [deg]", [("pda / (K pdyn)", alpha)]),
        ("q [deg/s]", [("q", np.degrees(c["q"][keep]))]),
        ("theta [deg]", [("theta", np.degrees(c["theta"][keep]))]),
        ("n_z [g]", [("-a_z / g", -c["az"][keep] / G0)]),
    ]
    return plot_panels(local[keep], panels, fig, title=title)


def plot_rudder_doublet(data: Any, k_beta_per_deg: float,
                        window: tuple[float, float] | None = None, fig=None, *,
                        title: str | None = "Rudder doublet") -> list:
    """The lateral-directional response to a rudder doublet: rudder and aileron (if
    recorded), indicated sideslip, yaw and roll rates, bank angle and lateral specific force.

    Arguments as for :func:`plot_elevator_multistep`, with `k_beta_per_deg` [1/deg].
    """
    c = _channels(data, ("t", "pdb", "pdyn", "p", "r", "phi", "ay"), "plot_rudder_doublet")
    local, keep = _window(c["t"], window)
    beta = _indicated_deg(c["pdb"][keep], c["pdyn"][keep], k_beta_per_deg)
    panels = _surfaces(data, keep, ("dr", "da"), "rudder, aileron [deg]") + [
        ("indicated beta [deg]", [("pdb / (K pdyn)", beta)]),
        ("rates [deg/s]", [("r", np.degrees(c["r"][keep])), ("p", np.degrees(c["p"][keep]))]),
        ("phi [deg]", [("phi", np.degrees(c["phi"][keep]))]),
        ("a_y [m/s^2]", [("a_y", c["ay"][keep])]),
    ]
    return plot_panels(local[keep], panels, fig, title=title)


def plot_difference_pressures(data: Any, window: tuple[float, float] | None = None, fig=None,
                              *, title: str | None = "Five-hole probe pressures") -> list:
    """The raw probe pressures: the difference pressures ``pda``, ``pdb`` [Pa], the dynamic
    pressure ``pdyn`` [Pa], and the ratios ``pda / pdyn``, ``pdb / pdyn`` [-] (``K`` times
    the flow angle in degrees, Eq. 3, plus bias over pdyn).

    Arguments as for :func:`plot_elevator_multistep`.
    """
    c = _channels(data, ("t", "pda", "pdb", "pdyn"), "plot_difference_pressures")
    local, keep = _window(c["t"], window)
    pda, pdb, pdyn = c["pda"][keep], c["pdb"][keep], c["pdyn"][keep]
    panels = [("difference [Pa]", [("pda", pda), ("pdb", pdb)]),
              ("pdyn [Pa]", [("pdyn", pdyn)]),
              ("ratio [-]", [("pda / pdyn", pda / pdyn), ("pdb / pdyn", pdb / pdyn)])]
    return plot_panels(local[keep], panels, fig, title=title)


def plot_steady_sideslip(data: Any, k_beta_per_deg: float,
                         window: tuple[float, float] | None = None, fig=None, *,
                         title: str | None = "Steady-heading sideslip") -> list:
    """A steady-heading sideslip: indicated sideslip, rudder and aileron (if recorded), bank
    angle, heading change from the first sample and lateral specific force.

    Arguments as for :func:`plot_rudder_doublet`.
    """
    c = _channels(data, ("t", "pdb", "pdyn", "phi", "psi", "ay"), "plot_steady_sideslip")
    local, keep = _window(c["t"], window)
    beta = _indicated_deg(c["pdb"][keep], c["pdyn"][keep], k_beta_per_deg)
    psi = np.unwrap(c["psi"])
    panels = [("indicated beta [deg]", [("pdb / (K pdyn)", beta)])]
    panels += _surfaces(data, keep, ("dr", "da"), "rudder, aileron [deg]")
    panels += [("phi [deg]", [("phi", np.degrees(c["phi"][keep]))]),
               ("heading change [deg]", [("psi - psi_0", np.degrees(psi[keep] - psi[0]))]),
               ("a_y [m/s^2]", [("a_y", c["ay"][keep])])]
    return plot_panels(local[keep], panels, fig, title=title)


def plot_ground_track(data: Any, ax=None, *, label: str | None = None,
                      title: str | None = "Ground track from GPS") -> list:
    """The ground track of the GPS antenna, east against north [km], one point per GPS fix
    (a recording that holds each fix until the next marks the fixes by ``gps_time``), with
    the start (circle) and the end (square) marked.

    Returns the track line and the two markers.
    """
    c = _channels(data, ("t", "gps_n", "gps_e"), "plot_ground_track")
    if "gps_time" in data:
        fix_t = np.asarray(data["gps_time"], dtype=float)
        fixes = np.flatnonzero(np.r_[True, np.diff(fix_t) != 0])
    else:
        fixes = np.arange(c["t"].size)
    north, east = c["gps_n"][fixes] / 1000.0, c["gps_e"][fixes] / 1000.0
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 6), layout="constrained")
    line, = ax.plot(east, north, lw=1.2, label=label)
    start, = ax.plot(east[:1], north[:1], "o", color=line.get_color(), label="start")
    end, = ax.plot(east[-1:], north[-1:], "s", color=line.get_color(), label="end")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    return [line, start, end]

