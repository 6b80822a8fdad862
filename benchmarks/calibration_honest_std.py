"""Benchmark: are the standard deviations of ``flowangles calibrate`` honest? (issue 6)

The flight simulator's campaign (realistic sensors: IMU noise, quantization, delays, biases,
noseboom position error corrected with its true coefficients; constant K so that the truth is
one number) is calibrated with the default model for several seeds; per parameter it prints
the RMS and the largest |z| of the normalized errors ``z = (estimate - truth) / std`` with the
reported std, with each of its two components (Morelli-Klein from the residuals; propagated
IMU noise plus the white residual floor) and with the plain Cramer-Rao bound. Honest: RMS z
near 1, no |z| above 3.5.

The seeds run on a Dask LocalCluster (:func:`flowangles.batch.run_parallel`; ``--serial``
without). Run: ``python benchmarks/calibration_honest_std.py [--seeds 20] [--full] [--gps]
[--first-seed 100]`` (default:
the small campaign, 2 dynamic maneuvers and 1 sideslip; --full: the default 32 dynamic and 6
sideslips, some minutes; --gps: GPS velocities recorded in every maneuver and the air declared
still, which pins the absolute sideslip and so bias_pdb -- with a free wind per maneuver a
constant crosswind and a sideslip bias cannot be told apart in a straight maneuver).
``--method two-step`` calibrates by the two-step method (GPS in every maneuver, still air;
the step-1 accelerometer biases printed with the smoother's std), ``--noise 0.3`` scales every
sensor's noise (:data:`NOISE_FIELDS`), ``--rate 25`` the recording rate, ``--turbulence
light`` the simulator's turbulence. ``--static none`` leaves the basic static pressure (hence
``h`` and ``vtas``) as recorded instead of correcting it to the c.g. (position error, ports'
position, geometric height; as benchmarks/std_honesty_settings.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from flowangles.batch import run_parallel
from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.calibration.two_step import two_step_calibrate

NOISE_FIELDS = ("noise_pda", "noise_pdb", "noise_pdyn", "noise_ptot", "noise_pst_nb",
                "noise_accel", "noise_gyro", "noise_attitude", "noise_qc_adc", "noise_pst",
                "noise_gps_velocity", "noise_gps_position")
"""The sensor noise ``--noise`` scales (as benchmarks/std_honesty_settings.py, and GPS)."""


def _truth(eff) -> dict[str, float]:
    return {"K_alpha": 0.0819, "K_beta": eff.k_beta_per_deg[0], "bias_pda": eff.bias_pda,
            "bias_pdb": eff.bias_pdb, "tau_alpha": eff.tau_alpha, "tau_beta": eff.tau_beta,
            "tau_q": eff.tau_q, "bias_ax": eff.bias_accel[0], "bias_ay": eff.bias_accel[1],
            "bias_az": eff.bias_accel[2]}


def one_seed(job: tuple) -> dict:
    """Simulate and calibrate one seed: per parameter the error and the four std."""
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    seed, full, gps, *rest = job
    turbulence = rest[0] if rest else "none"
    method = rest[1] if len(rest) > 1 else "output-error"
    noise, rate = rest[2:4] if len(rest) > 3 else (1.0, 50.0)
    static = rest[4] if len(rest) > 4 else "all"
    two_step = method == "two-step"
    gps = gps or two_step                       # the smoother measures the GPS velocities
    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    eff = dataclasses.replace(eff, **{f: getattr(eff, f) * noise for f in NOISE_FIELDS})
    truth = _truth(eff)
    cfg = sim.SimulationConfig(seed=seed, effects=eff, small=not full,
                               n_dynamic=32 if full else 2, gps_all=gps, turbulence=turbulence,
                               rate_hz=rate)
    specs = [x for x in sim.default_campaign(cfg) if x.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
    cc = CalibrationConfig(
        probe_position_m=tuple(eff.declared("probe")),
        imu_position_m=tuple(eff.declared("imu")), pst_nb_position_error=eff.dp_noseboom,
        gps_antenna_m=tuple(eff.declared("gps")) if gps else None, still_air=gps,
        **({} if static == "none" else {"pst_position_error": eff.dp_basic,
                                        "static_port_position_m": eff.static_port_position,
                                        "geometric_height": True}))
    res = two_step_calibrate(man, cc) if two_step else calibrate(man, cc)
    e = res.estimation
    out = {"maneuvers": len(man), "samples": int(res.t.size), "params": {}}
    for n in res.estimated:
        i = e.names.index(n)
        out["params"][n] = (float(e.params[i] - truth[n]), float(e.std[i]), float(e.std_cr[i]),
                            float(e.std_parts["residual_colour"][i]),
                            float(e.std_parts["input_noise"][i]))
    for n, (v, s) in getattr(res, "imu_biases", {}).items():   # two-step: step-1 biases
        out["params"][n] = (float(v - truth[n]), float(s), float(s), float("nan"),
                            float("nan"))
    return out


def main(seeds: int, full: bool, gps: bool = False, workers: int | None = None,
         serial: bool = False, first_seed: int = 100, turbulence: str = "none",
         method: str = "output-error", noise: float = 1.0, rate: float = 50.0,
         static: str = "all") -> None:
    t0 = time.perf_counter()
    outs = run_parallel(one_seed, [(first_seed + s, full, gps, turbulence, method, noise, rate,
                                    static)
                                   for s in range(seeds)], workers=workers, serial=serial)
    failed = [o for o in outs if not o.ok]
    for o in failed:
        print(f"seed {first_seed + o.index}: {o.error}")
    done = [o.value for o in outs if o.ok]
    print(f"{len(done)} seeds ({first_seed}-{first_seed + seeds - 1}) of the "
          f"{'full' if full else 'small'} simulated campaign, {method}, noise {noise:g}x, "
          f"{rate:g} Hz, pst corrections {static}"
          f"{' with GPS, still air' if gps or method == 'two-step' else ''} "
          f"({done[0]['maneuvers']} maneuvers, "
          f"{done[0]['samples']} samples each), {time.perf_counter() - t0:.0f} s wall "
          f"({'serial' if serial else 'Dask LocalCluster'})")
    print(f"{'parameter':>10} {'RMS err':>10} {'RMS z':>6} {'max|z|':>7} | {'RMS z MK':>8} "
          f"{'RMS z IMU':>9} {'RMS z CR':>8}")

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x))))
    for n in done[0]["params"]:
        a = np.array([d["params"][n] for d in done])       # err, std, cr, MK, IMU
        z = a[:, 0] / a[:, 1]
        print(f"{n:>10} {rms(a[:, 0]):>10.3g} {rms(z):>6.2f} {np.abs(z).max():>7.2f} | "
              f"{rms(a[:, 0] / a[:, 3]):>8.2f} {rms(a[:, 0] / a[:, 4]):>9.2f} "
              f"{rms(a[:, 0] / a[:, 2]):>8.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--gps", action="store_true")
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--workers", type=int, default=None,
                    help="Dask LocalCluster workers (default: the cores)")
    ap.add_argument("--serial", action="store_true", help="one seed after the other, no Dask")
    ap.add_argument("--turbulence", default="none", help="the simulator's turbulence level")
    ap.add_argument("--method", choices=("output-error", "two-step"), default="output-error",
                    help="calibrate's method (two-step: GPS in every maneuver, still air)")
    ap.add_argument("--noise", type=float, default=1.0,
                    help="scale of every sensor's noise (NOISE_FIELDS)")
    ap.add_argument("--rate", type=float, default=50.0, help="recording rate [Hz]")
    ap.add_argument("--static", choices=("all", "none"), default="all",
                    help="correct pst (h, vtas) to the c.g. (all) or use it as recorded (none)")
    args = ap.parse_args()
    main(args.seeds, args.full, args.gps, args.workers, args.serial, args.first_seed,
         args.turbulence, args.method, args.noise, args.rate, args.static)
