"""Airspeed scale and offset and the wind from GPS and a pitot-static airspeed (issue 18):
truth recovered and the std honest over seeds, and the turning that is not enough flagged.

Each seed flies the 6-DOF simulator's wind box of the small campaign (414 s, four 90-deg
turns at 2.5 deg/s, accelerations by 15 m/s and +-6 deg sideslips on the legs, wind 8 m/s
from 240 deg, 20 Hz, GPS 5 Hz held with gps_time), the noseboom's position error off and an
Eq. 11 error on pdyn (C_p0 = 20 Pa, C_p1 = 0.08, about 4 % on the airspeed), or K_V = 1.04,
V_0 = 0.5 m/s on vtas (the static sources exact). Settings: ``pdyn`` (sideslip not used),
``pdyn_beta0`` (beta = 0 with its offset), ``vtas`` (offset held: K_V against K_V +
V_0/mean(vtas)), ``light`` and ``moderate`` (Dryden turbulence: the offset is then held,
gusts making more than 5 % of the recorded airspeed's variance). K_V is the scale at the
mean recorded condition, its truth from the Eq. 11 truth there. Per setting: RMS, largest
|z| and mean of z = (estimate - truth)/std per parameter, the scale committed, the offset
held; then the box cut to its first 38 s (a straight leg), 160 s (half), 230 s (three
quarters) and whole: how many seeds each gives "not enough turning". The thresholds (270
deg, std(K_V) 0.005) were set on seeds 0-5, the AR(1) factor of the std chosen on seeds
100-115 (light turbulence: RMS z 1.3 with the Bartlett sandwich alone) and proven on
200-219; the default seeds here are 100-119.

Run: .venv/bin/python benchmarks/pitot_wind.py [--seeds 20] [--first-seed 100]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from flowangles.windbox.pitot_wind import PitotWindConfig, fit_pitot_wind, pitot_wind_data  # noqa: E402

C_P0, C_P1, K_V, V_0 = 20.0, 0.08, 1.04, 0.5
SETTINGS = {"pdyn": {}, "pdyn_beta0": {"sideslip": "zero"}, "vtas": {"form": "vtas"},
            "light": {"turbulence": "light"}, "moderate": {"turbulence": "moderate"}}
CUTS = {"straight 38 s": 38.0, "half 160 s": 160.0, "3/4 230 s": 230.0, "whole": 1e9}


def box(seed: int, turbulence: str = "none"):
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    # the static sources exact (no position error, the basic ports at the c.g.): the truth
    # of the Eq. 11 error put on pdyn (and of K_V, V_0 on vtas) is then exact
    eff = SensorEffects(dp_noseboom=(0.0, 0.0, 0.0), dp_basic=(0.0, 0.0, 0.0),
                        static_port_position=(0.0, 0.0, 0.0))
    cfg = sim.SimulationConfig(seed=seed, effects=eff, small=True, turbulence=turbulence)
    specs = [s for s in sim.default_campaign(cfg) if s.kind == "windbox"]
    m, _ = sim.simulate_maneuvers(specs, cfg)[0]
    ch = dict(m.channels)
    ch["pdyn"] = (ch["pdyn"] - C_P0) / (1.0 + C_P1)
    ch["vtas"] = (ch["vtas"] - V_0) / K_V
    gt = ch.pop("gps_time")
    return ch, gt, m.truth["wind_ned"], eff


def k_true(d) -> float:
    """The true K_V: corrected over recorded true airspeed at the mean recorded condition
    (as flowangles.windbox.pitot_wind reports it)."""
    from flowangles.windbox.airdata_navigation import true_airspeed

    if d.form == "vtas":
        return K_V + V_0 / float(np.mean(d.vtas))
    m = {c: np.array([np.mean(getattr(d, c))]) for c in ("pdyn", "pst", "oat")}
    v = true_airspeed(C_P0 + (1 + C_P1) * m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])[0]
    return float(v[0] / true_airspeed(m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])[0][0])


def run(seeds: int, first: int) -> None:
    c0 = time.process_time()
    rows, cut_rows, boxes = {}, {k: [] for k in CUTS}, {}
    for name, s in SETTINGS.items():
        z, committed, cpu, held = {}, 0, 0.0, 0
        for seed in range(first, first + seeds):
            key = (seed, s.get("turbulence", "none"))
            if key not in boxes:
                boxes[key] = box(*key)
            ch, gt, wind, eff = boxes[key]
            d = pitot_wind_data(ch, "wbx", gt, form=s.get("form"))
            # the simulator's vtas is the air data computer's, at the c.g.; pdyn the probe's
            cfg = PitotWindConfig(sideslip=s.get("sideslip", "none"),
                                  gps_antenna_m=eff.gps_antenna,
                                  pitot_position_m=(eff.probe_position if d.form == "pdyn"
                                                    else (0.0, 0.0, 0.0)))
            t0 = time.process_time()
            f = fit_pitot_wind([d], cfg)
            cpu += time.process_time() - t0
            committed += f.scale_committed
            truth = {"wind_n": wind[0], "wind_e": wind[1], "K_V": k_true(d)}
            if "C_p0" in f.parameters:
                truth.update(C_p0=C_P0, C_p1=C_P1)
            held += bool(f.held)
            for k, v in truth.items():
                z.setdefault(k, []).append((f.parameters[k].value - v) / f.parameters[k].std)
            if name == "pdyn":
                t = d.t - d.t[0]
                for cut, t1 in CUTS.items():
                    keep = t <= t1
                    part = pitot_wind_data({k: v[(ch["t"] - ch["t"][0]) <= t1]
                                            for k, v in ch.items()}, "cut",
                                           gt[(ch["t"] - ch["t"][0]) <= t1])
                    g = fit_pitot_wind([part], cfg)
                    cut_rows[cut].append((g.status, g.observability["heading_coverage_deg"],
                                          g.parameters["K_V"].std, int(keep.sum())))
        rows[name] = (z, committed, cpu / seeds, held)
    print(f"seeds {first}-{first + seeds - 1}; RMS z [max |z|] (mean z) of "
          "(estimate - truth)/std")
    print("| setting | scale committed | offset held | C_p0 | C_p1 | K_V | wind_n | wind_e | "
          "CPU per fit |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (z, com, cpu, held) in rows.items():
        cells = []
        for k in ("C_p0", "C_p1", "K_V", "wind_n", "wind_e"):
            if k in z:
                a = np.asarray(z[k])
                cells.append(f"{np.sqrt(np.mean(a**2)):.2f} [{np.max(np.abs(a)):.1f}] "
                             f"({np.mean(a):+.1f})")
            else:
                cells.append("-")
        print(f"| {name} | {com}/{seeds} | {held}/{seeds} | " + " | ".join(cells)
              + f" | {cpu * 1e3:.0f} ms |")
    print("\n| span of the box (pdyn) | not enough turning | heading coverage [deg] | "
          "std K_V |")
    print("|---|---|---|---|")
    for cut, r in cut_rows.items():
        flagged = sum(s == "not enough turning" for s, *_ in r)
        cov = [c for _, c, *_ in r]
        sk = [s for _, _, s, _ in r]
        print(f"| {cut} | {flagged}/{len(r)} | {min(cov):.0f}-{max(cov):.0f} | "
              f"{min(sk):.1e}-{max(sk):.1e} |")
    print(f"\nCPU {time.process_time() - c0:.0f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=100)
    a = ap.parse_args()
    run(a.seeds, a.first_seed)
