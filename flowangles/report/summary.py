"""The closing sections of the report: conclusions (plain sentences generated from the
numbers of the result files) and the reproducibility block (versions, input hashes,
command lines, date)."""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Mapping, Sequence
from importlib import metadata

import numpy as np

import flowangles.report.plots as rp
from flowangles.calibration.estimates_file import ParameterEstimate
from flowangles.report.document import InputFile, Section, Table
from flowangles.report.flow_sections import VANE_ANGLES, ratio_estimate, vane_bias, vane_scale
from flowangles.report.sections import FT, Context, fmt_pm
from flyby.findings import Finding
from flyby.static.position_error_file import PositionErrorFile

__all__ = ["PACKAGES", "conclusions", "reproducibility", "versions"]

PACKAGES = ("airdata-calibration", "numpy", "scipy", "matplotlib", "opencv-python-headless",
            "scikit-image")


DELAYED = {"alpha": "angle-of-attack (pda)", "beta": "sideslip (pdb)",
           "q": "dynamic pressure (pdyn)", "vane_alpha": "angle-of-attack vane (alpha)",
           "vane_beta": "sideslip vane (beta)"}
"""What the delay ``tau_<name>`` of Eq. 5 acts on."""

DELAYED_VANES = {"alpha": "angle-of-attack vane (alpha)", "beta": "sideslip vane (beta)"}
"""What the delay ``tau_<name>`` acts on when the flow angles come from vanes."""

RECORDED = {"phi": "roll angle (phi)", "theta": "pitch angle (theta)", "psi": "heading (psi)",
            "vtas": "true airspeed (vtas)", "h": "altitude (h)", "pdyn": "dynamic pressure "
            "(pdyn)", "mach": "Mach number (mach)"}
"""The other recorded outputs a delay ``tau_<channel>`` may act on."""

IMU_BIASES = (("accelerometer", ("ax", "ay", "az"), "m/s^2", 1.0),
              ("gyro", ("p", "q", "r"), "deg/s", 180.0 / math.pi))
"""Biases of the inertial sensors in the conclusions: group, axes, unit shown, factor from SI."""

SKIP_OTHERS = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "f_alpha", "f_beta", "bias_alpha",
               "bias_beta") + tuple(f"bias_{a}" for _, axes, _, _ in IMU_BIASES for a in axes)
"""Parameters concluded on by their own sentences (with the delays ``tau_*``)."""


def _static_sentences(pe: PositionErrorFile) -> list[str]:
    out = []
    pts = [p for p in pe.used_points if math.isfinite(p.vcas) and p.vcas]
    if not pts:
        return out
    v = np.array([min(p.vcas for p in pts), max(p.vcas for p in pts)])
    for src in pe.sources:
        y, hc, _ = rp.polynomial_bands(pe.fits[src], v)
        lvl = 100 * pe.fits[src].level
        out.append(f"The {src} static source reads {y[0]:+.1f} Pa (± {hc[0]:.1f} Pa, {lvl:.0f} %)"
                   f" at {v[0] / rp.KT:.0f} kt and {y[1]:+.1f} Pa (± {hc[1]:.1f} Pa) at "
                   f"{v[1] / rp.KT:.0f} kt against the photographic reference.")
        if pe.fits[src].verdict:
            out.append(pe.fits[src].verdict)
    return out


def _agreement(z: float) -> str:
    if not math.isfinite(z):
        return "cannot be compared (no standard deviation)"
    if abs(z) <= 2:
        return f"agree within their uncertainties ({abs(z):.1f} std apart)"
    if abs(z) <= 3:
        return f"agree only marginally ({abs(z):.1f} std apart)"
    return f"differ significantly ({abs(z):.1f} std apart)"


def _vane_sentences(p: Mapping[str, ParameterEstimate]) -> list[str]:
    """Scale factor and bias of each vane estimated (``alpha_m = f_alpha * alpha +
    bias_alpha``)."""
    out = []
    for ang, sensor in VANE_ANGLES.items():
        f, b = p.get(f"f_{ang}"), p.get(f"bias_{ang}")
        if f is not None:
            out.append(f"The scale factor f_{ang} of the {sensor} is {vane_scale(f)}.")
        if b is not None:
            out.append(f"The {sensor} has a bias bias_{ang} of {vane_bias(b)}.")
    return out


