"""The sections of the calibration report, built from the files read by
:func:`flowangles.report.inputs.read_report_inputs` (no estimator is run here).

Each builder returns a :class:`~flowangles.report.document.Section` of text, tables and figure
specifications; figures are drawn later, by the HTML or PDF renderer, through
:mod:`flowangles.report.plots`. Here: the shared context, the test program, the tower
flyby and the tables of estimates; flow angles, wind box and diagnosis are in
:mod:`flowangles.report.flow_sections`, conclusions and reproducibility in
:mod:`flowangles.report.summary`.
"""

from __future__ import annotations

import math
import shlex
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

import flowangles.report.plots as rp
from flowangles.calibration.estimates_file import ParameterEstimate
from flowangles.report.document import FigureSpec, Section, Table
from flowangles.report.inputs import ReportInputs

__all__ = ["PARAM_COLUMNS", "PROBE_PARAMS", "VANE_PARAMS", "Context", "ManeuverSummary",
           "estimate_tables", "fmt_pm", "param_rows", "summarize", "test_program",
           "tower_flyby"]

FT = 0.3048
CAL_KINDS = ("dynamic", "sideslip", "accel")
PROBE_PARAMS = ("K_alpha", "K_beta", "bias_pda", "bias_pdb")
"""Calibration parameters of the five-hole probe (Eq. 4)."""
VANE_PARAMS = ("f_alpha", "f_beta", "bias_alpha", "bias_beta")
"""Calibration parameters of flow-angle vanes: ``alpha_m = f_alpha * alpha + bias_alpha``."""


def fmt_pm(value, std=None, unit: str = "") -> str:
    """``"0.08190 ± 0.00021 1/deg"``: rounded as the Particle Data Group does (two
    significant digits of the std when its first three are 100-354, else one)."""
    if value is None or not math.isfinite(float(value)):
        return "-"
    v = float(value)
    u = f" {unit}" if unit and unit != "-" else ""
    if std is None or not math.isfinite(float(std)) or float(std) <= 0:
        return f"{v:.5g}{u}"
    e = math.floor(math.log10(float(std)))
    lead = float(std) / 10.0 ** (e - 2)
    last = e - (1 if lead < 354.5 else 0)          # exponent of the last digit shown
    if last < -8 or abs(v) >= 1e9:
        return f"{v:.4g} ± {float(std):.2g}{u}"
    if last >= 0:
        a, b = f"{round(v, -last):.0f}", f"{round(float(std), -last):.0f}"
    else:
        a, b = f"{v:.{-last}f}", f"{float(std):.{-last}f}"
    if a.startswith("-") and not a.strip("-0."):   # "-0", "-0.00": rounds to zero
        a = a[1:]
    return f"{a} ± {b}{u}"


def _g(x, spec: str = ".4g") -> str:
    return "-" if x is None or not math.isfinite(float(x)) else format(float(x), spec)


@dataclass(frozen=True)
class ManeuverSummary:
    """Flight condition of one maneuver from its flight data: (lo, mean, hi) of Mach [-],
    pressure altitude [m] and airspeed [m/s] (`speed_kind` ``"CAS"`` or ``"TAS"``)."""

    name: str
    kind: str
    t0: float
    duration: float
    samples: int
    mach: tuple[float, float, float]
    altitude: tuple[float, float, float]
    speed: tuple[float, float, float]
    speed_kind: str
    flaps: tuple[float, ...]


