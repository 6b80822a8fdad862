"""Report sections of the flow-angle calibration: output error method (``estimates.json``),
wind box (``windbox.json``) and diagnosis (``diagnosis.json``), with their figures.

Nothing is estimated here: the figures draw the result files and the campaign's flight data
(and the optional time-history files of :data:`flowangles.report.TIMEHISTORY_KEYS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

import flowangles.report.plots as rp
from flowangles.calibration.estimates_file import EstimatesFile, ParameterEstimate
from flowangles.report.airspeed import TITLE, airspeed_and_wind
from flowangles.report.document import Section, Table
from flowangles.report.sections import (
    CAL_KINDS,
    PARAM_COLUMNS,
    Context,
    _fig,
    _g,
    _one,
    fmt_pm,
    param_rows,
)
from flowangles.windbox.results_file import WindboxFile

__all__ = ["VANE_ANGLES", "diagnosis", "flow_angles", "k_points", "ratio_estimate",
           "sensitivity_names", "vane_bias", "vane_scale", "wind_box"]

UNITS = {"pda": "Pa", "pdb": "Pa", "pdyn": "Pa", "vtas": "m/s", "phi": "rad", "theta": "rad",
         "psi": "rad", "h": "m", "mach": "-", "alpha": "rad", "beta": "rad", "gps_vn": "m/s",
         "gps_ve": "m/s", "gps_vd": "m/s", "gps_n": "m", "gps_e": "m", "gps_d": "m"}


VANE_ANGLES = {"alpha": "angle-of-attack vane", "beta": "sideslip vane"}
"""The sensor behind each vane parameter (``f_<angle>``, ``bias_<angle>``)."""

WINDBOX_OF = {"K_alpha": "C_A1", "K_beta": "C_B1"}
"""The wind-box coefficient whose inverse is comparable to a sensitivity K (Eq. 12)."""


def sensitivity_names(ctx: Context) -> tuple[str, str]:
    """The two sensitivities of the campaign's flow-angle sensors: ``("K_alpha", "K_beta")``
    of the five-hole probe, or the vanes' scale factors ``("f_alpha", "f_beta")``."""
    return ("f_alpha", "f_beta") if ctx.vanes else ("K_alpha", "K_beta")


def vane_scale(e: ParameterEstimate) -> str:
    """``"1.0016 ± 0.0010 (+0.16 ± 0.10 % from unity)"`` of a scale factor estimate."""
    s = e.std
    pct = 100 * (e.value - 1)
    sign = "+" if pct >= 0 else ""
    return (f"{fmt_pm(e.value, s)} ({sign}{fmt_pm(pct, None if s is None else 100 * s)} % "
            "from unity)")


def vane_bias(e: ParameterEstimate) -> str:
    """``"0.0036 ± 0.0010 deg"`` of a flow-angle bias estimate [rad]."""
    s = e.std
    return fmt_pm(math.degrees(e.value), None if s is None else math.degrees(s), "deg")


def ratio_estimate(c: ParameterEstimate) -> tuple[float, float]:
    """``1/C`` and its standard deviation ``std(C)/C^2`` (first order) of an estimate."""
    return 1.0 / c.value, (math.nan if c.std is None else c.std / c.value**2)


def _mach_of(ctx: Context, names) -> tuple[float, float, float] | None:
    ss = [ctx.summaries[n] for n in names if n in ctx.summaries
          and math.isfinite(ctx.summaries[n].mach[1])]
    if not ss:
        return None
    return (min(s.mach[0] for s in ss), float(np.mean([s.mach[1] for s in ss])),
            max(s.mach[2] for s in ss))


