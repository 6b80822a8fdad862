"""Real flight data: the ATTAS test cases 33 and 22 of FVSysID against `flowangles calibrate`.

The recordings are those of Jategaonkar's book software (Flight Vehicle System Identification,
2nd ed.), public in the GitHub repository josemiguelbento/UAV-OAT-controlo, folder
RVJategaonkar_codes_2ed/flt_data. They are not ours and are not in this repository::

    git clone --depth 1 https://github.com/josemiguelbento/UAV-OAT-controlo
    .venv/bin/python benchmarks/attas_fvsysid.py UAV-OAT-controlo/RVJategaonkar_codes_2ed/flt_data

For each test case and each order of the maneuvers (Elv1 Ail1 Rud1 as FVSysID lists them, Ail1
Elv1 Rud1 and Rud1 Ail1 Elv1, whose clocks run out of order), the campaign files of
``benchmarks/attas/`` are copied into a temporary folder beside links to the data, the
`flowangles calibrate` command is run as a user runs it (whole-process wall time), and the
estimates are printed beside FVSysID's (``ml_oem2``, Octave 7.3, the published settings) with
z = (ours - FVSysID) / FVSysID's Cramer-Rao std (TC22: / our Cramer-Rao std, FVSysID's is not
published), and the residual RMS per channel beside FVSysID's. The estimation alone is timed
in-process (CPU), the median of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CASES = {
    "TC33": {"toml": HERE / "attas" / "tc33.toml", "fvsysid_s": "303-312",
             "files": ["fAttasElv1_pqrDot.asc", "fAttasAil1_pqrDot.asc",
                       "fAttasRud1_pqrDot.asc"],
             # FVSysID ml_oem2 estimates and Cramer-Rao std (issue 12)
             "reference": {
                 "bias_ax": (6.87139e-3, 4.98e-4), "bias_ay": (-2.57662e-3, 1.06e-3),
                 "bias_az": (8.41071e-2, 7.88e-4), "bias_p": (1.02616e-3, 7.83e-6),
                 "bias_q": (3.41163e-3, 4.04e-6), "bias_r": (9.93420e-4, 3.64e-6),
                 "f_alpha": (0.985579, 3.63e-3), "bias_alpha": (6.42130e-4, 1.60e-4),
                 "f_beta": (0.975537, 1.65e-3), "bias_beta": (-5.53593e-3, 3.90e-4),
                 "tau_alpha": (-1.17526e-2, 2.03e-3), "tau_beta": (-5.16556e-3, 1.02e-3),
                 "tau_psi": (3.37316e-2, 1.14e-3)},
             # residual variances (V, alpha, beta, phi, theta, psi, h), SI
             "variance": {"vtas": 1.4526e-2, "alpha": 3.4861e-6, "beta": 1.6206e-6,
                          "phi": 1.5218e-5, "theta": 3.2377e-6, "psi": 1.9059e-6,
                          "h": 9.1684}},
    "TC22": {"toml": HERE / "attas" / "tc22.toml", "fvsysid_s": "47-60",
             "files": ["fAttasElv1.mat", "fAttasAil1.mat", "fAttasRud1.mat"],
             "reference": {
                 "bias_ax": (9.23711e-3, None), "bias_ay": (2.43149e-4, None),
                 "bias_az": (9.60089e-2, None), "bias_p": (1.08367e-3, None),
                 "bias_q": (3.33630e-3, None), "bias_r": (1.00304e-3, None)},
             "variance": None},
}
ORDERS = {"Elv1 Ail1 Rud1": (0, 1, 2), "Ail1 Elv1 Rud1": (1, 0, 2),
          "Rud1 Ail1 Elv1": (2, 1, 0)}


def _campaign(case: dict, data: Path, order: tuple, folder: Path) -> Path:
    """The case's campaign.toml with its maneuvers in `order`, beside links to the data."""
    text = case["toml"].read_text(encoding="utf-8")
    head, *blocks = text.split("[[maneuver]]")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "campaign.toml").write_text(
        head + "".join("[[maneuver]]" + blocks[i] for i in order), encoding="utf-8")
    for f in case["files"]:
        link = folder / f
        if not link.exists():
            link.symlink_to((data / f).resolve())
    return folder