def _imu_sentences(p: Mapping[str, ParameterEstimate]) -> list[str]:
    """The biases of the accelerometers and gyros estimated, then any other calibration
    parameter not concluded on by a sentence of its own (IMU scale factors, K by Mach ...)."""
    out = []
    for group, axes, unit, c in IMU_BIASES:
        es = [(a, p[f"bias_{a}"]) for a in axes if f"bias_{a}" in p]
        if es:
            out.append(f"The {group} biases are " + ", ".join(
                f"bias_{a} = " + fmt_pm(c * e.value, None if e.std is None else c * e.std,
                                        unit) for a, e in es) + ".")
    rest = [(k, e) for k, e in p.items() if k not in SKIP_OTHERS and not k.startswith("tau_")]
    if rest:
        out.append("Also estimated: " + ", ".join(
            f"{k} = {fmt_pm(e.value, e.std, e.unit)}"
            for k, e in rest) + ".")
    return out


def _findings_against_estimates(findings: Sequence[Finding],
                                params: Mapping[str, ParameterEstimate]) -> list[str]:
    """Which parameters of the diagnosis' findings (their ``parameters`` names) the output
    error calibration already estimates, and which it lacks."""
    names = [n for e in findings if isinstance(e.details.get("parameters"), Mapping)
             for n in e.details["parameters"]]
    names = list(dict.fromkeys(names))
    have = [n for n in names if n in params]
    lack = [n for n in names if n not in params]
    out = []
    if have:
        out.append("Of the parameters of these findings, the output error calibration "
                   f"(estimates.json) already estimates {', '.join(have)}.")
    if lack:
        out.append(f"It does not estimate {', '.join(lack)} (option --add of flowangles "
                   "calibrate).")
    return out


def conclusions(ctx: Context, sections: Sequence[Section]) -> Section:
    """Sentences from the numbers; sections not run are named, never filled in."""
    text = []
    ss = list(ctx.summaries.values())
    mach = [x for s in ss for x in (s.mach[0], s.mach[2]) if math.isfinite(x)]
    alt = [x for s in ss for x in (s.altitude[0], s.altitude[2]) if math.isfinite(x)]
    if mach and alt:
        text.append(f"{len(ss)} maneuvers were flown between Mach {min(mach):.2f} and "
                    f"{max(mach):.2f} at pressure altitudes of {min(alt) / FT:.0f} to "
                    f"{max(alt) / FT:.0f} ft.")
    pe, est, wb, dg = (ctx.res(r) for r in ("position_error", "estimates", "windbox",
                                            "diagnosis"))
    if pe is not None:
        text += _static_sentences(pe)
    if est is not None:
        p, fit = est.parameters, est.fit
        if not fit.success:
            text.append(("The output error fit converged but its result is not plausible "
                         if fit.details.get("converged") else
                         "The output error fit did not converge ")
                        + f"({fit.message}); its estimates are not a calibration.")
        for k in ("K_alpha", "K_beta"):
            man = ctx.manufacturer(k)
            if k in p:
                e = p[k]
                s = e.std
                pct = f", {100 * (e.value / man - 1):+.1f} % against the manufacturer's " \
                      f"{man:g} /deg" if man else ""
                zz = f" ({abs(e.value - man) / s:.1f} std)" if man and s else ""
                text.append(f"The sensitivity {k} is {fmt_pm(e.value, s, '/deg')}{pct}{zz}.")
        text += _vane_sentences(p)
        delayed = DELAYED_VANES if ctx.vanes else DELAYED
        for k, e in p.items():
            if k.startswith("tau_"):
                ms, s = 1000 * e.value, None if e.std is None else 1000 * e.std
                ch = delayed.get(k[4:], RECORDED.get(k[4:], k[4:]))
                text.append(f"The recorded {ch} signal {'lags' if ms > 0 else 'leads'} by "
                            f"{fmt_pm(abs(ms), s, 'ms')}.")
        for k in ("bias_pda", "bias_pdb"):
            if k in p:
                text.append(f"The {k[5:]} difference pressure has a bias of "
                            f"{fmt_pm(p[k].value, p[k].std, 'Pa')}.")
        text += _imu_sentences(p)
    if wb is not None and wb.airspeed_only:
        p = wb.parameters
        scale = next((f"{n} = {fmt_pm(p[n].value, p[n].std)}" for n in ("C_p1", "K_V")
                      if n in p), None)
        if scale is not None:
            text.append(f"From GPS velocity and the recorded airspeed: {scale}"
                        + (f", offset C_p0 = {fmt_pm(p['C_p0'].value, p['C_p0'].std, 'Pa')}"
                           if "C_p0" in p else "")
                        + ("; the scale is determined (enough turning)." if wb.scale_committed
                           else f"; {wb.status}: the scale is not to be used."))
    if wb is not None and est is not None:
        for k, c in (("K_alpha", "C_A1"), ("K_beta", "C_B1")):
            if k in est.parameters and c in wb.parameters:
                inv, s_inv = ratio_estimate(wb.parameters[c])
                e = est.parameters[k]
                s = math.hypot(s_inv, e.std or 0.0)
                z = (inv - e.value) / s if s > 0 and math.isfinite(s) else math.nan
                text.append(f"The wind box gives 1/{c} = {fmt_pm(inv, s_inv, '/deg')}; with "
                            f"{k} = {fmt_pm(e.value, e.std, '/deg')} from the output "
                            f"error method the two {_agreement(z)}.")
    if dg is not None:
        f = dg.findings
        if not f:
            text.append("The diagnosis found no missing effect: the starting model explains "
                        "the data.")
        else:
            text.append(f"The diagnosis found {len(f)} missing effect(s): " + "; ".join(
                e.name + (f" ({fmt_pm(e.value, e.std, e.unit)})" if e.value is not None
                          else "") for e in f) + ".")
            if est is not None:
                text += _findings_against_estimates(f, est.parameters)
    missing = [s.title for s in sections if s.status == "not run"]
    if missing:
        text.append("Not run, hence not concluded on: " + ", ".join(missing) + ".")
    return Section("conclusions", "Conclusions", "complete", tuple(text))