def k_points(ctx: Context, which: str) -> list[rp.KPoint]:
    """Points of the K-against-Mach figure: the output error estimate over its maneuvers,
    estimates by Mach (extension parameters ``K_alpha_<suffix>`` with a ``mach`` or
    ``mach_range``), per-maneuver K, and the wind box's 1/C_A1 (1/C_B1)."""
    pts: list[rp.KPoint] = []
    est, wb = ctx.res("estimates"), ctx.res("windbox")

    def add(label, value, std, mr, mach=None, mach_range=None):
        m = mach
        lo, hi = (mach_range or [None, None])[:2]
        if m is None and lo is not None:
            m = 0.5 * (lo + hi)
        if m is None and mr is not None:
            lo, m, hi = mr
        if m is None:
            return
        pts.append(rp.KPoint(label, float(m), float(lo if lo is not None else m),
                             float(hi if hi is not None else m), float(value), std))

    params = {} if est is None else est.parameters
    if which in params:
        add("output error, all maneuvers", params[which].value, params[which].std,
            _mach_of(ctx, ctx.calibration_maneuvers()))
    for n, e in params.items():
        if n.startswith(which + "_") and ("mach" in e.details or "mach_range" in e.details):
            add("output error by Mach", e.value, e.std, None, e.details.get("mach"),
                e.details.get("mach_range"))
    for m in ([] if est is None else est.maneuvers):
        e = m.parameters.get(which)
        if e is not None:
            add("output error per maneuver", e.value, e.std, _mach_of(ctx, [m.name]))
    c = None if wb is None else wb.parameters.get(WINDBOX_OF.get(which, ""))
    if c is not None and c.value:
        k, s = ratio_estimate(c)
        add(f"wind box 1/{WINDBOX_OF[which]}", k, s if math.isfinite(s) else None,
            _mach_of(ctx, [m.name for m in ctx.inp.campaign.maneuvers_of("windbox")]))
    return pts


def _k_figure(ctx: Context):
    which = sensitivity_names(ctx)
    unit = "-" if ctx.vanes else "1/deg"

    def draw(fig):
        axes = fig.subplots(1, 2)
        return [rp.plot_k_vs_mach(k_points(ctx, w), ctx.manufacturer(w), w, ax=ax, unit=unit)
                for w, ax in zip(which, axes, strict=True)]
    if ctx.vanes:
        return _fig("k_vs_mach", "Scale factors of the vanes against the recorded Mach number.",
                    draw, (7.0, 3.6))
    if any(ctx.manufacturer(w) is not None for w in which):
        return _fig("k_vs_mach", "Sensitivity factors against Mach with the manufacturer's "
                    "value (paper Fig. 12).", draw, (7.0, 3.6))
    return _fig("k_vs_mach", "Sensitivity factors against Mach (paper Fig. 12; campaign.toml "
                "gives no [probe] values to compare with).", draw, (7.0, 3.6))


def _segments(th, names, channels):
    segs = []
    for n in names:
        r = th.rows(n)
        data = {c: (th.measured[c][r], th.estimated[c][r]) for c in channels if c in
                th.measured}
        if "mach" in channels and th.mach is not None:
            data["mach"] = (th.mach[r], None)
        segs.append((n, th.t[r], data))
    return segs


def _overview(key, caption, segs, channels):
    if len(segs) > 12:
        caption += " Segments: " + ", ".join(f"{k} {n}" for k, (n, _, _) in
                                              enumerate(segs, 1)) + "."

    def draw(fig):
        return rp.plot_overview(segs, channels, UNITS, fig=fig)
    return _fig(key, caption, draw, (7.0, 1.5 * len(channels) + 1.2))


def _flight_segments(ctx: Context, names, channels):
    segs = []
    for n in names:
        fd = ctx.flight(n)
        if fd is not None:
            segs.append((n, fd.t, {c: (fd[c], None) for c in channels if c in fd.channels}))
    return segs


