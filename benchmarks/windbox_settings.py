"""The wind-box filter on data it was not tuned to (issue 14): per setting, over seeds.

Each seed flies the 6-DOF simulator's wind box of the small campaign (414 s, calm air, wind 8
m/s from 240 deg, no delays, a constant K, no static position error, the pda/pdb biases held at
their truth as the output error gives them) at a setting other than ours -- sensor noise 0.3x
and 5x, recording rates 10 to 100 Hz, GPS at 1 or 10 Hz held between fixes, GPS at every sample,
no ``gps_time`` column -- and analyses it with ``flowangles windbox``'s defaults (noise from the
data: the inputs' white noise, the GPS noise by EM, the drift and the velocity noise by the
likelihood; the delay profile over -0.1..0.3 s). Per setting it prints the mean NIS (median over
the seeds) and how many boxes it left inside its bounds, the boxes with findings on this clean
data (turbulence / not white / NIS: should be none), the boxes where a delay was adopted (should
be none), and the RMS over the boxes of z = (estimate - truth) / std of each parameter (honest:
0.8-1.2; the truth of C_p0, C_p1 is the pdyn calibration that gives the true airspeed with the
recorded basic static pressure, :func:`pdyn_truth`; it was 0, 0 until issue 14's fourth session,
an error floor of C_p1 ~ 1.4e-4 that did not fall with the noise, RMS z 9 at 0.03x noise;
``noise0.3:converged`` takes instead where the method converges without noise: the same box at a
tenth of the noise (the same draws scaled) and the line through the two estimates taken to zero
noise (the errors are linear in the noise there; at 0.01x the filter failed with NaN airspeed
until issue 14's sixth session, an EM floor on the wrong axis): the ports' error is not a line
in pdyn, which Eq. 11 is; ``static`` and ``noise0.3:static`` give the filter the basic system's
position error and the ports' position, ``WindboxConfig.pst_position_error`` and
``static_port_position_m``, and the truth is then the pdyn calibration against the c.g.'s free
stream). Two wrong models close the table: the data with pda, pdb recorded 0.13 s late analysed
without delays, and the pda/pdb biases left out (held at 0): those should be caught (a finding,
or a delay found).

The std carry the measured factors of :data:`flowangles.windbox.STD_FACTORS`, which were set
from this table's seeds 0-19 without them; ``--first-seed 20`` gives the proof on other seeds.

Run: ``.venv/bin/python benchmarks/windbox_settings.py [--seeds 20] [--first-seed 20]
[--settings a,b]`` (1-6 s CPU a box on this machine; all settings, 20 seeds: about 25 min
wall on a busy machine).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from flowangles.windbox.airdata_navigation import gps_fixes
from flowangles.windbox.calibration import WindboxConfig, WindboxManeuver, calibrate_windbox
from flowangles.windbox.io import DEFAULT_DELAY_GRID, innovation_findings

PARAMS = ("C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1", "wind_n", "wind_e", "wind_d")
NOISE_FIELDS = ("noise_pda", "noise_pdb", "noise_pdyn", "noise_ptot", "noise_pst_nb",
                "noise_accel", "noise_gyro", "noise_attitude", "noise_qc_adc", "noise_pst",
                "noise_oat", "noise_gps_position", "noise_gps_velocity")
SETTINGS = {
    "default": {}, "noise0.3": {"noise": 0.3}, "noise5": {"noise": 5.0},
    "rate10": {"rate": 10.0}, "rate25": {"rate": 25.0}, "rate50": {"rate": 50.0},
    "rate100": {"rate": 100.0}, "gps1": {"gps": 1.0}, "gps10": {"gps": 10.0},
    "gps_every25": {"rate": 25.0, "gps": 25.0}, "no_gps_time": {"gps_time": False},
    "noise0.3:converged": {"noise": 0.3, "cp_truth": "converged"},
    "noise0.3:static": {"noise": 0.3, "static": True},
    "static": {"static": True},
    "wrong:delay_left_out": {"tau": 0.13, "delays": "none"},
    "wrong:bias_left_out": {"bias_held": 0.0},
}


def _effects(spec, seed: int = 0):
    """The setting's sensor effects; the attitude biases and the GPS antenna's declaration
    error drawn from the filter's prior (its std are posterior std: honest for errors the
    prior describes; with those errors exactly at the prior's mean the z would be small)."""
    from flowangles.simulation.sensors import SensorEffects
    from flowangles.windbox.calibration import DEFAULT_STATE_NOISE as SN

    rng = np.random.default_rng(9000 + seed)
    att = tuple(float(rng.normal(0.0, SN[n][0])) for n in ("bias_phi", "bias_theta", "bias_psi"))
    ant = tuple(float(rng.normal(0.0, SN[n][0])) for n in ("antenna_x", "antenna_y",
                                                               "antenna_z"))
    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,), tau_alpha=spec.get(
        "tau", 0.0), tau_beta=spec.get("tau", 0.0), tau_q=0.0, dp_noseboom=(0.0, 0.0, 0.0),
        gps_rate=spec.get("gps", 5.0), bias_attitude=att, gps_antenna_error=ant)
    s = spec.get("noise", 1.0)
    return dataclasses.replace(eff, **{f: getattr(eff, f) * s for f in NOISE_FIELDS})


