"""The report's first section: the answers, and every flag raised, on one page.

A flight-test engineer opens the report for a handful of numbers: the position error of each
static source and its verdict, the probe's sensitivities (or the vanes' scale factors), the
biases and the delays with their standard deviations, the wind-box cross-check and what the
diagnosis found. This section puts them in one table, built from the result files alone
(as every section is), and lists below it every flag any step raised: a fit that did not
converge or is not plausible, parameters at a bound, channels the data-compatibility checks
left out, passes flagged by the photogrammetry or the static fit, the wind-box filter's
findings, the diagnosis' symptoms and ambiguities, and the steps not run. The detailed
sections follow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import flowangles.report.plots as rp
from flowangles.calibration.estimates_file import EstimatesFile
from flowangles.diagnosis.results_file import DiagnosisFile
from flowangles.report.airspeed import airspeed_flags, airspeed_rows
from flowangles.report.document import Section, Table
from flowangles.report.flow_sections import VANE_ANGLES, ratio_estimate
from flowangles.report.sections import Context, fmt_pm
from flowangles.windbox.results_file import WindboxFile
from flyby.static.position_error_file import PositionErrorFile

__all__ = ["answers", "flags"]

ANSWER_PARAMETERS = ("K_alpha", "K_beta", "f_alpha", "f_beta", "bias_alpha", "bias_beta",
                     "bias_pda", "bias_pdb")
"""The parameters of ``estimates.json`` shown first, in this order (then the delays)."""


def _z_text(z: float) -> str:
    return "-" if not math.isfinite(z) else f"{abs(z):.1f} std apart"


def _static_rows(pe: PositionErrorFile) -> list[tuple[str, ...]]:
    rows = []
    pts = [p for p in pe.used_points if math.isfinite(p.vcas) and p.vcas]
    if not pts:
        return rows
    lo, hi = min(p.vcas for p in pts), max(p.vcas for p in pts)
    for src in pe.sources:
        y, half, _ = rp.polynomial_bands(pe.fits[src], [lo, hi])
        rows.append((f"position error dp, {src} static source",
                     f"{y[0]:+.1f} ± {half[0]:.1f} at {lo / rp.KT:.0f} kt; {y[1]:+.1f} ± "
                     f"{half[1]:.1f} at {hi / rp.KT:.0f} kt", "Pa", "flyby static",
                     pe.fits[src].verdict or "-"))
    return rows


def _estimate_rows(est: EstimatesFile) -> list[tuple[str, ...]]:
    p = est.parameters
    names = [n for n in ANSWER_PARAMETERS if n in p]
    names += sorted(n for n in p if n.startswith("tau_"))
    names += sorted(n for n in p if n.startswith(("K_alpha_mach", "K_beta_mach")))
    method = "calibrate (two-step)" if est.fit.method == "two-step" \
        else "calibrate (output error)"
    rows = []
    for n in names:
        e = p[n]
        check = "at a bound" if e.at_bound else "-"
        rows.append((n, fmt_pm(e.value, e.std), e.unit, method, check))
    return rows


def _windbox_rows(wb: WindboxFile, est: EstimatesFile | None) -> list[tuple[str, ...]]:
    rows = []
    wp = wb.parameters
    ep = {} if est is None else est.parameters
    for k, c in (("K_alpha", "C_A1"), ("K_beta", "C_B1")):
        if c not in wp:
            continue
        inv, s_inv = ratio_estimate(wp[c])
        check = "-"
        if k in ep:
            e = ep[k]
            s = math.hypot(s_inv, e.std or 0.0)
            z = (inv - e.value) / s if s > 0 and math.isfinite(s) else math.nan
            check = f"against {k} of calibrate: {_z_text(z)}"
        rows.append((f"1/{c} (wind box, Eq. 12)", fmt_pm(inv, s_inv), "1/deg", "windbox",
                     check))
    return rows


def _diagnosis_rows(dg: DiagnosisFile) -> list[tuple[str, ...]]:
    rows = []
    for e in dg.findings:
        rows.append((f"finding: {e.name}", fmt_pm(e.value, e.std), e.unit, "diagnose", "-"))
    if not dg.findings:
        rows.append(("findings", "none: the starting model explains the data", "-",
                     "diagnose", "-"))
    return rows


def flags(ctx: Context, sections: Sequence[Section]) -> list[tuple[str, str]]:
    """Every flag the result files carry, as ``(step, message)``, in the chain's order."""
    out: list[tuple[str, str]] = []
    for r in ctx.res("flybys") or []:
        if r.status != "ok":
            out.append(("flyby process", f"{r.file} ({r.camera}): {r.status}"))
    pe = ctx.res("position_error")
    if pe is not None:
        for src in pe.sources:
            out += [("flyby static", f"{src}: outlier {reason}")
                    for reason in pe.fits[src].outliers]
        out += [("flyby static", f"pass {p.pass_name or '?'}: {p.status}")
                for p in pe.points if not p.ok]
        out += [("flyby static", f.message) for f in pe.findings]
    est = ctx.res("estimates")
    if est is not None:
        if not est.fit.success:
            out.append(("calibrate", f"not a calibration: {est.fit.message}"))
        out += [("calibrate", p.message) for p in est.fit.problems]
        out += [("calibrate", f"warning: {w.message}") for w in est.fit.warnings]
        out += [("calibrate", f"{n} is at a bound") for n in est.at_bound]
        out += [("calibrate", m) for m in est.notes]
    wb = ctx.res("windbox")
    if wb is not None and wb.airspeed_only:
        out += airspeed_flags(wb)
    elif wb is not None:
        if not wb.success:
            out.append(("windbox", f"not a calibration: {wb.message}"))
        out += [("windbox", f.message) for f in wb.findings]
    dg = ctx.res("diagnosis")
    if dg is not None:
        for key in ("symptoms", "ambiguous", "unexplained"):
            out += [("diagnose", f"{key[:-1] if key == 'symptoms' else key}: {u.explanation}")
                    for u in dg.notes(key) if u.explanation]
    out += [(s.title, "not run: " + "; ".join(s.commands) if s.commands else "not run")
            for s in sections if s.status == "not run"]
    return out


def answers(ctx: Context, sections: Sequence[Section]) -> Section:
    """The summary page: the answers of every step that ran, then every flag raised."""
    rows: list[tuple[str, ...]] = []
    pe, est, wb, dg = (ctx.res(r) for r in ("position_error", "estimates", "windbox",
                                            "diagnosis"))
    if pe is not None:
        rows += _static_rows(pe)
    if est is not None:
        rows += _estimate_rows(est)
    if wb is not None:
        rows += airspeed_rows(wb) if wb.airspeed_only else _windbox_rows(wb, est)
    if dg is not None:
        rows += _diagnosis_rows(dg)
    raised = flags(ctx, sections)
    text = [f"{len(raised)} flag(s) raised: see the table below; each is explained in its "
            "section." if raised else "No flag raised: every step that ran passed its "
            "checks."]
    if ctx.vanes:
        text.append("Flow angles from vanes: " + ", ".join(
            f"{a} = f_{a} x true {a} + bias_{a} ({s})" for a, s in VANE_ANGLES.items()) + ".")
    tables = (Table("The answers", ("quantity", "value ± std", "unit", "from", "check"),
                    tuple(rows), "Standard deviations as the result files state them (the "
                    "std each tool stands behind); the position error with its 95 % "
                    "confidence half-width.", "answers"),
              Table("Flags raised", ("step", "flag"), tuple(raised) or (("-", "none"),),
                    key="flags"))
    return Section("summary", "Summary: the answers", "complete", tuple(text), tables)