def _timehistory_figures(ctx: Context, est: EstimatesFile) -> list:
    th = ctx.inp.timehistories.get("fit_timehistories")
    kind = {n: s.kind for n, s in ctx.summaries.items()}
    figs = []
    if th is not None:
        chans = [c for c in ("pda", "pdb") if c in th.channels] or list(th.channels[:2])
        order = sorted(th.maneuvers, key=lambda n: kind.get(n) != "dynamic")
        nd = f", and {th.nodelay_label} (dotted)" if th.nodelay else ""
        for n in order[:2]:
            figs.append(_fig(f"fit_{n}", f"Maneuver {n}: measured (solid) and estimated "
                             f"(dashed){nd}; right: expanded time scale (paper Fig. 8-9).",
                             lambda fig, n=n: rp.plot_timehistories(th, n, chans, UNITS,
                                                                    fig=fig),
                             (7.0, 1.8 * len(chans) + 0.7)))
        over = ([c for c in ("pda", "pdb") if c in th.channels]
                + [c for c in th.channels if c not in ("pda", "pdb")])[:4]
        over += ["mach"] if th.mach is not None else []
        figs.append(_overview("overview", "Multi-maneuver analysis: measured (solid) and "
                              "estimated (dashed) outputs of every maneuver (paper Fig. 10).",
                              _segments(th, th.maneuvers, over), over))
        side = [n for n in th.maneuvers if kind.get(n) == "sideslip"]
        if side:
            ch = [c for c in ("pdb", "pda", "phi", "psi") if c in th.channels][:3]
            figs.append(_overview("sideslips", "Steady-heading sideslips: measured (solid) "
                                  "and estimated (dashed) (paper Fig. 11).",
                                  _segments(th, side, ch), ch))
        return figs
    names = [n for n in ctx.calibration_maneuvers() if ctx.flight(n) is not None]
    chans = [c for c in (("alpha", "beta", "vtas", "mach") if ctx.vanes else
                         ("pda", "pdb", "pdyn", "mach"))
             if any(c in ctx.flight(n).channels for n in names)]
    if chans:
        figs.append(_overview("overview", "Recorded signals of the maneuvers analysed (no "
                              "fit_timehistories.npz beside estimates.json: model outputs are "
                              "not drawn).", _flight_segments(ctx, names, chans), chans))
    params = est.parameters
    side = [m.name for m in ctx.inp.campaign.maneuvers_of("sideslip") if ctx.flight(m.name)]
    if side and "K_beta" in params:
        fd = ctx.flight(side[0])
        if fd.has("pdb", "pdyn"):
            b = est.value("bias_pdb") or 0.0
            curves = {"five-hole probe, Eq. 4 with the estimates":
                      (fd["pdb"] - b) / (params["K_beta"].value * fd["pdyn"])}
            if "beta" in fd.channels:
                curves["reference (flight data beta)"] = np.degrees(fd["beta"])
            figs.append(_fig("sideslips", f"Steady-heading sideslip {side[0]}: sideslip from "
                             "the calibrated probe (time delays not applied).",
                             lambda fig: rp.plot_flow_angles(fd.t, {"beta": curves}, fig=fig),
                             (7.0, 3.0)))
    return figs


def _absent(ctx: Context, key: str, title: str, role: str, what: str, missing: str
            ) -> Section:
    """The section of a result file that is absent: not applicable to a campaign without
    dynamic, sideslip or acceleration maneuvers, else not run (with its command)."""
    if not any(ctx.inp.campaign.maneuvers_of(k) for k in CAL_KINDS):
        return Section(key, title, "not applicable", (
            f"The campaign has no dynamic, sideslip or acceleration maneuver {what}.",))
    return Section(key, title, "not run", (missing,), commands=(ctx.command(role),))


