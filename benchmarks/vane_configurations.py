"""What each flow-angle sensor configuration determines (issue 19): one simulated campaign,
recorded by every subset of the sensors.

The 6-DOF simulator's small campaign (2 dynamic maneuvers, a sideslip and an acceleration
run, 25 Hz) with a
five-hole probe and both vanes (vane truth: f_alpha 1.03, f_beta 0.97, bias_alpha 0.005 rad,
bias_beta -0.004 rad, no delay; probe: K 0.0819/deg at every Mach, biases 131 and 200 Pa,
delays 0.13 s, tau_q 0.05 s, no static position error), then the files rewritten
without the channels a configuration lacks (no [probe] table where the probe is gone) and
`flowangles calibrate` run with its default model (plus the terms named per configuration).
Prints per configuration the exit status, every estimate with its std and z against the
truth where the truth is one number, and the observability notes of estimates.json.

Run: ``python benchmarks/vane_configurations.py [--seed 51]`` (about 40 s wall).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from flowangles.simulation.config import SimulationConfig
from flowangles.simulation.io import write_simulation
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import build_campaign
from flyby.io.flightdata import read_flight_data, write_flight_csv

TRUTH = {"K_alpha": 0.0819, "K_beta": 0.0819, "tau_alpha": 0.13, "tau_q": 0.05,
         "bias_pdb": 200.0, "f_alpha": 1.03, "f_beta": 0.97, "bias_alpha": 0.005,
         "bias_beta": -0.004,
         "tau_beta": 0.13, "c_alpha_beta": 0.0, "c_beta_alpha": 0.0, "bias_ax": 0.03,
         "bias_ay": -0.02, "bias_az": 0.04, "bias_r": 0.0, "bias_pda": 131.0}
FIX_Q = ("--fix", "tau_q=0.05")   # pdyn hardly varies in this short campaign: tau_q +-0.4 s
# name: (channels dropped, keep the [probe] table, extra calibrate arguments)
CONFIGS = {
    "probe (pda, pdb)": (("alpha", "beta"), True, FIX_Q),
    "probe and vanes": ((), True, FIX_Q),
    "pda alone": (("pdb", "alpha", "beta"), True, FIX_Q),
    "both vanes": (("pda", "pdb"), False, ("--add", "c_alpha_beta", "c_beta_alpha")),
    "alpha vane alone": (("pda", "pdb", "beta"), False, ()),
    "beta vane alone": (("pda", "pdb", "alpha"), False, ()),
    "beta vane, no psi": (("pda", "pdb", "alpha", "psi"), False, ("--add", "bias_r")),
    "alpha vane, no psi": (("pda", "pdb", "beta", "psi"), False, ("--add", "bias_r")),
}


def _variant(src: Path, folder: Path, drop, probe: bool) -> None:
    folder.mkdir()
    text = (src / "campaign.toml").read_text()
    if not probe:
        text = re.sub(r"\[probe\][^\[]*", "", text)
    head, *blocks = text.split("[[maneuver]]")
    keep = [b for b in blocks if any(f'kind = "{k}"' in b for k in ("dynamic", "sideslip",
                                                                        "accel"))]
    (folder / "campaign.toml").write_text(head + "".join("[[maneuver]]" + b for b in keep))
    for f in src.glob("*.csv"):
        fd = read_flight_data(f, max_gap_factor=None)
        write_flight_csv(folder / f.name, {k: v for k, v in {**fd.channels, **fd.extra}.items()
                                           if k not in drop})


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=51)
    args = ap.parse_args()
    eff = SensorEffects(vanes="add", vane_f_alpha=1.03, vane_f_beta=0.97,
                        vane_bias_alpha=0.005, vane_bias_beta=-0.004, k_alpha_per_deg=(0.0819,),
                        k_alpha_mach=(0.0,), dp_noseboom=(0.0, 0.0, 0.0))
    cfg = SimulationConfig(seed=args.seed, effects=eff, rate_hz=25.0, small=True, n_dynamic=2)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        write_simulation(root / "sim", build_campaign(cfg), photos=False)
        for k, (name, (drop, probe, extra)) in enumerate(CONFIGS.items()):
            folder = root / f"c{k}"
            _variant(root / "sim" / "campaign", folder, drop, probe)
            proc = subprocess.run([sys.executable, "-m", "flowangles", "calibrate", str(folder),
                                   "--out", str(folder / "out"), "--no-figures", "--quiet",
                                   "--kinds", "dynamic,sideslip,accel", *extra],
                                  capture_output=True, text=True)
            print(f"{name}: exit {proc.returncode}")
            est = folder / "out" / "estimates.json"
            if not est.exists():
                print("   " + proc.stderr.strip().splitlines()[-1][:300])
                continue
            doc = json.loads(est.read_text())
            for p, v in doc["parameters"].items():
                probe = "pda" in doc["fit"]["residual_rms"] or "pdb" in doc["fit"]["residual_rms"]
                z = ("" if p not in TRUTH or (p in ("tau_alpha", "tau_beta") and not probe)
                     else f"  z {(v['value'] - TRUTH[p]) / v['std']:+.1f}")
                print(f"   {p:>12} = {v['value']:.5g} +- {v['std']:.2g}{z}")
            for o in doc.get("observability", []):
                std = "" if o["std"] is None else f" (std {o['std']:.2g})"
                print(f"   observability: {o['term']}: {o['status']}{std}")
            if proc.returncode == 1:
                print("   " + proc.stderr.strip().splitlines()[-1][:200])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
