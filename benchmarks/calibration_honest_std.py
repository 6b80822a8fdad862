"""Benchmark: are the standard deviations of ``flowangles calibrate`` honest? (issue 6)

The flight simulator's campaign (realistic sensors: IMU noise, quantization, delays, biases,
noseboom position error corrected with its true coefficients; constant K so that the truth is
one number) is calibrated with the default model for several seeds; per parameter it prints
the RMS and the largest |z| of the normalized errors ``z = (estimate - truth) / std`` with the
reported std, with each of its two components (Morelli-Klein from the residuals; propagated
IMU noise plus the white residual floor) and with the plain Cramer-Rao bound. Honest: RMS z
near 1, no |z| above 3.5.

Run: ``python benchmarks/calibration_honest_std.py [--seeds 20] [--full] [--gps]`` (default:
the small campaign, 2 dynamic maneuvers and 1 sideslip; --full: the default 32 dynamic and 6
sideslips, some minutes; --gps: GPS velocities recorded in every maneuver and the air declared
still, which pins the absolute sideslip and so bias_pdb -- with a free wind per maneuver a
constant crosswind and a sideslip bias cannot be told apart in a straight maneuver).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flowangles.calibration import CalibrationConfig, calibrate


def main(seeds: int, full: bool, gps: bool = False) -> None:
    import flowangles.simulator as sim
    from flowangles.sensors import SensorEffects

    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    truth = {"K_alpha": 0.0819, "K_beta": eff.k_beta_per_deg[0], "bias_pda": eff.bias_pda,
             "bias_pdb": eff.bias_pdb, "tau_alpha": eff.tau_alpha, "tau_beta": eff.tau_beta,
             "tau_q": eff.tau_q, "bias_ax": eff.bias_accel[0], "bias_ay": eff.bias_accel[1],
             "bias_az": eff.bias_accel[2]}
    z: dict[str, dict[str, list]] = {k: {} for k in ("std", "residual_colour", "input_noise",
                                                     "cr")}
    err: dict[str, list] = {}
    t0, samples = time.perf_counter(), 0
    for s in range(seeds):
        cfg = sim.SimulationConfig(seed=100 + s, effects=eff, small=not full,
                                   n_dynamic=32 if full else 2, gps_all=gps)
        specs = [x for x in sim.default_campaign(cfg) if x.kind in ("dynamic", "sideslip")]
        man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
        res = calibrate(man, CalibrationConfig(
            probe_position_m=tuple(eff.declared("probe")),
            imu_position_m=tuple(eff.declared("imu")), pst_nb_position_error=eff.dp_noseboom,
            gps_antenna_m=tuple(eff.declared("gps")) if gps else None, still_air=gps))
        samples = res.t.size
        e = res.estimation
        for n in res.estimated:
            i = e.names.index(n)
            d = e.params[i] - truth[n]
            err.setdefault(n, []).append(d)
            for key, std in (("std", e.std), ("cr", e.std_cr),
                             ("residual_colour", e.std_parts["residual_colour"]),
                             ("input_noise", e.std_parts["input_noise"])):
                z[key].setdefault(n, []).append(d / std[i])
    print(f"{seeds} seeds of the {'full' if full else 'small'} simulated campaign"
          f"{' with GPS, still air' if gps else ''} "
          f"({len(man)} maneuvers, {samples} samples each), {time.perf_counter() - t0:.0f} s")
    print(f"{'parameter':>10} {'RMS err':>10} {'RMS z':>6} {'max|z|':>7} | {'RMS z MK':>8} "
          f"{'RMS z IMU':>9} {'RMS z CR':>8}")
    for n in z["std"]:
        a = np.array(z["std"][n])

        def rms(x):
            return float(np.sqrt(np.mean(np.square(x))))
        print(f"{n:>10} {rms(err[n]):>10.3g} {rms(a):>6.2f} {np.abs(a).max():>7.2f} | "
              f"{rms(z['residual_colour'][n]):>8.2f} {rms(z['input_noise'][n]):>9.2f} "
              f"{rms(z['cr'][n]):>8.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--gps", action="store_true")
    args = ap.parse_args()
    main(args.seeds, args.full, args.gps)