def flow_angles(ctx: Context) -> Section:
    """Output error calibration of the five-hole probe (Eq. 4-10), or of the vanes."""
    title = "Flow angles (output error method)"
    est = ctx.res("estimates")
    if est is None:
        return _absent(ctx, "flow_angles", title, "estimates", "to calibrate flow angles from",
                       "estimates.json is missing: the flow-angle calibration was not run.")
    params, fit = est.parameters, est.fit
    names = ctx.calibration_maneuvers()
    text = [f"{len(names)} maneuvers analysed simultaneously: {', '.join(names[:12])}"
            + (" …" if len(names) > 12 else "") + "."]
    info = fit.details
    if info or fit.message:
        ok, msg = fit.success, fit.message
        text.append(f"Fit: cost {_g(info.get('cost'), '.6g')} after "
                    f"{info.get('iterations', '?')} iterations on {info.get('samples', '?')} "
                    "samples" + (f"; {msg or 'converged'}" if ok else
                                 f"; converged but NOT plausible: {msg}"
                                 if info.get("converged") else f"; NOT converged: {msg}")
                    + ".")
    for w in ("K_alpha", "K_beta"):
        man = ctx.manufacturer(w)
        if w in params and man:
            e = params[w]
            text.append(f"{w} = {fmt_pm(e.value, e.std, '/deg')}, "
                        f"{100 * (e.value / man - 1):+.1f} % against the manufacturer's "
                        f"{man:g} /deg.")
    for ang in VANE_ANGLES:
        f, b = params.get(f"f_{ang}"), params.get(f"bias_{ang}")
        if f is not None or b is not None:
            text.append(", ".join(([f"f_{ang} = {vane_scale(f)}"] if f is not None else [])
                                  + ([f"bias_{ang} = {vane_bias(b)}"] if b is not None
                                     else [])) + f" ({ang} vane).")
    for n, e in params.items():
        if n.startswith("tau_"):
            s = None if e.std is None else 1000 * e.std
            text.append(f"{n} = {fmt_pm(1000 * e.value, s, 'ms')}.")
    corr = info.get("high_correlations") or []
    if corr:
        text.append("High correlations: " + "; ".join(f"{c.get('a')}–{c.get('b')} "
                                                      f"{_g(c.get('rho'), '+.2f')}"
                                                      for c in corr[:8]) + ".")
    tables = [Table("Calibration parameters (vanes: alpha_m = f_alpha · alpha + bias_alpha, "
                    "beta_m = f_beta · beta + bias_beta)" if ctx.vanes else
                    "Calibration parameters (Eq. 5)", PARAM_COLUMNS, param_rows(params),
                    key="fa_parameters")]
    rms = fit.residual_rms
    if rms:
        theil = info.get("theil_u") or {}
        tables.append(Table("Fit quality per output", ("output", "residual RMS", "unit",
                                                       "Theil U"),
                            tuple((c, _g(v, ".4g"), UNITS.get(c, ""), _g(theil.get(c), ".3f"))
                                  for c, v in rms.items()), key="fa_fit"))
    figs = _timehistory_figures(ctx, est)
    which = sensitivity_names(ctx)
    what = ("The scale factors f_alpha and f_beta against Mach are" if ctx.vanes else
            "K against Mach is")
    if any(k_points(ctx, w) for w in which):
        figs.append(_k_figure(ctx))
    elif _mach_of(ctx, names) is None:
        text.append(f"{what} not drawn: the flight data of the maneuvers have no Mach number "
                    "(mach, or ptot and pst).")
    else:
        text.append(f"{what} not drawn: neither {which[0]} nor {which[1]} was estimated.")
    return Section("flow_angles", title, "complete", tuple(text), tuple(tables), tuple(figs))


def _scalars(d) -> str:
    return ", ".join(f"{k} {_g(v, '.3g')}" for k, v in d.items()
                     if isinstance(v, (int, float)) and not isinstance(v, bool))


def _cross_rows(ctx: Context, wb: WindboxFile) -> list[tuple[str, ...]]:
    oe = ctx.res("estimates")
    est = {} if oe is None else oe.parameters
    rows = []
    for k, c in (("K_alpha", "C_A1"), ("K_beta", "C_B1")):
        if c not in wb.parameters:
            continue
        inv, s_inv = ratio_estimate(wb.parameters[c])
        if k in est:
            e = est[k]
            d = inv - e.value
            s = math.hypot(s_inv, e.std or 0.0)
            z = d / s if s > 0 and math.isfinite(s) else math.nan
            rows.append((k, fmt_pm(e.value, e.std), f"1/{c}",
                         fmt_pm(inv, s_inv), fmt_pm(d, s), _g(z, "+.1f")))
        else:
            rows.append((k, "not estimated", f"1/{c}", fmt_pm(inv, s_inv), "-", "-"))
    return rows