def pdyn_truth(m, truth_at, eff, corrected: bool = False) -> tuple[float, float]:
    """The truth of C_p0 [Pa] and C_p1 [-] for this box: the airspeed ``a(oat) M(pdyn, pst)``
    takes the recorded basic static pressure, which senses the free stream at the ports' height
    plus their position error, while pdyn is the impact pressure at the probe (the noseboom's
    static at the probe). At a given Mach, qc is proportional to the static pressure, so the
    pdyn that gives the true airspeed is ``qc_probe * pst / p_probe``: its least-squares line
    on qc_probe over the box is the truth (``C_p0 = C_p1 = 0`` only with a perfect static
    system: here the ports 0.6 m below the c.g. and ``dp_basic`` give C_p1 ~ 1.4e-4).
    `corrected`: the filter was given the position error and the ports' position
    (``WindboxConfig.pst_position_error``, ``static_port_position_m``), so its pst is the
    c.g.'s free stream."""
    from flowangles.simulation.sensors import _hydrostatic, position_error, probe_flow
    from flyby.physics.airdata import cas_from_impact_pressure, impact_pressure_from_mach

    t = np.asarray(m.channels["t"], float)
    s = truth_at(t - t[0])
    rp = np.asarray(eff.probe_position, dtype=float)
    qc = probe_flow(s, rp, eff)["qc"]
    vcas = cas_from_impact_pressure(impact_pressure_from_mach(s.mach, s.pressure))
    pst = s.pressure if corrected else (s.pressure + _hydrostatic(s, eff.static_port_position)
                                        + position_error(eff.dp_basic, vcas))
    p_probe = s.pressure + _hydrostatic(s, rp)
    a = np.stack([np.ones_like(qc), qc], axis=1)
    c0, c1 = np.linalg.lstsq(a, qc * (pst / p_probe - 1.0), rcond=None)[0]
    return float(c0), float(c1)


