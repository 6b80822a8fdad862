"""Wind-box calibration: the error-state Kalman filter and smoother of the paper (Eq. 11-12)
on the wind-box maneuvers of a campaign.

Reads campaign.toml and its wind-box maneuvers (GPS position required; GPS held between fixes
is reduced to the fixes by its gps_time column). With an output error result (--estimates, or
an estimates.json in --out) its pda/pdb biases are held in Eq. 12 and its delays are at hand
for --delays fixed; --paper-form holds the biases at zero as the paper did.

Writes into --out: windbox.json (C_A0, C_A1, C_B0, C_B1 [deg], C_p0 [Pa], C_p1 [-], the wind
[m/s], per maneuver, innovation statistics, the cross-check 1/C_A1 against K_alpha),
windbox_timehistories.npz (measured and reconstructed, for the report) and PNG figures.

Airspeed only (a pitot-static aircraft, no five-hole probe; chosen by itself when no wind-box
maneuver records pda and pdb): the airspeed scale and offset (Eq. 11 on pdyn with pst and oat,
else K_V and V_0 on vtas) and the wind from GPS velocity on circles, loiters or boxes, with the
heading coverage; exit 1 with the result written when the turning was not enough to trust the
scale (flowangles/windbox/pitot_wind.py, pitot_wind_io.py).

Examples::

    flowangles windbox sim/campaign --out results
    flowangles windbox uav/campaign --out results --airspeed-only --sideslip zero
    flowangles windbox sim/campaign --out results --estimates results/estimates.json --delays fixed
    flowangles windbox sim/campaign --out results --paper-form --delays none
    flowangles windbox sim/campaign --out results --position-error results/position_error.json

With --position-error, position_error.json's basic fit corrects the recorded pst (and h,
vtas) before Eq. 11's Mach number, and campaign.toml's [aircraft] static_port_position_m moves
it from the ports to the c.g., as calibrate does; windbox.json's inputs name both.
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "windbox"
HELP = "wind-box calibration by Kalman filter and smoother -> windbox.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("campaign_dir", type=Path, metavar="CAMPAIGN_DIR",
                   help="campaign folder (campaign.toml and the flight data)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for windbox.json, windbox_timehistories.npz and the figures")
    p.add_argument("--estimates", type=Path, default=None, metavar="FILE",
                   help="output error result estimates.json (default: DIR/estimates.json if "
                        "there): its bias_pda, bias_pdb are held, its tau_alpha, tau_beta used "
                        "by --delays fixed")
    p.add_argument("--delays", choices=("auto", "profile", "none", "fixed"), default="auto",
                   help="time delays of pda, pdb: auto (default: the output error's from "
                        "estimates.json when it has them, else the profile), the filter's "
                        "likelihood profile (a delay adopted only when significant), none, or "
                        "fixed at the output error's")
    p.add_argument("--position-error", type=Path, default=None, metavar="FILE",
                   help="position_error.json of 'flyby static': its basic fit (if there) "
                        "corrects pst (and h, vtas) before Eq. 11, as calibrate's; "
                        "[aircraft] static_port_position_m moves it from the ports to the "
                        "c.g.")
    p.add_argument("--delay-grid", type=_grid, default=None, metavar="T0,T1,...",
                   help="delays [s] of the likelihood profile (default -0.1,-0.05,...,0.3)")
    p.add_argument("--paper-form", action="store_true",
                   help="the paper's Eq. 12: no pda/pdb biases (held at zero)")
    p.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    a = p.add_argument_group("airspeed only (pitot-static, no five-hole probe)")
    a.add_argument("--airspeed-only", action="store_true",
                   help="airspeed scale/offset and wind from GPS velocity (default when no "
                        "wind-box maneuver records pda and pdb)")
    a.add_argument("--sideslip", choices=("none", "zero", "measured"), default="none",
                   help="sideslip assumption: none (the airspeed magnitude alone, default), "
                        "zero (beta = 0 + an offset: coordinated flight) or measured (the "
                        "recorded beta + an offset)")
    a.add_argument("--airspeed-offset", choices=("auto", "estimate", "hold"), default="auto",
                   help="C_p0 (V_0): estimate, hold at 0, or auto (estimated when the speed "
                        "varies by 5 %% or more)")
    a.add_argument("--wind-drift", type=float, default=None, metavar="M/S/SQRT(S)",
                   help="the wind a random walk of this density (default: constant)")
    a.add_argument("--wind-knot", type=float, default=60.0, metavar="S",
                   help="spacing of the random-walk wind's knots [s] (default 60)")
    a.add_argument("--min-heading-coverage", type=float, default=270.0, metavar="DEG",
                   help="heading coverage needed to commit the scale (default 270 deg)")


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["flowangles", "windbox", str(args.campaign_dir), "--out", str(args.out),
            "--delays", args.delays]
    for opt in ("estimates", "position_error"):
        if getattr(args, opt, None) is not None:
            argv += [f"--{opt.replace('_', '-')}", str(getattr(args, opt))]
    if args.delay_grid is not None:
        argv += ["--delay-grid", ",".join(f"{d:g}" for d in args.delay_grid)]
    argv += [f for f, on in (("--paper-form", args.paper_form),
                             ("--no-figures", args.no_figures),
                             ("--airspeed-only", args.airspeed_only)) if on]
    argv += ["--sideslip", args.sideslip, "--airspeed-offset", args.airspeed_offset,
             "--wind-knot", f"{args.wind_knot:g}", "--min-heading-coverage",
             f"{args.min_heading_coverage:g}"]
    if args.wind_drift is not None:
        argv += ["--wind-drift", f"{args.wind_drift:g}"]
    return argv


def _grid(text: str) -> tuple[float, ...]:
    try:
        g = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected delays in s separated by commas, got "
                                         f"{text!r}") from None
    if (len(g) < 4 or any(b <= a for a, b in zip(g, g[1:], strict=False))
            or not g[0] <= 0.0 <= g[-1] or max(abs(x) for x in g) > 5.0):
        raise argparse.ArgumentTypeError(f"expected at least 4 increasing delays within +-5 s "
                                         f"that span 0, got {text!r}")
    return g


def run(args: argparse.Namespace) -> int:
    from flowangles import __version__
    from flowangles.campaign import read_campaign
    from flowangles.windbox.io import (
        DEFAULT_DELAY_GRID,
        WindboxInputs,
        WindboxMethod,
        run_windbox,
    )
    from flowangles.windbox.plots import write_figures
    from flyby.io.result_set import ResultSet

    camp = read_campaign(args.campaign_dir, check_files=False)
    if args.airspeed_only or _no_probe(args):
        return _run_airspeed_only(args, camp)
    with ResultSet(args.out, NAME, software=f"flowangles {__version__}", argv=_argv(args),
                   campaign=camp.path, campaign_name=camp.name) as rs:
        r = run_windbox(args.campaign_dir, args.out,
                        WindboxInputs(args.estimates, args.position_error),
                        WindboxMethod(args.delays, args.paper_form,
                                      args.delay_grid or DEFAULT_DELAY_GRID), result_set=rs)
        files = dict(r.files)
        if not args.no_figures:
            files.update((p.stem, p) for p in write_figures(rs.staging, r.result))
    files = rs.finals(files)
    for note in r.notes:
        print(f"note: {note}")
    p = r.result.parameters
    for m in r.result.maneuvers:
        e, n = m.estimates, m.nis_statistics
        print(f"{m.name}: C_A1 {e['C_A1'].value:.3f} +- {e['C_A1'].std:.3f} deg, C_B1 "
              f"{e['C_B1'].value:.3f} +- {e['C_B1'].std:.3f} deg, tau_alpha {m.tau_alpha:.3f} s, "
              f"tau_beta {m.tau_beta:.3f} s, mean NIS {n['mean']:.2f} "
              f"[{n['lower']:.2f}, {n['upper']:.2f}], {m.message}")
    print("combined: " + ", ".join(f"{k} {p[k].value:.4g} +- {p[k].std:.2g} {p[k].unit}"
                                    for k in p))
    for k, c in r.document["cross_check"].items():
        w = c["windbox"]
        line = f"cross-check {k}: wind box {w['value']:.5f} +- {w['std']:.5f} /deg ({w['from']})"
        if "output_error" in c:
            o = c["output_error"]
            line += (f", output error {o['value']:.5f} +- {o['std']:.5f} /deg, difference "
                     f"{c['difference']:+.5f} ({c['z']:+.1f} std)")
        print(line)
    print(f"wrote {files['windbox']}")
    print(f"wrote {files['timehistories']}")
    n_fig = len(files) - 2
    if n_fig:
        print(f"wrote {n_fig} figures into {args.out}")
    if not r.result.success:
        print(f"flowangles windbox: not successful: {r.result.message}")
        return 1
    return 0


def _no_probe(args: argparse.Namespace) -> bool:
    from flowangles.campaign import read_campaign
    from flowangles.windbox.pitot_wind_io import airspeed_only

    return airspeed_only(read_campaign(args.campaign_dir))


def _run_airspeed_only(args: argparse.Namespace, camp) -> int:
    """The airspeed-and-wind calibration (pitot-static, no flow angles) -> windbox.json."""
    from flowangles import __version__
    from flowangles.windbox.pitot_wind import PitotWindConfig
    from flowangles.windbox.pitot_wind_io import run_pitot_wind
    from flowangles.windbox.pitot_wind_plots import write_figures
    from flyby.io.result_set import ResultSet

    why = ("--airspeed-only" if args.airspeed_only else
           "no wind-box maneuver records pda and pdb")
    unused = [flag for flag, given in (("--estimates", args.estimates is not None),
                                       ("--delays", args.delays != "auto"),
                                       ("--delay-grid", args.delay_grid is not None),
                                       ("--paper-form", args.paper_form),
                                       ("--position-error",
                                        args.position_error is not None)) if given]
    ignored = ([f"{', '.join(unused)}: not used by the airspeed-only mode (they are options "
                "of the five-hole probe's Eq. 12)"] if unused else [])
    base = PitotWindConfig(sideslip=args.sideslip, offset=args.airspeed_offset,
                           wind_drift=args.wind_drift, wind_knot_s=args.wind_knot,
                           min_heading_coverage_deg=args.min_heading_coverage)
    with ResultSet(args.out, NAME, software=f"flowangles {__version__}", argv=_argv(args),
                   campaign=camp.path, campaign_name=camp.name) as rs:
        result, doc, files, notes = run_pitot_wind(
            args.campaign_dir, args.out, base, result_set=rs,
            notes=[f"airspeed only ({why}): airspeed scale and offset and the wind from GPS "
                   "velocity", *ignored])
        if not args.no_figures:
            files.update((p.stem, p) for p in write_figures(rs.staging, result))
    files = rs.finals(files)
    for note in notes:
        print(f"note: {note}")
    fits = [(m.maneuvers[0], m) for m in result.maneuvers]
    if len(fits) > 1:
        fits.append(("combined", result.combined))
    for label, m in fits:
        o = m.observability
        print(f"{label}: " + ", ".join(f"{k} {e.value:.5g} +- {e.std:.2g} {e.unit}"
                                       for k, e in m.parameters.items())
              + f"; heading coverage {o['heading_coverage_deg']:.0f} deg, {m.status}")
    print(f"wrote {files['windbox']}")
    print(f"wrote {files['timehistories']}")
    if len(files) > 2:
        print(f"wrote {len(files) - 2} figures into {args.out}")
    if not result.success:
        print(f"flowangles windbox: not successful: {result.combined.status}: "
              f"{result.combined.message}")
        return 1
    return 0