def wind_box(ctx: Context) -> Section:
    """Kalman filter and smoother on the wind boxes (Eq. 11-12) and the cross-check."""
    title = "Wind box (Kalman filter and smoother)"
    wb = ctx.res("windbox")
    boxes = [m.name for m in ctx.inp.campaign.maneuvers_of("windbox")]
    if wb is not None and wb.airspeed_only:
        return airspeed_and_wind(ctx, wb)
    if wb is None:
        if not boxes:
            return Section("windbox", title, "not applicable",
                           ("The campaign has no wind-box maneuver.",))
        if not ctx.windbox_applicable() and not ctx.vanes:
            return Section("windbox", TITLE, "not run", (
                f"windbox.json is missing: the {len(boxes)} wind-box maneuver(s) record no "
                "pda/pdb; the airspeed-only mode of flowangles windbox calibrates the airspeed "
                "and the wind from them.",), commands=(ctx.command("windbox"),))
        if not ctx.windbox_applicable():
            return Section("windbox", title, "not applicable", (
                "The wind-box analysis (Kalman filter, Eq. 11-12) calibrates the difference "
                "pressures of a five-hole probe; the flow angles of this campaign come from "
                f"vanes, so it does not apply to its {len(boxes)} wind-box maneuver(s).",))
        return Section("windbox", title, "not run", (
            f"windbox.json is missing: the {len(boxes)} wind-box maneuver(s) were not "
            "analysed.",), commands=(ctx.command("windbox"),))
    p = wb.parameters
    mans = wb.boxes
    text = [f"Combined estimate of {len(mans) or len(boxes)} wind box(es)"
            + ("" if wb.success else "; NOT successful") + "."]
    if wb.message:
        text.append(f"Kalman filter: {wb.message}")
    for g, d in wb.consistency.items():
        if isinstance(d, dict) and _scalars(d) and d.get("dof", 1):   # dof 0: a single box
            text.append(f"Consistency of the boxes ({g}): {_scalars(d)}.")
    rows = _cross_rows(ctx, wb)
    tables = [Table("Wind-box estimates (Eq. 11-12)", PARAM_COLUMNS, param_rows(p),
                    key="wb_parameters")]
    if rows:
        tables.append(Table("Cross-check with the output error method",
                            ("quantity", "output error", "wind box", "value", "difference",
                             "difference / std"), tuple(rows),
                            "1/C with std(C)/C²; the difference's std combines both "
                            "(independent maneuvers).", "wb_crosscheck"))
    if mans:
        def yes(v):
            return "-" if v is None else ("yes" if v else "no")

        def pm(e):
            return "-" if e is None else fmt_pm(e.value, e.std)
        tables.append(Table("Per wind box", ("maneuver", "C_A1 [deg]", "C_B1 [deg]",
                                             "heading change [deg]", "NIS consistent",
                                             "innovations white", "success"),
                            tuple((m.name, pm(m.parameters.get("C_A1")),
                                   pm(m.parameters.get("C_B1")),
                                   _g(m.heading_change_deg, ".0f"), yes(m.nis_consistent),
                                   yes(m.white), str(m.success)) for m in mans),
                            key="wb_maneuvers"))
    figs = []
    fds = {n: ctx.flight(n) for n in boxes if ctx.flight(n) is not None}
    tracks = [(n, fd["gps_n"], fd["gps_e"]) for n, fd in fds.items() if fd.has("gps_n", "gps_e")]
    if tracks:
        wind = tuple(p[k].value for k in ("wind_n", "wind_e")) if "wind_n" in p and \
            "wind_e" in p else None
        figs.append(_fig("wb_track", "Horizontal flight track of the wind box(es) (paper "
                         "Fig. 13); the arrow points where the estimated wind carries the air.",
                         _one(rp.plot_windbox_track, tracks, wind), (7.0, 5.0)))
    curves_fig = _windbox_angles(ctx, p, boxes)
    if curves_fig is not None:
        figs.append(curves_fig)
    th = ctx.inp.timehistories.get("windbox_timehistories")
    if th is not None:
        ch = list(th.channels[:5])
        figs.append(_overview("wb_reconstruction", "Wind box: measured (solid) and "
                              "reconstructed (dashed) (paper Fig. 15).",
                              _segments(th, th.maneuvers, ch), ch))
    if ctx.res("estimates") is None and any(k_points(ctx, w) for w in sensitivity_names(ctx)):
        figs.append(_k_figure(ctx))    # otherwise the flow-angle section draws it
    return Section("windbox", title, "complete", tuple(text), tuple(tables), tuple(figs))


