"""The report's section on the airspeed-only wind-box calibration (a pitot-static aircraft).

``windbox.json`` in mode ``airspeed_only`` (:mod:`flowangles.windbox.pitot_wind_io`): the airspeed's
scale and offset (Eq. 11 on ``pdyn``: ``C_p0``, ``C_p1``; or ``K_V``, ``V_0`` on ``vtas``) and
the wind from GPS velocity, with whether the turning was enough to trust the scale. Here:
what was estimated, with its std, the sideslip assumption, the observability of each term and
the verdict, and the track of the maneuvers.
"""

from __future__ import annotations

import flowangles.report.plots as rp
from flowangles.report.document import Section, Table
from flowangles.report.sections import (
    PARAM_COLUMNS,
    Context,
    _fig,
    _g,
    _one,
    fmt_pm,
    param_rows,
)
from flowangles.windbox.results_file import WindboxFile

__all__ = ["airspeed_and_wind", "airspeed_flags", "airspeed_rows"]

TITLE = "Airspeed and wind (pitot-static system, GPS)"


def _verdict(wb: WindboxFile) -> str:
    if wb.scale_committed:
        return "the scale is determined: use it"
    return f"{wb.status}: the scale is NOT to be used (fly more turning: a full circle)"


def airspeed_rows(wb: WindboxFile) -> list[tuple[str, ...]]:
    """The summary page's rows: the airspeed calibration and the wind, with the verdict."""
    rows = []
    for n in ("C_p0", "C_p1", "K_V", "V_0", "wind_n", "wind_e"):
        e = wb.parameters.get(n)
        if e is not None:
            check = (_verdict(wb) if n in ("C_p1", "K_V") else "-")
            rows.append((n, fmt_pm(e.value, e.std), e.unit, "windbox (airspeed only)", check))
    return rows


def airspeed_flags(wb: WindboxFile) -> list[tuple[str, str]]:
    """Flags of the airspeed-only result: its status when not ok, terms not determined."""
    out = []
    if wb.status != "ok" or not wb.scale_committed:
        out.append(("windbox", f"airspeed only: {_verdict(wb)} ({wb.message})"))
    terms = wb.observability.get("terms") or {}
    out += [("windbox", f"airspeed only: {n} not determined by the maneuvers")
            for n, t in terms.items() if isinstance(t, dict) and t.get("determined") is False]
    return out


def airspeed_and_wind(ctx: Context, wb: WindboxFile) -> Section:
    """The section: estimates, assumption, observability, verdict, track."""
    ob = wb.observability
    side = wb.details.get("sideslip") or {}
    form = (wb.details.get("airspeed") or {}).get("equation")
    text = [f"Airspeed calibration from GPS velocity and the recorded airspeed on "
            f"{len(wb.boxes) or 1} maneuver(s): {_verdict(wb)}.",
            f"Heading coverage {_g(ob.get('heading_coverage_deg'), '.0f')} deg (needed: "
            f"{_g(ob.get('min_heading_coverage_deg'), '.0f')} deg), heading change "
            f"{_g(ob.get('heading_change_deg'), '.0f')} deg, largest correlation of scale and "
            f"wind {_g(ob.get('max_corr_scale_wind'), '.2f')}."]
    if form:
        text.append(f"Model: {form}.")
    if isinstance(side, dict) and side.get("assumption"):
        text.append(f"Sideslip: {side['assumption']}.")
    if wb.message:
        text.append(f"Fit: {wb.message}.")
    text += list(wb.notes)
    tables = [Table("Airspeed calibration and wind", PARAM_COLUMNS, param_rows(wb.parameters),
                    key="as_parameters")]
    terms = ob.get("terms") or {}
    if terms:
        tables.append(Table("Observability of each term", ("term", "std", "determined"),
                            tuple((n, _g(t.get("std"), ".3g"),
                                   {True: "yes", False: "no"}.get(t.get("determined"), "-"))
                                  for n, t in terms.items() if isinstance(t, dict)),
                            "A term is determined when the maneuvers' turning separates it "
                            "from the wind.", "as_observability"))
    if wb.boxes:
        tables.append(Table("Per maneuver", ("maneuver", "status", "heading change [deg]",
                                             "success"),
                            tuple((m.name, str(m.details.get("status", "-")),
                                   _g(m.heading_change_deg, ".0f"), str(m.success))
                                  for m in wb.boxes), key="as_maneuvers"))
    figs = []
    names = [m.name for m in ctx.inp.campaign.maneuvers_of("windbox")]
    fds = {n: ctx.flight(n) for n in names if ctx.flight(n) is not None}
    tracks = [(n, fd["gps_n"], fd["gps_e"]) for n, fd in fds.items() if fd.has("gps_n", "gps_e")]
    if tracks:
        p = wb.parameters
        wind = (p["wind_n"].value, p["wind_e"].value) if "wind_n" in p and "wind_e" in p \
            else None
        figs.append(_fig("as_track", "Horizontal track of the maneuvers; the arrow points "
                         "where the estimated wind carries the air.",
                         _one(rp.plot_windbox_track, tracks, wind), (7.0, 5.0)))
    return Section("windbox", TITLE, "complete", tuple(text), tuple(tables), tuple(figs))
