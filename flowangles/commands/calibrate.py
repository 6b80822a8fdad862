"""Calibrate the five-hole probe (or vanes) from the campaign's maneuvers by the output error
method: flight-path reconstruction of all maneuvers at once (paper Eq. 4-10).

The default model is the paper's Eq. 5: K_alpha, K_beta, bias_pda, bias_pdb, tau_alpha,
tau_beta, tau_q, the accelerometer biases and the initial conditions of every maneuver
(f_alpha, f_beta, bias_alpha, bias_beta for campaigns with vanes instead of pda, pdb).
[model] estimate of campaign.toml replaces it; --estimate replaces that, --add and --fix
change it. Writes into --out: estimates.json (the contract's layout, plus provenance),
fit_timehistories.npz (measured and model outputs, read by the report) and the figures
fit_<maneuver>.png, overview.png, sideslips.png, k_vs_mach.png.

Exit status 0 when the estimation converged to a plausible result; 1 when it did not converge,
or converged with a parameter at a bound, a channel the model does not explain (Theil's U above
0.5) or residuals far above their noise floor (the results are written all the same, with
"success": false and the problems named); 2 for bad input; 3 for an environment problem
(output folder unusable, disk full: nothing of the run is left, the previous results stay).

Examples::

    flowangles calibrate sim/campaign --out results
    flowangles calibrate sim/campaign --position-error results/position_error.json --out results
    flowangles calibrate sim/campaign --mach-bands 0.5,0.58 --add bias_p,bias_q,bias_r
    flowangles calibrate sim/campaign --fix tau_q=0.05 --kinds dynamic
    flowangles calibrate sim/campaign --method two-step --still-air   # needs GPS velocities

With --method two-step the flight path of each maneuver is first reconstructed by a Kalman
filter and smoother (IMU noise as process noise, GPS velocities as measurements), then Eq. 5
is fitted to the smoothed flow angles; on noisy IMUs it gives the biases more precisely.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

NAME = "calibrate"
HELP = "flow-angle calibration (output error or two-step) -> estimates.json"

_KINDS = ("dynamic", "sideslip", "accel", "windbox")


def _floats(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated Mach numbers, got "
                                         f"{text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError(f"expected at least one Mach number, got {text!r}")
    return vals


def _kinds(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in _KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(f"kinds must be among {', '.join(_KINDS)}, got "
                                         f"{text!r}")
    return kinds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("campaign_dir", type=Path, metavar="CAMPAIGN_DIR",
                   help="campaign folder (campaign.toml and the flight data)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: CAMPAIGN_DIR)")
    p.add_argument("--position-error", type=Path, default=None, metavar="FILE",
                   help="position_error.json of 'flyby static': its noseboom correction "
                        "dp(V_cas) corrects pst_nb and hence pdyn before Eq. 5, its basic "
                        "one (if there) pst and hence h and vtas")
    p.add_argument("--estimate", nargs="+", default=None, metavar="NAME",
                   help="parameters to estimate, replacing the default and [model] estimate "
                        "(names of estimates.json, comma- or space-separated)")
    p.add_argument("--add", nargs="+", default=[], metavar="NAME",
                   help="parameters to estimate in addition, e.g. bias_p,bias_q,bias_r "
                        "(gyro biases), scale_ax..scale_r (IMU scale factors, "
                        "u_m = (1 + scale) u + bias), tau_psi, or a vane's installation "
                        "terms c_alpha_beta (cross-coupling with sideslip) and lag_alpha "
                        "(its first-order lag, s)")
    p.add_argument("--fix", nargs="+", default=[], metavar="NAME[=VALUE]",
                   help="parameters to hold instead of estimating (at VALUE, SI units, or at "
                        "their start value: 0, the manufacturer's K)")
    p.add_argument("--kinds", type=_kinds, default=("dynamic", "sideslip"),
                   metavar="KINDS",
                   help="maneuver kinds to analyse, comma-separated, among dynamic, sideslip, "
                        "accel, windbox (default dynamic,sideslip, the paper's Fig. 10-11; "
                        "accel maneuvers are long and slow: they determine only tau_alpha - "
                        "tau_q, and their integrated IMU noise pulls that)")
    p.add_argument("--still-air", action="store_true",
                   help="no wind per maneuver with GPS velocities (wind held at zero)")
    p.add_argument("--mach-bands", type=_floats, default=None, metavar="M1,M2",
                   help="K_alpha, K_beta per Mach band split at these Mach numbers "
                        "(K_alpha_mach1 below M1, K_alpha_mach2 from M1 to M2, ...), as the "
                        "paper's separate Mach 0.6 analysis")
    p.add_argument("--biases-per-maneuver", action="store_true",
                   help="estimate the pda/pdb (or vane) biases of each maneuver separately")
    p.add_argument("--no-colored-correction", action="store_true",
                   help="report the plain Cramer-Rao bound as std (no correction for "
                        "coloured residuals)")
    p.add_argument("--method", choices=("output-error", "two-step"), default="output-error",
                   help="output-error (default; paper Eq. 6-10), or two-step: a Kalman "
                        "smoother reconstructs the flight path with the IMU noise as process "
                        "noise and GPS velocities as measurements, then Eq. 5 is fitted to "
                        "it (needs GPS velocities and gps_antenna_m)")
    p.add_argument("--max-iter", type=int, default=50, metavar="N",
                   help="Gauss-Newton iterations at most (default 50)")
    p.add_argument("--no-figures", action="store_true",
                   help="do not draw the PNG figures (nor fit the model without delays that "
                        "the fit figure compares with: a quicker run)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["flowangles", "calibrate", str(args.campaign_dir)]
    for opt in ("out", "position_error"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt.replace('_', '-')}", str(getattr(args, opt))]
    for opt in ("estimate", "add", "fix"):
        if getattr(args, opt):
            argv += [f"--{opt}", *getattr(args, opt)]
    argv += ["--kinds", ",".join(args.kinds), "--method", args.method]
    if args.mach_bands is not None:
        argv += ["--mach-bands", ",".join(f"{m:g}" for m in args.mach_bands)]
    for flag in ("still_air", "biases_per_maneuver", "no_colored_correction", "no_figures"):
        if getattr(args, flag):
            argv.append(f"--{flag.replace('_', '-')}")
    return argv


def run(args: argparse.Namespace) -> int:
    from flowangles import __version__
    from flowangles.calibration.fit_plausibility import fit_problems, fit_warnings
    from flowangles.campaign import read_campaign
    from flyby.io.result_set import ResultSet

    if args.max_iter < 1:
        raise ValueError(f"--max-iter must be >= 1, got {args.max_iter}")
    t0 = time.perf_counter()
    campaign = read_campaign(args.campaign_dir)
    out = args.out if args.out is not None else campaign.folder
    with ResultSet(out, NAME, software=f"flowangles {__version__}", argv=_argv(args),
                   campaign=campaign.path, campaign_name=campaign.name) as rs:
        result, written = _calibrate(args, campaign, rs, t0)
    est = result.estimation
    for name in result.estimated:
        i = est.names.index(name)
        print(f"  {name:>14} = {est.params[i]:.6g} +- {est.std[i]:.2g} "
              f"(Cramer-Rao {est.std_cr[i]:.2g})")
    for note in getattr(result, "observability", ()):   # no heading, no sideslip channel
        print(f"observability: {note.message}")
    print(f"wrote {written['estimates']} and {len(written) - 1} more files in "
          f"{time.perf_counter() - t0:.1f} s")
    if not result.success:
        print(f"flowangles calibrate: the estimation did not converge: {result.message}",
              file=sys.stderr)
        return 1
    for w in fit_warnings(result):
        print(f"warning: {w.message}")
    problems = fit_problems(result)
    if problems:
        print(f"flowangles calibrate: converged, but the result is not plausible "
              f"({len(problems)} problem{'s' if len(problems) > 1 else ''}; estimates.json says "
              "\"success\": false):", file=sys.stderr)
        for p in problems:
            print(f"  {p.message}", file=sys.stderr)
        return 1
    return 0


def read_position_error_fits(path: Path | None) -> tuple[tuple | None, tuple | None]:
    """The noseboom and the basic static system's fits ``(c0, c1, c2)`` of the
    ``position_error.json`` at `path` (checked as 'flyby static''s result; the noseboom fit
    required, the basic one None when the file has none); ``(None, None)`` without a file.
    The one reading of ``--position-error`` for ``calibrate`` and ``diagnose``."""
    from flowangles.calibration.io import read_basic_position_error, read_position_error
    from flyby.io.result_set import check_result_file

    if path is None:
        return None, None
    check_result_file(path, "static")
    return read_position_error(path), read_basic_position_error(path)


def pressure_altitude_note(port, geometric_height: bool) -> str | None:
    """The note when the static ports are declared but ``h`` cannot be made geometric."""
    if port is None or geometric_height:
        return None
    return ("h stays pressure altitude (not made geometric): not every maneuver records "
            "'oat', which [aircraft] static_port_position_m's correction of h to the c.g.'s "
            "geometric height needs")


def air_data_corrections(path: Path | None, noseboom, basic, port,
                         geometric_height: bool) -> dict:
    """The provenance entries naming the air data corrections used (estimates.json's
    ``options``, diagnosis.json's ``provenance``): ``position_error`` (its file and the
    noseboom and basic coefficients), ``static_port_position_m`` and ``geometric_height``."""
    return {"position_error": None if path is None else {
                "file": str(path),
                "noseboom_coefficients": None if noseboom is None else list(noseboom),
                "basic_coefficients": None if basic is None else list(basic)},
            "static_port_position_m": None if port is None else list(port),
            "geometric_height": bool(geometric_height)}


def _calibrate(args: argparse.Namespace, campaign, rs, t0: float):
    """Load, estimate and write into the staging folder of `rs`: (result, final paths)."""
    from flowangles import __version__
    from flowangles.calibration.calibrator import calibrate
    from flowangles.calibration.estimates_file import read_estimates
    from flowangles.calibration.fit_histories import fit_histories
    from flowangles.calibration.io import (
        calibration_config,
        fit_without_delays,
        load_maneuvers,
        write_calibration,
    )
    from flowangles.calibration.plots import write_figures

    notes: list[str] = []
    maneuvers, kinds_of = load_maneuvers(campaign, args.kinds, notes)
    for note in notes:      # channels the data-compatibility checks left out, and why
        print(f"note: {note}", file=sys.stderr)
    pe, pb = read_position_error_fits(args.position_error)
    rs.add_inputs({"campaign": campaign.path, "position_error": args.position_error,
                   **{f"maneuver:{m}": campaign.maneuver(m).file for m in maneuvers}})
    config = calibration_config(
        campaign, maneuvers, estimate=args.estimate, add=args.add, fix=args.fix,
        still_air=args.still_air, mach_bands=args.mach_bands,
        biases_per_maneuver=args.biases_per_maneuver, colored=not args.no_colored_correction,
        position_error=pe, basic_position_error=pb, max_iter=args.max_iter)
    note = pressure_altitude_note(config.static_port_position_m, config.geometric_height)
    if note:
        notes.append(note)
        print(f"note: {note}", file=sys.stderr)
    n = sum(len(m["t"]) for m in maneuvers.values())
    if not args.quiet:
        print(f"calibrating {len(maneuvers)} maneuvers ({n} samples) from {campaign.path}; "
              f"estimating {', '.join(config.estimate)}", flush=True)

    def progress(h: dict) -> None:
        print(f"  iteration {h['iteration']:2d}: cost {h['cost']:.8g}, largest step "
              f"{h['max_step_std']:.3g} std, {h['halvings']} step halvings", flush=True)

    if args.method == "two-step":
        from flowangles.calibration.two_step import two_step_calibrate

        result = two_step_calibrate(maneuvers, config)
        nodelay = None
    else:
        result = calibrate(maneuvers, config, progress=None if args.quiet else progress)
        # the fit without delays is drawn beside the fit (Fig. 8); no figures, no second fit
        nodelay = (fit_without_delays(maneuvers, kinds_of, config)
                   if result.success and not args.no_figures else None)
    provenance = {
        "notes": notes,
        "campaign": str(campaign.path), "campaign_name": campaign.name,
        "maneuvers": [{"name": m, "kind": kinds_of[m], "file": str(campaign.maneuver(m).file)}
                      for m in maneuvers],
        "options": {"kinds": list(args.kinds), "estimate": list(config.estimate),
                    "fixed": dict(config.start), "still_air": args.still_air,
                    "mach_bands": None if args.mach_bands is None else list(args.mach_bands),
                    "biases_per_maneuver": args.biases_per_maneuver,
                    "colored_correction": not args.no_colored_correction,
                    "method": args.method, "max_iter": args.max_iter,
                    **air_data_corrections(args.position_error, pe, pb,
                                           config.static_port_position_m,
                                           config.geometric_height)},
        "command": shlex.join(_argv(args)), "software": f"flowangles {__version__}",
        "seconds": round(time.perf_counter() - t0, 3),
    }
    histories = fit_histories(result, maneuvers, nodelay)
    written = write_calibration(rs.staging, result, histories, provenance)
    if not args.no_figures:     # drawn from what estimates.json says
        written.update(write_figures(rs.staging, histories,
                                     read_estimates(written["estimates"]), kinds_of))
    return result, rs.finals(written)