def _windbox_angles(ctx: Context, p: Mapping[str, ParameterEstimate], boxes):
    fd = next((ctx.flight(n) for n in boxes if ctx.flight(n) is not None
               and ctx.flight(n).has("pda", "pdyn")), None)
    if fd is None or "C_A1" not in p:
        return None
    v = {k: e.value for k, e in p.items()}
    pdyn = v.get("C_p0", 0.0) + (1.0 + v.get("C_p1", 0.0)) * fd["pdyn"]          # Eq. 11
    est = ctx.res("estimates")
    oe = {} if est is None else est.parameters
    curves = {}
    for ang, ch, c0, c1, k, b in (("alpha", "pda", "C_A0", "C_A1", "K_alpha", "bias_pda"),
                                  ("beta", "pdb", "C_B0", "C_B1", "K_beta", "bias_pdb")):
        if ch not in fd.channels or c1 not in v:
            continue
        cur = {"wind box, Eq. 12": v.get(c0, 0.0) + v[c1] * fd[ch] / pdyn}         # Eq. 12
        if k in oe:
            cur["output error, Eq. 4"] = (fd[ch] - (est.value(b) or 0.0)) / (
                oe[k].value * fd["pdyn"])
        if ang in fd.channels:
            cur["reference (flight data)"] = np.degrees(fd[ang])
        curves[ang] = cur
    return _fig("wb_angles", "Flow angles of the wind box from the calibrated probe: wind-box "
                "coefficients (Eq. 12) against the output error estimates (Eq. 4, delays not "
                "applied).", lambda fig: rp.plot_flow_angles(fd.t, curves, fig=fig),
                (7.0, 1.8 * len(curves) + 1.0))


def diagnosis(ctx: Context) -> Section:
    """Model discrepancy diagnosis: the effects found, cost before and after."""
    title = "Diagnosis of model discrepancies"
    dg = ctx.res("diagnosis")
    if dg is None:
        return _absent(ctx, "diagnosis", title, "diagnosis", "whose flight-path reconstruction "
                       "could be diagnosed", "diagnosis.json is missing: the diagnosis was not "
                       "run.")
    f = dg.findings
    j0, j1 = dg.initial_cost, dg.final_cost
    start = "Eq. 4"
    names = dg.starting_model
    if names:
        start = ("" if ctx.vanes else "Eq. 4: ") + ", ".join(names)
    elif ctx.vanes:
        start = "scale factors and biases of the vanes"
    text = [f"Cost of the starting model ({start}): {_g(j0, '.6g')}; with the effects found: "
            f"{_g(j1, '.6g')}" + (f" (lower by {_g(j0 - j1, '.4g')})" if j0 is not None
                                  and j1 is not None else "") + "."]
    if not f:
        text.append("No finding: the starting model explains the data.")
    for i, e in enumerate(f, 1):
        text.append(f"{i}. {e.effect}" + (f" on {e.channel}" if e.channel else "")
                    + (f": {fmt_pm(e.value, e.std, e.unit)}" if e.value is not None else "")
                    + (f". {e.explanation}" if e.explanation else ""))
    for key in ("unexplained", "ambiguous"):
        text += [f"{key.capitalize()}: {u.explanation}" for u in dg.notes(key)
                 if u.explanation]
    tables = [Table("Findings, in the order accepted", ("#", "effect", "channel",
                                                        "value ± std", "unit", "cost before",
                                                        "cost after", "explanation"),
                    tuple((str(i), e.effect, e.channel or "-", fmt_pm(e.value, e.std), e.unit,
                           _g(e.details.get("cost_before"), ".6g"),
                           _g(e.details.get("cost_after"), ".6g"), e.explanation)
                          for i, e in enumerate(f, 1)),
                    "" if f else "No finding.", "dg_findings")]
    figs = (_fig("dg_cost", "Cost of the starting model and after each accepted finding.",
                 _one(rp.plot_cost_history, dg)),) if f else ()
    return Section("diagnosis", title, "complete", tuple(text), tuple(tables), figs)
