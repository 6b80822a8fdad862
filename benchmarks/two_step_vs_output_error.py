"""Two-step method (flight-path smoother, then Eq. 5) against output error, over seeds (issue 7).

Simulated dynamic maneuvers of the flight-test simulator (elevator 3-2-1-1, rudder and aileron
doublets at FL90-240, 55 s at 50 Hz) with GPS in every maneuver (as ``flowangles simulate
--gps-all``), still air, the simulator's probe (K = 0.0819/deg held constant over Mach here,
bias_pda 131 Pa, bias_pdb 200 Pa, delays 0.13/0.13/0.05 s) and noseboom position error
(corrected with its true coefficients by both methods). The IMU noise is the simulator's
(0.015 m/s^2, 5e-4 rad/s) and four times that. Both methods get the same maneuvers, geometry
and still-air assumption; the output error method its default model and standard deviations
(Morelli-Klein and propagated IMU noise), the two-step method the IMU noise as process noise.

Printed per noise level and method: the rms error over seeds of each parameter, the mean
reported std, rms(error/std) (1 for honest standard deviations), and the ratio of the output
error's rms error to the two-step's.

Run: .venv/bin/python benchmarks/two_step_vs_output_error.py [n_seeds] [n_maneuvers]
"""

import dataclasses
import os
import sys
import time

import numpy as np

from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.calibration.two_step import two_step_calibrate
from flowangles.calibration.two_step_filter import FlightPathFilterConfig
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import SimulationConfig, default_campaign, simulate_maneuvers

NAMES = ("bias_pda", "bias_pdb", "K_alpha", "K_beta", "tau_alpha", "tau_beta", "bias_az")
BASE = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
TRUTH = {"bias_pda": BASE.bias_pda, "bias_pdb": BASE.bias_pdb, "K_alpha": 0.0819,
         "K_beta": 0.0819, "tau_alpha": BASE.tau_alpha, "tau_beta": BASE.tau_beta,
         "bias_az": BASE.bias_accel[2]}


def cpu_s() -> float:
    """CPU seconds of this process and its waited-for children (os.times, user + system)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def campaign(seed: int, scale: float, n: int):
    eff = dataclasses.replace(BASE, noise_accel=BASE.noise_accel * scale,
                              noise_gyro=BASE.noise_gyro * scale)
    cfg = SimulationConfig(seed=seed, gps_all=True, effects=eff, n_dynamic=n)
    specs = [s for s in default_campaign(cfg) if s.kind == "dynamic"]
    man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, cfg)}
    noise = {**{c: eff.noise_accel for c in ("ax", "ay", "az")},
             **{c: eff.noise_gyro for c in ("p", "q", "r")}}
    cc = CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                           imu_position_m=tuple(eff.declared("imu")),
                           gps_antenna_m=tuple(eff.declared("gps")),
                           pst_nb_position_error=tuple(eff.dp_noseboom), still_air=True,
                           imu_noise=noise)
    fc = FlightPathFilterConfig(sigma_accel=eff.noise_accel, sigma_gyro=eff.noise_gyro,
                                sigma_attitude=eff.noise_attitude,
                                sigma_gps_velocity=eff.noise_gps_velocity)
    return man, cc, fc


def main(n_seeds: int = 6, n_maneuvers: int = 8) -> None:
    print(f"two-step vs output error: {n_seeds} seeds x {n_maneuvers} dynamic maneuvers "
          "(55 s, 50 Hz, GPS 5 Hz, still air)")
    for scale in (1.0, 4.0):
        rec = {"two-step": [], "output error": []}
        times = {k: 0.0 for k in rec}
        cpus = {k: 0.0 for k in rec}
        fails = {k: 0 for k in rec}
        for seed in range(n_seeds):
            man, cc, fc = campaign(100 + seed, scale, n_maneuvers)
            for label in rec:
                t0, c0 = time.perf_counter(), cpu_s()
                r = two_step_calibrate(man, cc, fc) if label == "two-step" else calibrate(man,
                                                                                          cc)
                times[label] += time.perf_counter() - t0
                cpus[label] += cpu_s() - c0
                fails[label] += not r.success
                rec[label].append([(r.value(n) - TRUTH[n], r.std(n)) for n in NAMES])
        print(f"\nIMU noise x{scale:g} (accelerometers {BASE.noise_accel * scale:.3g} m/s^2, "
              f"gyros {BASE.noise_gyro * scale:.3g} rad/s):")
        print(f"  {'parameter':10s} {'method':13s} {'rms error':>11s} {'mean std':>11s} "
              f"{'rms(e/std)':>10s} {'max|e|/std':>10s}")
        rms = {}
        for i, n in enumerate(NAMES):
            for label, rows in rec.items():
                a = np.array(rows)[:, i]
                rms[label, n] = np.sqrt(np.mean(a[:, 0] ** 2))
                z = a[:, 0] / a[:, 1]
                print(f"  {n:10s} {label:13s} {rms[label, n]:11.4g} {np.mean(a[:, 1]):11.4g} "
                      f"{np.sqrt(np.mean(z**2)):10.2f} {np.max(np.abs(z)):10.2f}")
        print("  rms error, output error / two-step: " + ", ".join(
            f"{n} {rms['output error', n] / rms['two-step', n]:.1f}x" for n in NAMES))
        print("  time per campaign: " + ", ".join(
            f"{k} {v / n_seeds:.1f} s wall, {cpus[k] / n_seeds:.1f} s CPU"
            for k, v in times.items())
            + "; not successful: " + ", ".join(f"{k} {v}" for k, v in fails.items()))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