def _run(folder: Path) -> tuple[dict, float, int]:
    out = folder / "out"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "flowangles", "calibrate", str(folder),
                           "--out", str(out), "--no-figures", "--quiet"],
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"calibrate failed ({proc.returncode}):\n{proc.stderr}")
    return json.loads((out / "estimates.json").read_text()), wall, proc.returncode


def _estimation_cpu(folder: Path, repeat: int) -> float:
    from flowangles.calibration.calibrator import calibrate
    from flowangles.calibration.io import calibration_config, load_maneuvers
    from flowangles.campaign import read_campaign

    camp = read_campaign(folder)
    man, _ = load_maneuvers(camp, ["dynamic"])
    cfg = calibration_config(camp, man)
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        calibrate(man, cfg)
        times.append(time.process_time() - t0)
    return float(np.median(times))


def _table(name: str, case: dict, runs: dict) -> float:
    ref = case["reference"]
    orders = list(runs)
    print(f"\n{name}: estimates, FVSysID and z per maneuver order "
          f"(z = (ours - FVSysID) / {'FVSysID' if name == 'TC33' else 'our'} Cramer-Rao std)")
    print(f"{'parameter':>11} {'FVSysID':>12} {'std_cr':>9} | "
          + " | ".join(f"{o:^24}" for o in orders))
    worst = 0.0
    for p, (v_ref, s_ref) in ref.items():
        cells = []
        for o in orders:
            par = runs[o][0]["parameters"][p]
            s = s_ref if s_ref is not None else par["std_cr"]
            z = (par["value"] - v_ref) / s
            worst = max(worst, abs(z))
            cells.append(f"{par['value']:12.6g} z={z:+5.2f}   ")
        s_show = s_ref if s_ref is not None else runs[orders[0]][0]["parameters"][p]["std_cr"]
        print(f"{p:>11} {v_ref:12.6g} {s_show:9.3g} | " + " | ".join(cells))
    if case["variance"]:
        rms = runs[orders[0]][0]["fit"]["residual_rms"]
        print("residual RMS (ours / FVSysID): " + ", ".join(
            f"{c} {rms[c]:.4g}/{np.sqrt(v):.4g}" for c, v in case["variance"].items()))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", help="the flt_data folder of the book software")
    ap.add_argument("--repeat", type=int, default=5, help="runs of the timed estimation")
    args = ap.parse_args(argv)
    data = Path(args.data_dir)
    if not (data / "fAttasElv1_pqrDot.asc").is_file():
        print(f"{data}: no ATTAS recordings here. Get them with\n"
              "  git clone --depth 1 https://github.com/josemiguelbento/UAV-OAT-controlo\n"
              "and give the folder UAV-OAT-controlo/RVJategaonkar_codes_2ed/flt_data.",
              file=sys.stderr)
        return 2
    os.environ.setdefault("MPLBACKEND", "Agg")
    worst = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, case in CASES.items():
            runs = {}
            for label, order in ORDERS.items():
                folder = _campaign(case, data, order, Path(tmp) / name / label.replace(" ", "_"))
                runs[label] = _run(folder)
            worst[name] = _table(name, case, runs)
            first = Path(tmp) / name / next(iter(ORDERS)).replace(" ", "_")
            cpu = _estimation_cpu(first, args.repeat)
            walls = [r[1] for r in runs.values()]
            codes = sorted({r[2] for r in runs.values()})
            print(f"{name}: largest |z| {worst[name]:.2f} over the three orders; exit status "
                  f"{', '.join(map(str, codes))}; estimation {cpu:.2f} s CPU (median of "
                  f"{args.repeat}); whole `flowangles calibrate` process {np.median(walls):.2f} s "
                  f"wall (median of 3) against FVSysID's {case['fvsysid_s']} s")
    return 0 if all(w <= 1.0 for w in worst.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
