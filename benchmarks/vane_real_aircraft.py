"""A light aircraft's instruments over seeds (issue 19): is the calibration honest and does the
diagnosis name the installation effects on recordings it was not tuned on?

The recording of tests/test_vane_real_aircraft.py (6-DOF simulator: one angle-of-attack vane
on the left side of the fuselage with cross-coupling 0.22 to sideslip and a lag of 0.12 s, no
beta, no psi, 10 Hz without a clock column, load-factor accelerometers) for several seeds: per
seed the z = (estimate - truth) / std of `calibrate` with the installation terms, the f_alpha
and tau_alpha of the default vane model (without them), and the findings of `diagnose`; then
per parameter the RMS of z and the largest |z|. The test's thresholds were set on seed 41.

Run: ``python benchmarks/vane_real_aircraft.py [--seeds 41,42,43,44,45,46] [--no-diagnose]
[--rate 25] [--right]`` (``--right``: a vane on the right side, cross-coupling -0.30, lag
0.05 s, f_alpha 0.95, bias -0.01 rad)
(about 10 s of wall time a seed with the diagnosis, 25 s under load).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_vane_real_aircraft import ESTIMATE, TRUTH, _run, light_aircraft_campaign  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="41,42,43,44,45,46")
    ap.add_argument("--no-diagnose", action="store_true")
    ap.add_argument("--rate", type=float, default=10.0, help="recording rate [Hz]")
    ap.add_argument("--right", action="store_true",
                    help="the vane on the right side (cross-coupling -0.30, lag 0.05 s, "
                         "f_alpha 0.95, bias -0.01 rad): settings away from the test's")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    truth, vane = dict(TRUTH), (4.5, -1.4, 0.3)
    if args.right:
        truth.update(c_alpha_beta=-0.30, lag_alpha=0.05, f_alpha=0.95, bias_alpha=-0.01)
        vane = (3.8, 1.3, 0.2)
    zs: dict[str, list[float]] = {k: [] for k in truth}
    for seed in seeds:
        with tempfile.TemporaryDirectory() as tmp:
            folder = light_aircraft_campaign(Path(tmp), seed, rate_hz=args.rate, truth=truth,
                                             vane=vane)
            proc, doc = _run("calibrate", folder, Path(tmp) / "est", "--quiet", "--estimate",
                             ",".join(ESTIMATE))
            if proc.returncode != 0:
                print(f"seed {seed}: calibrate exit {proc.returncode}: {proc.stderr[-300:]}")
                continue
            par = doc["parameters"]
            z = {k: (par[k]["value"] - v) / par[k]["std"] for k, v in truth.items()}
            for k, v in z.items():
                zs[k].append(v)
            _, plain = _run("calibrate", folder, Path(tmp) / "plain", "--quiet", "--add",
                            "bias_p,bias_q,bias_r")
            pp = plain["parameters"]
            line = " ".join(f"{k}={v:+.2f}" for k, v in z.items())
            print(f"seed {seed}: z {line}")
            print(f"  without the installation terms: f_alpha {pp['f_alpha']['value']:.4f} "
                  f"+- {pp['f_alpha']['std']:.4f} (truth {truth['f_alpha']}), tau_alpha "
                  f"{pp['tau_alpha']['value']:.3f} +- {pp['tau_alpha']['std']:.3f} s")
            if not args.no_diagnose:
                proc, diag = _run("diagnose", folder, Path(tmp) / "diag")
                found = ", ".join(f"{f['effect']}:{f['channel']}={f['value']:.4g}+-"
                                  f"{f['std']:.2g}" for f in diag["findings"])
                amb = "; ".join(" or ".join(f"{c['effect']}:{c['channel']}"
                                            for c in a["candidates"])
                                for a in diag.get("ambiguous", []))
                print(f"  diagnose: {found}" + (f"; ambiguous: {amb}" if amb else ""))
    print("parameter        RMS z   max |z|")
    for k, v in zs.items():
        if v:
            a = np.asarray(v)
            print(f"{k:14s} {np.sqrt(np.mean(a**2)):7.2f} {np.max(np.abs(a)):8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
