"""Diagnose what the calibration model leaves out of a campaign: locate the mismatch (channel,
maneuver, time window, frequency band), name the missing physics from the catalog of
effects (time delays, sensor lags, lever-arm errors, K(Mach), gyro and accelerometer biases,
scale factors, wind, misalignment, upwash, static position error, zero shifts, turbulence),
model it, refit, and show the cost and the residuals before and after.

The starting model is the contract's (paper Eq. 4): K and bias of pda and pdb, the
accelerometer biases and the initial conditions of each maneuver, the probe at its declared
position, no time delays, still air, constant K (vanes: scale factor and bias of the
angles). Candidates are ranked by a score test against their signatures, each accepted only
when the likelihood gain is significant, BIC improves, its parameter is well determined
(|value| > 4 std, the std allowing for coloured residuals and integrated IMU noise) and it
lowers some channel's residual RMS by 3 % or more.

The channels are those calibrate fits: ``pdyn`` corrected by --position-error's noseboom fit,
``h`` and ``vtas`` made the c.g.'s by its basic fit and campaign.toml's ``[aircraft]
static_port_position_m`` (and geometric through ``oat``); diagnosis.json's provenance names
the corrections used.

Writes into --out: diagnosis.json (the contract's form plus ambiguous, unexplained and the
localisation tables) and the figures diagnosis_cost.png, diagnosis_localisation.png and
diagnosis_finding_<k>_<effect>_<channel>.png. Prints each finding as it is accepted.

Examples::

    flowangles diagnose sim/campaign --out diag
    flowangles diagnose sim/campaign --out diag --effects time_delay,sensor_lag
    flowangles diagnose sim/campaign --out diag --position-error results/position_error.json
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

NAME = "diagnose"
HELP = "name what the model leaves out (delays, lags, lever arm, K(Mach) ...) -> diagnosis.json"

_KINDS = ("dynamic", "sideslip", "accel", "windbox")


def _names(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {text!r}")
    return names


def _kinds(text: str) -> tuple[str, ...]:
    kinds = _names(text)
    bad = [k for k in kinds if k not in _KINDS]
    if bad:
        raise argparse.ArgumentTypeError(f"kinds must be among {', '.join(_KINDS)}, got "
                                         f"{text!r}")
    return kinds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("campaign_dir", type=Path, metavar="CAMPAIGN_DIR",
                   help="campaign folder (campaign.toml and the flight data)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: CAMPAIGN_DIR)")
    p.add_argument("--kinds", type=_kinds, default=("dynamic", "sideslip", "accel"),
                   metavar="KINDS", help="maneuver kinds to analyse, comma-separated (default "
                                         "dynamic,sideslip,accel; wind boxes fly in wind)")
    p.add_argument("--max-maneuvers", type=int, default=None, metavar="N",
                   help="analyse at most N maneuvers of the chosen kinds, evenly spread over "
                        "the campaign's list (a quicker look at a large campaign; the "
                        "diagnosis refits the model for every candidate effect)")
    p.add_argument("--position-error", type=Path, default=None, metavar="FILE",
                   help="position_error.json of 'flyby static': its noseboom correction "
                        "dp(V_cas) corrects pst_nb and hence pdyn before Eq. 4, its basic "
                        "one (if there) pst and hence h and vtas (as calibrate's)")
    p.add_argument("--start", type=_names, default=None, metavar="NAMES",
                   help="parameters of the starting model instead of the contract's "
                        "(names of estimates.json, comma-separated)")
    p.add_argument("--effects", type=_names, default=None, metavar="NAMES",
                   help="catalog effects to consider (default all), e.g. "
                        "time_delay,sensor_lag,lever_arm")
    p.add_argument("--alpha", type=float, default=0.01, metavar="P",
                   help="false-alarm probability per step over all candidates (default 0.01)")
    p.add_argument("--wald", type=float, default=4.0, metavar="K",
                   help="a parameter must exceed K standard deviations (default 4)")
    p.add_argument("--max-findings", type=int, default=6, metavar="N",
                   help="findings at most (default 6)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes refitting a step's candidates side by side (default 2, "
                        "1 on a one-core machine; the result is the same)")
    p.add_argument("--no-figures", action="store_true", help="do not draw the PNG figures")
    p.add_argument("--quiet", action="store_true", help="print only the findings and a summary")


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["flowangles", "diagnose", str(args.campaign_dir)]
    for opt in ("out", "position_error", "max_maneuvers"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt.replace('_', '-')}", str(getattr(args, opt))]
    for opt in ("kinds", "start", "effects"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt}", ",".join(getattr(args, opt))]
    argv += ["--alpha", f"{args.alpha:g}", "--wald", f"{args.wald:g}", "--max-findings",
             str(args.max_findings)]
    if args.no_figures:
        argv.append("--no-figures")
    return argv


def run(args: argparse.Namespace) -> int:
    from flowangles import __version__
    from flowangles.campaign import read_campaign
    from flyby.io.result_set import ResultSet

    if args.max_findings < 1:
        raise ValueError(f"--max-findings must be >= 1, got {args.max_findings}")
    if args.max_maneuvers is not None and args.max_maneuvers < 1:
        raise ValueError(f"--max-maneuvers must be >= 1, got {args.max_maneuvers}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    t0 = time.perf_counter()
    campaign = read_campaign(args.campaign_dir)
    out = args.out if args.out is not None else campaign.folder
    with ResultSet(out, NAME, software=f"flowangles {__version__}", argv=_argv(args),
                   campaign=campaign.path, campaign_name=campaign.name) as rs:
        result, written = _diagnose(args, campaign, rs, t0)
    for line in result.summary():
        print(f"  {line}")
    print(f"cost {result.initial_cost:.8g} -> {result.final_cost:.8g}; wrote "
          f"{written['diagnosis']} and {len(written) - 1} figures in "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


def _diagnose(args: argparse.Namespace, campaign, rs, t0: float):
    """Load, diagnose and write into the staging folder of `rs`: (result, final paths)."""
    from flowangles import __version__
    from flowangles.calibration.io import load_maneuvers
    from flowangles.commands.calibrate import (
        air_data_corrections,
        pressure_altitude_note,
        read_position_error_fits,
    )
    from flowangles.diagnosis.io import write_diagnosis
    from flowangles.diagnosis.plots import write_figures
    from flowangles.diagnosis.search import DiagnosisConfig, diagnose

    notes: list[str] = []
    maneuvers, kinds_of = load_maneuvers(campaign, args.kinds, notes)
    for note in notes:      # channels the data-compatibility checks left out, and why
        print(f"note: {note}", file=sys.stderr)
    if args.max_maneuvers is not None and len(maneuvers) > args.max_maneuvers:
        names = list(maneuvers)
        keep = {names[int(i)] for i in np.linspace(0, len(names) - 1, args.max_maneuvers)}
        maneuvers = {n: m for n, m in maneuvers.items() if n in keep}
        kinds_of = {n: k for n, k in kinds_of.items() if n in keep}
    pe, pb = read_position_error_fits(args.position_error)
    rs.add_inputs({"campaign": campaign.path, "position_error": args.position_error,
                   **{f"maneuver:{m}": campaign.maneuver(m).file for m in maneuvers}})
    a = campaign.aircraft
    port = None if a.static_port_position_m is None else tuple(
        float(x) for x in a.static_port_position_m)
    # as calibrate (calibration.io.calibration_config): geometric where every maneuver has oat
    geometric = port is not None and all("oat" in m for m in maneuvers.values())
    note = pressure_altitude_note(port, geometric)
    if note:
        notes.append(note)
        print(f"note: {note}", file=sys.stderr)
    config = DiagnosisConfig(
        probe_position_m=tuple(a.probe_position_m), imu_position_m=tuple(a.imu_position_m),
        gps_antenna_m=None if a.gps_antenna_m is None else tuple(a.gps_antenna_m),
        vane_position_m=None if a.vane_position_m is None else tuple(a.vane_position_m),
        k_alpha_per_deg=campaign.probe.k_alpha_per_deg or 0.079,
        k_beta_per_deg=campaign.probe.k_beta_per_deg or 0.079, start_estimate=args.start,
        effects=args.effects, alpha=args.alpha, wald_threshold=args.wald,
        max_findings=args.max_findings, pst_nb_position_error=pe, pst_position_error=pb,
        static_port_position_m=port, geometric_height=geometric,
        workers=args.workers or min(2, os.cpu_count() or 1),
        conventions=campaign.conventions,
        **({} if campaign.delay_margin_s is None else {"margin_s": campaign.delay_margin_s}))
    n = sum(len(m["t"]) for m in maneuvers.values())
    if not args.quiet:
        print(f"diagnosing {len(maneuvers)} maneuvers ({n} samples) from {campaign.path}",
              flush=True)
    result = diagnose(maneuvers, config, lambda e: _progress(e, args.quiet))
    provenance = {"notes": notes, "campaign": str(campaign.path), "campaign_name": campaign.name,
                  "maneuvers": [{"name": m, "kind": kinds_of[m],
                                 "file": str(campaign.maneuver(m).file)} for m in maneuvers],
                  **air_data_corrections(args.position_error, pe, pb, port, geometric),
                  "command": shlex.join(_argv(args)), "software": f"flowangles {__version__}",
                  "seconds": round(time.perf_counter() - t0, 3)}
    written = write_diagnosis(rs.staging, result, provenance)
    if not args.no_figures:
        written.update(write_figures(rs.staging, result))
    return result, rs.finals(written)


def _progress(event: dict, quiet: bool) -> None:
    kind = event["event"]
    if kind == "finding":
        f = event["finding"]
        print(f"finding: {f.effect} on {f.channel or '-'} = {f.value:.4g} +- {f.std:.2g} "
              f"{f.unit}; cost {f.cost_before:.8g} -> {f.cost_after:.8g}", flush=True)
    elif kind == "ambiguous":
        print(f"ambiguous: {event['ambiguity'].to_json()['explanation']}", flush=True)
    elif kind == "symptom":
        print(f"symptom: {event['symptom']['explanation']}", flush=True)
    elif quiet:
        return
    elif kind == "start":
        print(f"  starting model ({', '.join(event['spec'].shared)}): cost "
              f"{event['cost']:.8g}", flush=True)
    elif kind == "step":
        sig = ", ".join(c.key for c in event["significant"][:4]) or "none"
        print(f"  step at cost {event['cost']:.8g}: {len(event['significant'])} of "
              f"{event['n']} candidates significant ({sig})", flush=True)
    elif kind == "turbulence":
        print("  the residuals look like rough air: conservative tests", flush=True)
    elif kind in ("rejected", "withdrawn"):
        c = event["candidate"]
        print(f"  {kind}: {c.key} (Wald {event['wald']:.3g}, scaled LR {event['lr']:.3g}, "
              f"dBIC {event['delta_bic']:.3g})", flush=True)