def versions() -> list[tuple[str, str]]:
    """``(name, version)`` of Python, the platform and the packages of :data:`PACKAGES`."""
    out = [("python", sys.version.split()[0]), ("platform", platform.platform())]
    for p in PACKAGES:
        try:
            out.append((p, metadata.version(p)))
        except metadata.PackageNotFoundError:
            out.append((p, "not installed"))
    return out


def _provenance(doc) -> str:
    prov = doc.get("provenance") if isinstance(doc, dict) else getattr(doc, "provenance",
                                                                       None)
    if prov is None:
        return ""
    if isinstance(prov, Mapping):
        if prov.get("command"):
            return str(prov["command"])
        return "; ".join(f"{k}={v}" for k, v in prov.items())
    return str(prov)


def reproducibility(ctx: Context, inputs: Sequence[InputFile], created: str) -> Section:
    """Versions, SHA-256 of every file read, the command lines and the date."""
    inp = ctx.inp
    text = [f"Made {created} with: {inp.command_line or '(library call)'}",
            f"Results folder: {inp.results_dir}; campaign: {inp.campaign_dir}; flyby folder: "
            f"{inp.flyby_dir if inp.flyby_dir is not None else 'none'}."]
    t_ver = Table("Software", ("package", "version"), tuple(versions()), key="repro_versions")
    t_files = Table("Input files (SHA-256)", ("role", "file", "bytes", "SHA-256"),
                    tuple((f.role, str(f.path), str(f.size), f.sha256) for f in inputs),
                    key="repro_files")
    rows = []
    for role in ("flybys", "position_error", "estimates", "windbox", "diagnosis"):
        if role == "windbox" and (not inp.campaign.maneuvers_of("windbox") or (
                role not in inp.results and not ctx.windbox_applicable())):
            continue
        have = role in inp.results
        prov = _provenance(inp.results.get(role))
        rows.append((role, ctx.command(role), "present" if have else "missing",
                     prov or "-"))
    rows.append(("report", inp.command_line or "-", "this document", "-"))
    t_cmd = Table("Command lines of the chain", ("step", "command", "result", "provenance "
                                                 "recorded in the file"), tuple(rows),
                  "The commands re-create the result files from the campaign and the site.",
                  "repro_commands")
    return Section("reproducibility", "Reproducibility", "complete", tuple(text),
                   (t_ver, t_files, t_cmd))