def _range(x) -> tuple[float, float, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return (float(x.min()), float(x.mean()), float(x.max())) if x.size else (np.nan,) * 3


def summarize(name: str, kind: str, fd) -> ManeuverSummary:
    """The :class:`ManeuverSummary` of flight data `fd` (channels it lacks give NaN)."""
    from flyby.physics.airdata import (
        cas_from_impact_pressure,
        mach_from_impact_pressure,
        mach_from_tas,
    )
    from flyby.physics.atmosphere import P_MAX, P_MIN, pressure_altitude

    nan = np.full(fd.n, np.nan)
    pst = fd["pst"] if "pst" in fd.channels else (fd["pst_nb"] if "pst_nb" in fd.channels
                                                   else None)
    qc = np.clip(fd["ptot"] - pst, 0, None) if pst is not None and "ptot" in fd.channels \
        else None
    if "mach" in fd.channels:
        mach = fd["mach"]
    elif qc is not None:
        mach = mach_from_impact_pressure(qc, pst)
    elif fd.has("vtas", "oat"):
        mach = mach_from_tas(fd["vtas"], fd["oat"])
    else:
        mach = nan
    if "h" in fd.channels:
        h = fd["h"]
    elif pst is not None:
        h = pressure_altitude(np.clip(pst, P_MIN, P_MAX))
    else:
        h = nan
    speed, kind_s = (cas_from_impact_pressure(qc), "CAS") if qc is not None else (
        (fd["vtas"], "TAS") if "vtas" in fd.channels else (nan, "CAS"))
    flaps = ()
    if "flaps" in fd:
        f = np.asarray(fd["flaps"], dtype=float)
        flaps = tuple(sorted({float(x) for x in np.round(f[np.isfinite(f)], 1)}))
    return ManeuverSummary(name, kind, float(fd.t[0]), fd.duration, fd.n, _range(mach),
                           _range(h), _range(speed), kind_s, flaps)


@dataclass(frozen=True, eq=False)
class Context:
    """The inputs and what every section needs from them."""

    inp: ReportInputs
    summaries: dict[str, ManeuverSummary]

    @classmethod
    def from_inputs(cls, inp: ReportInputs) -> Context:
        return cls(inp, {m.name: summarize(m.name, m.kind, inp.flight[m.name])
                         for m in inp.campaign.maneuvers if m.name in inp.flight})

    def flight(self, name: str):
        """Flight data of maneuver `name`, or None if it could not be read."""
        return self.inp.flight.get(name)

    def res(self, role: str) -> Any:
        return self.inp.results.get(role)

    def q(self, p) -> str:
        return shlex.quote(str(p))

    def command(self, role: str) -> str:
        """The command line that writes the result file of `role`."""
        c, r = self.q(self.inp.campaign_dir), self.q(self.inp.results_dir)
        fly = self.q(self.inp.flyby_dir) if self.inp.flyby_dir is not None else "PHOTO_DIR"
        if role == "flybys":
            return f"flyby process {fly} --out {r}"
        if role == "position_error":
            logs = [m.file for m in self.inp.campaign.maneuvers_of("flyby")]
            cand = self.inp.campaign.folder / "flyby_log.csv"
            log = logs[0] if logs else (cand if cand.is_file() else "FLIGHT.csv")
            return f"flyby static {fly} --flight {self.q(log)} --out {r}"
        if role == "estimates":
            pe = self.inp.files.get("position_error")
            return f"flowangles calibrate {c} --out {r}" + (
                f" --position-error {self.q(pe)}" if pe is not None else "")
        return {"windbox": f"flowangles windbox {c} --out {r}",
                "diagnosis": f"flowangles diagnose {c} --out {r}"}[role]

    def calibration_maneuvers(self) -> list[str]:
        est = self.res("estimates")
        names = [] if est is None else [m.name for m in est.maneuvers]
        names = [n for n in names if n in self.summaries]
        return names or [n for n, s in self.summaries.items() if s.kind in CAL_KINDS]

    def manufacturer(self, which: str) -> float | None:
        """The manufacturer's K_alpha or K_beta [1/deg] of the ``[probe]`` table of
        campaign.toml, else None (the start value that ``flowangles calibrate`` writes into
        estimates.json without a ``[probe]`` table is no manufacturer's value)."""
        if which not in ("K_alpha", "K_beta"):
            return None
        pr = self.inp.campaign.probe
        v = pr.k_alpha_per_deg if which == "K_alpha" else pr.k_beta_per_deg
        return None if v is None else float(v)

    @property
    def vanes(self) -> bool:
        """Whether the flow angles come from vanes (``alpha``, ``beta``, calibrated by
        ``f_alpha``, ``f_beta``, ``bias_alpha``, ``bias_beta``) rather than from the five-hole
        probe's ``pda``, ``pdb``: by the parameters of estimates.json, else by the channels
        of the calibration maneuvers (as ``flowangles calibrate`` chooses)."""
        est = self.res("estimates")
        params = {} if est is None else est.parameters
        if any(n in params or any(k.startswith(n + "_") for k in params) for n in PROBE_PARAMS):
            return False
        if any(n in params for n in VANE_PARAMS):
            return True
        fds = [self.flight(n) for n in self.calibration_maneuvers()]
        fds = [fd for fd in fds if fd is not None]
        if not fds:
            return False
        from flowangles.model.fpr_layout import uses_vanes

        return uses_vanes(set.intersection(*(set(fd.channels) for fd in fds)))

    def windbox_applicable(self) -> bool:
        """Whether the wind-box analysis (Eq. 11-12, on ``pda``, ``pdb``) applies: the
        campaign has wind boxes and not all of those that could be read lack ``pda``/``pdb``
        (flow angles from vanes)."""
        fds = [self.flight(m.name) for m in self.inp.campaign.maneuvers_of("windbox")]
        if not fds:
            return False
        read = [fd for fd in fds if fd is not None]
        return not read or any(fd.has("pda", "pdb") for fd in read)


def _fig(key: str, caption: str, draw, size=(7.0, 4.2)) -> FigureSpec:
    return FigureSpec(key, caption, draw, size)


def _one(plot, *args, **kw):
    return lambda fig: plot(*args, ax=fig.add_subplot(), **kw)


# ----------------------------------------------------------------------------- test program


def test_program(ctx: Context) -> Section:
    """The maneuvers as flown, by kind and one by one (the paper's Table 1)."""
    camp = ctx.inp.campaign
    by_kind: dict[str, list[ManeuverSummary]] = {}
    for s in ctx.summaries.values():
        by_kind.setdefault(s.kind, []).append(s)

    def rng(lo, hi, scale, spec):
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return "-"
        a, b = f"{lo / scale:{spec}}", f"{hi / scale:{spec}}"
        return a if a == b else f"{a} – {b}"

    rows = []
    for kind, ss in by_kind.items():
        mach = _range([x for s in ss for x in s.mach])
        alt = _range([x for s in ss for x in s.altitude])
        spd = _range([x for s in ss for x in s.speed])
        flaps = sorted({f for s in ss for f in s.flaps})
        rows.append((kind, str(len(ss)), f"{sum(s.duration for s in ss):.0f}",
                     rng(mach[0], mach[2], 1, ".2f"), rng(alt[0], alt[2], FT, ".0f"),
                     rng(spd[0], spd[2], rp.KT, ".0f"),
                     ", ".join(f"{f:g}" for f in flaps) or "-"))
    t_kind = Table("Maneuvers by kind", ("kind", "maneuvers", "duration [s]", "Mach [-]",
                                         "pressure altitude [ft]", "speed [kt]", "flaps [deg]"),
                   tuple(rows), "Ranges over the flight data of each kind; speed is CAS from "
                   "ptot and pst (TAS where those are not recorded).", "program_by_kind")
    each = tuple((s.name, s.kind, f"{s.t0:.1f}", f"{s.duration:.1f}", str(s.samples),
                  f"{s.mach[1]:.3f}" if math.isfinite(s.mach[1]) else "-",
                  _g(s.altitude[1] / FT, ".0f"), _g(s.speed[1] / rp.KT, ".0f") + f" {s.speed_kind}"
                  if math.isfinite(s.speed[1]) else "-",
                  ", ".join(f"{f:g}" for f in s.flaps) or "-") for s in ctx.summaries.values())
    t_each = Table("Maneuvers as flown", ("maneuver", "kind", "start [s]", "duration [s]",
                                          "samples", "mean Mach", "altitude [ft]", "speed [kt]",
                                          "flaps [deg]"), each, key="program_maneuvers")
    tables = [t_kind, t_each]
    if ctx.inp.problems:
        tables.append(Table("Maneuvers whose flight data could not be read",
                            ("maneuver", "kind", "reason"),
                            tuple((n, camp.maneuver(n).kind, why)
                                  for n, why in ctx.inp.problems.items()),
                            "Left out of every figure and table of this report.",
                            "program_unreadable"))
    pe = ctx.res("position_error")
    if pe is not None:
        pts = [p for p in pe.points if math.isfinite(p.vcas)]
        if pts:
            kts = sorted({5 * round(p.vcas / rp.KT / 5) for p in pts})
            flaps = sorted({p.flaps for p in pts}, key=lambda f: -1e9 if f is None else
                           -float(f))
            body = tuple((("-" if f is None else f"{f:g}"),) + tuple(
                "×" if any(p.flaps == f and 5 * round(p.vcas / rp.KT / 5) == k
                           for p in pts) else "" for k in kts) for f in flaps)
            tables.append(Table("Tower flybys as flown (the paper's Table 1)",
                                ("flaps [deg]",) + tuple(f"{k}" for k in kts), body,
                                "Columns: calibrated airspeed of each pass rounded to 5 kt.",
                                "program_table1"))
    counts = ", ".join(f"{len(v)} {k}" for k, v in by_kind.items())
    bad = (f"; {len(ctx.inp.problems)} more could not be read" if ctx.inp.problems else "")
    text = [f"Campaign “{camp.name}”: {len(ctx.summaries)} maneuvers ({counts}), "
            f"{sum(s.duration for s in ctx.summaries.values()):.0f} s of flight data{bad}."]
    where = ", ".join(f"{x:g}" for x in camp.aircraft.probe_position_m)
    if ctx.vanes:
        text.append(f"Flow angles from vanes (channels alpha and beta, no difference "
                    f"pressures), at {where} m from the c.g. (body axes x, y, z); calibrated as "
                    "alpha_m = f_alpha · alpha + bias_alpha, beta_m = f_beta · beta + "
                    "bias_beta.")
    else:
        text.append(f"Five-hole probe tip at {where} m from the c.g. (body axes x, y, z).")
    for w in ("K_alpha", "K_beta"):
        if ctx.manufacturer(w) is not None:
            text.append(f"Manufacturer's {w}: {ctx.manufacturer(w):g} /deg (campaign.toml).")
    drawable = [s for s in ctx.summaries.values()
                if math.isfinite(s.mach[1]) and math.isfinite(s.altitude[1])]
    figs = (_fig("envelope", "Mach range and mean pressure altitude of every maneuver.",
                 _one(rp.plot_envelope, drawable)),) if drawable else ()
    if len(drawable) < len(ctx.summaries):
        text.append(f"{len(ctx.summaries) - len(drawable)} maneuver(s) without Mach number or "
                    "altitude in their flight data (mach or ptot and pst; h or pst).")
    return Section("test_program", "Test program", "complete", tuple(text), tuple(tables), figs)


# ----------------------------------------------------------------------------- tower flyby


def _site_text(site) -> str:
    return (f"Site: runway elevation {site.runway_elevation_m:.1f} m, QNH "
            f"{site.qnh_hpa:.1f} hPa, T0 {site.t0_degc:.1f} °C; {len(site.cameras)} camera(s) "
            f"({', '.join(site.camera_names)}), {len(site.lights)} runway lights.")




def tower_flyby(ctx: Context) -> Section:
    """Photographs, heights, static pressures and position error of both sources."""
    fb, pe = ctx.res("flybys"), ctx.res("position_error")
    site = ctx.inp.site
    text = [_site_text(site)] if site is not None else []
    if fb is None and pe is None:
        where = ", ".join(str(d) for d in (ctx.inp.results_dir, ctx.inp.flyby_dir) if d)
        return Section("flyby", "Tower flyby", "not run", tuple(text + [
            f"No flybys.csv or position_error.json in {where}."]), commands=(
            ctx.command("flybys"), ctx.command("position_error")))
    tables, figs = [], []
    if ctx.inp.overlay is not None:
        figs.append(_fig("photo", f"Tower photograph with its detections "
                                  f"({ctx.inp.overlay.name}).",
                         _one(rp.plot_photo, ctx.inp.photo, ctx.inp.overlay.name),
                         (7.0, 4.8)))
    if fb is not None:
        ok = [r for r in fb if r.status == "ok"]
        why = Counter(r.status for r in fb if r.status != "ok")
        text.append(f"{len(fb)} photographs evaluated: {len(ok)} with a height "
                    f"({sum(r.method == 'manual' for r in ok)} from manual picks)"
                    + (("; without: " + "; ".join(f"{n} × {s}" for s, n in why.items()))
                       if why else "") + ".")
        cams = sorted({r.camera for r in fb})
        tables.append(Table("Photographs per camera (flybys.csv)",
                            ("camera", "photos", "with height", "mean height std [m]",
                             "mean reprojection [px]"),
                            tuple((c, str(sum(r.camera == c for r in fb)),
                                   str(sum(r.camera == c for r in ok)),
                                   _g(_range([r.height_std_m for r in ok
                                              if r.camera == c])[1], ".2f"),
                                   _g(_range([r.reprojection_px for r in ok
                                              if r.camera == c])[1], ".2f"))
                                  for c in cams), key="flyby_photos"))
    if pe is None:
        if fb is not None:
            figs.append(_fig("photo_heights", "Height of the reference point from each "
                             "photograph.", _one(rp.plot_photo_heights, fb)))
        return Section("flyby", "Tower flyby", "partial", tuple(text + [
            "position_error.json is missing: the static calibration was not run."]),
            tuple(tables), tuple(figs), (ctx.command("position_error"),))
    pts = pe.points
    good = pe.used_points
    text.append(f"{len(pts)} flyby passes, {len(good)} usable"
                + ("; " + "; ".join(f"{p.label}: {p.status}" for p in pts if not p.ok)
                   if len(good) < len(pts) else "") + ".")
    figs += [_fig("heights", "Height above the runway by source (paper Fig. 4).",
                  _one(rp.plot_heights_by_source, pe)),
             _fig("static_pressures", "Static pressures by source (paper Fig. 5).",
                  _one(rp.plot_static_pressures, pe))]
    fit_rows = []
    for src in pe.sources:
        fit = pe.fits[src]
        units = ["Pa", "Pa/(m/s)", "Pa/(m/s)^2", "Pa/(m/s)^3"]
        for k, (c, s) in enumerate(zip(fit.coefficients, fit.std, strict=True)):
            fit_rows.append((src, f"c{k}", fmt_pm(c, s), units[min(k, 3)]))
        if fit.verdict:
            text.append(f"{src}: {fit.verdict}")
        figs.append(_fig(f"position_error_{src}", f"Position error of the {src} source "
                         "against calibrated airspeed with the fit and its bands (paper Fig. 6).",
                         _one(rp.plot_position_error, pe, src)))
    tables.append(Table("Position error fits dp = c0 + c1 V + c2 V² (V: CAS [m/s])",
                        ("source", "coefficient", "value ± std", "unit"), tuple(fit_rows),
                        key="flyby_fits"))
    tables.append(Table("Flyby passes", ("pass", "time [s]", "CAS [kt]", "height [m]",
                                         "p_ref [hPa]", "dp noseboom [Pa]", "dp basic [Pa]",
                                         "status"),
                        tuple((p.label, _g(p.time, ".1f"), _g(p.vcas / rp.KT, ".1f"),
                               fmt_pm(p.height_m, p.height_std_m), _g(p.p_ref / 100, ".2f"),
                               _g(p.dp_noseboom, ".1f"), _g(p.dp_basic, ".1f"),
                               p.status + (" (outlier: " + ", ".join(p.outlier_in) + ")"
                                           if p.outlier_in else "")) for p in pts),
                        key="flyby_passes"))
    status = "complete" if fb is not None else "partial"
    return Section("flyby", "Tower flyby", status, tuple(text), tuple(tables), tuple(figs),
                   () if fb is not None else (ctx.command("flybys"),))


# ----------------------------------------------------------------------------- parameters


def param_rows(params: Mapping[str, ParameterEstimate], prefix: str = ""
               ) -> tuple[tuple[str, ...], ...]:
    """Rows ``name, value ± std, std_cr, unit, note`` of a parameter table."""
    return tuple((prefix + n, fmt_pm(e.value, e.std), _g(e.std_cr, ".3g"), e.unit,
                  "at bound" if e.at_bound else "")
                 for n, e in params.items())


PARAM_COLUMNS = ("parameter", "value ± std", "Cramér-Rao std", "unit", "note")



def estimate_tables(ctx: Context) -> Section:
    """Every estimate of every result file, with its standard deviation and unit."""
    tables = []
    est, wb, pe, dg = (ctx.res(r) for r in ("estimates", "windbox", "position_error",
                                            "diagnosis"))
    if est is not None:
        tables.append(Table("Output error method (estimates.json)", PARAM_COLUMNS,
                            param_rows(est.parameters), key="est_oem"))
        rows = tuple(r for m in est.maneuvers for r in param_rows(m.parameters, f"{m.name}: "))
        if rows:
            tables.append(Table("Per-maneuver estimates (initial conditions, own biases)",
                                PARAM_COLUMNS, rows, key="est_maneuvers"))
    if wb is not None:
        tables.append(Table("Kalman filter and smoother, combined (windbox.json)",
                            PARAM_COLUMNS, param_rows(wb.parameters), key="est_windbox"))
        rows = tuple(r for m in wb.boxes for r in param_rows(m.parameters, f"{m.name}: "))
        if rows:
            tables.append(Table("Kalman filter per wind box", PARAM_COLUMNS, rows,
                                key="est_windbox_maneuvers"))
    if pe is not None:
        rows = []
        for src in pe.sources:
            fit = pe.fits[src]
            rows += [(f"{src} c{k}", fmt_pm(c, s), "-",
                      ["Pa", "Pa/(m/s)", "Pa/(m/s)^2", "Pa/(m/s)^3"][min(k, 3)], "")
                     for k, (c, s) in enumerate(zip(fit.coefficients, fit.std, strict=True))]
        tables.append(Table("Static position error (position_error.json)", PARAM_COLUMNS,
                            tuple(rows), key="est_static"))
    if dg is not None and dg.findings:
        tables.append(Table("Effects found by the diagnosis (diagnosis.json)", PARAM_COLUMNS,
                            tuple((f.effect + (f" ({f.channel})" if f.channel else ""),
                                   fmt_pm(f.value, f.std), "-", f.unit, "")
                                  for f in dg.findings), key="est_diagnosis"))
    if not tables:
        return Section("estimates", "Tables of estimates", "not run",
                       ("No result file with estimates was found.",),
                       commands=tuple(ctx.command(r) for r in ("position_error", "estimates",
                                                                "windbox", "diagnosis")))
    return Section("estimates", "Tables of estimates", "complete",
                   ("Every estimate with the standard deviation its tool stands behind; the "
                    "Cramér-Rao bound beside it where the file gives one.",), tuple(tables))
