"""Are the stated standard deviations of `calibrate` honest away from our defaults? (issue 14)

The 6-DOF simulator's small campaign (2 dynamic maneuvers and a sideslip; constant K so the
truth is one number; the noseboom position error corrected with its true coefficients) at
settings other than the defaults -- sensor noise 0.3x to 5x, recording rates 10 to 100 Hz
(and two diagnostic variants of 0.3x, see :data:`SETTINGS`) --
is calibrated with the default model for several seeds; per setting and parameter it prints
the RMS of z = (estimate - truth) / std over the seeds (honest: 0.8 to 1.2 with enough
seeds) and the largest |z|.

The basic static pressure ``pst`` (hence ``h`` and ``vtas``) is corrected to the c.g. as a
flight-test engineer would (``--static all``, the default): the basic position error
(``pst_position_error``, the simulator's true coefficients), the static ports' position
(``static_port_position_m``) and pressure against geometric height through the recorded
outside air temperature (``geometric_height``); ``--static none`` uses it as recorded (the
tables before issue 14's sixth session).

Run: ``python benchmarks/std_honesty_settings.py [--seeds 10] [--first-seed 500]
[--settings noise0.3,rate10] [--static none]`` (about 2 s CPU a seed and setting on this
machine; the simulator's seeds are ``first-seed`` onwards: 500-549 were looked at while the
std were made honest, 600-649 for the diagnosis of 0.3x, 650 onwards are held out).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from flowangles.calibration.calibrator import CalibrationConfig, calibrate

NOISE_FIELDS = ("noise_pda", "noise_pdb", "noise_pdyn", "noise_ptot", "noise_pst_nb",
                "noise_accel", "noise_gyro", "noise_attitude", "noise_qc_adc", "noise_pst")
_EVERY = {"quantization": False, "scale_oat": True}   # every noise scaled, no quantization
_EXACT_PST = {**_EVERY, "static_port_position": (0.0, 0.0, 0.0), "dp_basic": (0.0, 0.0, 0.0)}
SETTINGS = {
    "default": {}, "noise0.3": {"noise": 0.3}, "noise3": {"noise": 3.0},
    "noise5": {"noise": 5.0}, "rate10": {"rate": 10.0}, "rate25": {"rate": 25.0},
    "rate100": {"rate": 100.0},
    # diagnosis of 0.3x (issue 14): the same with the outside air temperature's noise scaled
    # too and no quantization, and then also with a basic static pressure pst (so h, vtas) free of
    # the ports' lever arm and position error (ports at the c.g., no basic position error)
    "noise0.3:every": {"noise": 0.3, "effects": _EVERY},
    "noise0.3:exact-pst": {"noise": 0.3, "effects": _EXACT_PST},
}


def _effects(scale: float, overrides=None):
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    over = dict(overrides or {})
    fields = NOISE_FIELDS + (("noise_oat",) if over.pop("scale_oat", False) else ())
    eff = dataclasses.replace(eff, **{f: getattr(eff, f) * scale for f in fields})
    return dataclasses.replace(eff, **over)


def run_setting(name: str, seeds: int, first: int = 500, static: str = "all"
                ) -> dict[str, np.ndarray]:
    import flowangles.simulation.simulator as sim

    spec = SETTINGS[name]
    eff = _effects(spec.get("noise", 1.0), spec.get("effects"))
    truth = {"K_alpha": 0.0819, "K_beta": eff.k_beta_per_deg[0], "bias_pda": eff.bias_pda,
             "bias_pdb": eff.bias_pdb, "tau_alpha": eff.tau_alpha, "tau_beta": eff.tau_beta,
             "tau_q": eff.tau_q, "bias_ax": eff.bias_accel[0], "bias_ay": eff.bias_accel[1],
             "bias_az": eff.bias_accel[2]}
    z: dict[str, list] = {}
    for s in range(seeds):
        cfg = sim.SimulationConfig(seed=first + s, effects=eff, small=True,
                                   rate_hz=spec.get("rate", 50.0))
        specs = [x for x in sim.default_campaign(cfg) if x.kind in ("dynamic", "sideslip")]
        man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
        corr = {} if static == "none" else {
            "pst_position_error": eff.dp_basic, "geometric_height": True,
            "static_port_position_m": eff.static_port_position}
        res = calibrate(man, CalibrationConfig(
            probe_position_m=tuple(eff.declared("probe")),
            imu_position_m=tuple(eff.declared("imu")), pst_nb_position_error=eff.dp_noseboom,
            **corr))
        for n in res.estimated:
            z.setdefault(n, []).append((res.value(n) - truth[n]) / res.std(n))
    return {k: np.asarray(v) for k, v in z.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=500,
                    help="simulator seeds first..first+seeds-1 (600 on: held out)")
    ap.add_argument("--settings", default=",".join(SETTINGS),
                    help=f"comma-separated among {', '.join(SETTINGS)}")
    ap.add_argument("--static", choices=("all", "none"), default="all",
                    help="correct pst (h, vtas) to the c.g.: position error, ports, "
                         "temperature (all), or use it as recorded (none)")
    args = ap.parse_args(argv)
    names = [s for s in args.settings.split(",") if s]
    bad = [s for s in names if s not in SETTINGS]
    if bad:
        ap.error(f"unknown settings {bad}; known: {', '.join(SETTINGS)}")
    t0, c0 = time.perf_counter(), time.process_time()
    table = {n: run_setting(n, args.seeds, args.first_seed, args.static) for n in names}
    params = list(next(iter(table.values())))
    print(f"RMS z (max |z|) over {args.seeds} seeds ({args.first_seed}-"
          f"{args.first_seed + args.seeds - 1}) of the small simulated campaign per setting, "
          f"pst corrections: {args.static}, "
          f"{time.process_time() - c0:.0f} s CPU ({time.perf_counter() - t0:.0f} s wall)")
    print(f"{'parameter':>10} | " + " | ".join(f"{n:^13}" for n in names))
    for p in params:
        cells = [f"{np.sqrt(np.mean(table[n][p] ** 2)):5.2f} ({np.max(np.abs(table[n][p])):4.1f})"
                 for n in names]
        print(f"{p:>10} | " + " | ".join(f"{c:^13}" for c in cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
