"""Real flight data: `flowangles diagnose` on the ATTAS maneuvers of FVSysID test case 33.

From the starting model (vane scale factors and biases, accelerometer biases, initial
conditions; no gyro biases, no delays), in three maneuver orders, the diagnosis should name
what TC33 adds (the gyro biases, the heading delay of ~0.034 s) and reach FVSysID's residual
level; whatever it adds beyond TC33 is printed with its likelihood-ratio statistic and BIC
gain. How to get the data: see benchmarks/attas_fvsysid.py::

    .venv/bin/python benchmarks/attas_diagnosis.py UAV-OAT-controlo/RVJategaonkar_codes_2ed/flt_data
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from attas_fvsysid import CASES, ORDERS, _campaign

TC33_TERMS = {("gyro_bias", "p"), ("gyro_bias", "q"), ("gyro_bias", "r"),
              ("time_delay", "alpha"), ("time_delay", "beta"), ("time_delay", "psi")}


def _starting_model(case: dict, folder: Path) -> None:
    """Drop ``[model] estimate`` so that diagnose starts from its own starting model."""
    text = (folder / "campaign.toml").read_text(encoding="utf-8")
    text = re.sub(r"^estimate = \[.*?\]\n", "", text, flags=re.S | re.M)
    (folder / "campaign.toml").write_text(text, encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", help="the flt_data folder of the book software")
    args = ap.parse_args(argv)
    data = Path(args.data_dir)
    if not (data / "fAttasElv1_pqrDot.asc").is_file():
        print(f"{data}: no ATTAS recordings here; see benchmarks/attas_fvsysid.py for how to "
              "get them", file=sys.stderr)
        return 2
    case = CASES["TC33"]
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        for label, order in ORDERS.items():
            folder = _campaign(case, data, order, Path(tmp) / label.replace(" ", "_"))
            _starting_model(case, folder)
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "flowangles", "diagnose", str(folder),
                                   "--out", str(folder / "out"), "--no-figures", "--quiet"],
                                  capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if proc.returncode != 0:
                print(proc.stderr)
                return 1
            doc = json.loads((folder / "out" / "diagnosis.json").read_text())
            print(f"\norder {label}: {len(doc['findings'])} findings, cost "
                  f"{doc['initial_cost']:.1f} -> {doc['final_cost']:.1f}, {wall:.1f} s wall")
            found = set()
            for f in doc["findings"]:
                key = (f["effect"], f["channel"])
                found.add(key)
                t = f["tests"]
                beyond = "" if key in TC33_TERMS else "   (beyond TC33)"
                print(f"  {f['effect']:>12} {f['channel']:>6} = {f['value']:+.5g} +- "
                      f"{f['std']:.2g} {f['unit']}: cost drop {t['cost_drop']:.1f}, "
                      f"LR {t['lr']:.1f} (p {t['p_lr']:.1e}), BIC gain {t['delta_bic']:.1f}"
                      f"{beyond}")
            rms = doc["findings"][-1]["residual_rms_after"] if doc["findings"] else {}
            print("  residual RMS after (ours / FVSysID TC33): " + ", ".join(
                f"{c} {rms[c]:.4g}/{np.sqrt(v):.4g}" for c, v in case["variance"].items()
                if c in rms))
            gyro = {("gyro_bias", a) for a in "pqr"}
            psi = [f["value"] for f in doc["findings"]
                   if (f["effect"], f["channel"]) == ("time_delay", "psi")]
            hit = gyro <= found and psi and abs(psi[0] - 0.0337) < 0.005
            print(f"  gyro biases p, q, r and the psi delay named: {'yes' if hit else 'NO'}")
            ok = ok and bool(hit)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