def run_box(spec: dict, seed: int) -> dict:
    """One seed of one setting: the box's statistics and z per parameter."""
    import flowangles.simulation.simulator as sim

    eff = _effects(spec, seed)
    cfg = sim.SimulationConfig(seed=700 + seed, effects=eff, small=True,
                               windbox_rate_hz=spec.get("rate", 20.0))
    specs = [x for x in sim.default_campaign(cfg) if x.kind == "windbox"]
    m, truth_at = sim.simulate_maneuvers(specs, cfg)[0]
    ch = dict(m.channels)
    gt = ch.pop("gps_time")
    ch = gps_fixes(ch, gt if spec.get("gps_time", True) else None, m.spec.name)
    held = spec.get("bias_held")
    wcfg = WindboxConfig(
        gps_antenna_m=tuple(eff.declared("gps")), probe_position_m=tuple(eff.declared("probe")),
        k_alpha_per_deg=0.079, k_beta_per_deg=0.079,
        start={"bias_pda": eff.bias_pda if held is None else held,
               "bias_pdb": eff.bias_pdb if held is None else held},
        delay_grid=None if spec.get("delays") == "none" else DEFAULT_DELAY_GRID,
        **({"pst_position_error": tuple(eff.dp_basic),
            "static_port_position_m": tuple(eff.static_port_position)}
           if spec.get("static") else {}))
    c0 = time.process_time()
    res = calibrate_windbox([WindboxManeuver(m.spec.name, ch)], wcfg)
    cpu = time.process_time() - c0
    r = res.maneuvers[0]
    wind = m.truth["wind_ned"]
    cp0, cp1 = pdyn_truth(m, truth_at, eff, bool(spec.get("static")))
    if spec.get("cp_truth") == "converged":     # where the method converges without noise
        lo = 0.1 * spec.get("noise", 1.0)
        quiet = run_box({**spec, "cp_truth": None, "noise": lo}, seed)["values"]
        own = {p: r.estimates[p].value for p in ("C_p0", "C_p1")}
        cp0, cp1 = ((quiet[p] - 0.1 * own[p]) / 0.9 for p in ("C_p0", "C_p1"))
    truth = {"C_A0": 0.0, "C_A1": 1.0 / 0.0819, "C_B0": 0.0, "C_B1": 1.0 / eff.k_beta_per_deg[0],
             "C_p0": cp0, "C_p1": cp1, "wind_n": wind[0], "wind_e": wind[1], "wind_d": wind[2]}
    doc = res.to_windbox_json()
    return {"nis": r.nis_statistics, "white": r.whiteness["white"],
            "findings": [f["effect"] for f in innovation_findings(doc["maneuvers"])],
            "delays": (r.tau_alpha, r.tau_beta),
            "z": {p: (r.estimates[p].value - truth[p]) / r.estimates[p].std for p in PARAMS},
            "values": {p: r.estimates[p].value for p in PARAMS},
            "std": {p: r.estimates[p].std for p in PARAMS}, "noise": r.noise, "loglik": r.loglik,
            "cpu": cpu, "n": ch["t"].size}


def run_setting(name: str, seeds: int, first: int = 0) -> dict:
    boxes = [run_box(SETTINGS[name], s) for s in range(first, first + seeds)]
    z = {p: np.array([b["z"][p] for b in boxes]) for p in PARAMS}
    nis = np.array([b["nis"]["mean"] for b in boxes])
    return {"nis": float(np.median(nis)), "nis_in": sum(b["nis"]["consistent"] for b in boxes),
            "bounds": (float(np.median([b["nis"]["lower"] for b in boxes])),
                       float(np.median([b["nis"]["upper"] for b in boxes]))),
            "findings": sum(bool(b["findings"]) for b in boxes),
            "kinds": sorted({k for b in boxes for k in b["findings"]}),
            "delays": sum(any(d != 0.0 for d in b["delays"]) for b in boxes),
            "rms_z": {p: float(np.sqrt(np.mean(z[p] ** 2))) for p in PARAMS},
            "max_z": {p: float(np.max(np.abs(z[p]))) for p in PARAMS},
            "cpu": float(np.mean([b["cpu"] for b in boxes])), "n": len(boxes)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0,
                    help="seeds first..first+seeds-1 (the std factors were measured on 0-19)")
    ap.add_argument("--settings", default=",".join(SETTINGS),
                    help=f"comma-separated among {', '.join(SETTINGS)}")
    args = ap.parse_args(argv)
    names = [s for s in args.settings.split(",") if s]
    bad = [s for s in names if s not in SETTINGS]
    if bad:
        ap.error(f"unknown settings {bad}; known: {', '.join(SETTINGS)}")
    t0 = time.perf_counter()
    print(f"{'setting':>22} | {'mean NIS [bounds]':^22} | NIS in | findings | delays | "
          + " | ".join(f"{p:>6}" for p in PARAMS) + " | CPU/box")
    for n in names:
        r = run_setting(n, args.seeds, args.first_seed)
        k = f"{r['findings']}/{r['n']}" + (f" {','.join(r['kinds'])}" if r["kinds"] else "")
        print(f"{n:>22} | {r['nis']:6.3f} [{r['bounds'][0]:.2f}, {r['bounds'][1]:.2f}] | "
              f"{r['nis_in']:>2}/{r['n']:<3} | {k:>8} | {r['delays']:>2}/{r['n']:<3} | "
              + " | ".join(f"{r['rms_z'][p]:6.2f}" for p in PARAMS) + f" | {r['cpu']:.1f} s",
              flush=True)
    print(f"RMS z per parameter over the boxes, seeds {args.first_seed}.."
          f"{args.first_seed + args.seeds - 1}; {time.perf_counter() - t0:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
