"""Benchmark: the output error calibration of many maneuvers at once (issue 6).

32 maneuvers of 40 s at 50 Hz (64 000 samples) with delays, realistic sensor and IMU noise,
from :func:`~flowangles.simulation.synthetic_fpr.synthetic_campaign`, the default model (K,
biases, three
delays, accelerometer biases, 7 initial conditions per maneuver: 234 parameters). Prints the
wall-clock and CPU time in total and per Gauss-Newton iteration (standard deviations with
both corrections included), the scaling with the number of samples (8, 16, 32 maneuvers),
the estimates against truth, and the 8-maneuver problem (R fixed at its final estimate)
solved by ``scipy.optimize.least_squares`` with finite-difference Jacobians as the plain
baseline (its dense Jacobian of 64 000 samples x 7 outputs x 234 parameters would need
0.8 GB, hence 8 maneuvers).

The machine is shared: the CPU time of this process is the figure to compare; the wall-clock
time is the larger when other processes hold the cores.

With ``--baseline-src DIR`` (a tree holding an older ``flowangles`` and ``flyby``, e.g. made
by ``git archive COMMIT flowangles flyby | tar -x -C DIR``) the 32-maneuver calibration is
also timed with that code, in a process of its own, median of 3 CPU times each, and the
largest relative differences of the estimates and of their standard deviations printed; the
run fails (AssertionError) when either exceeds 1e-9 (the speed-ups change rounding only).

Run: ``python benchmarks/output_error_many_maneuvers.py [--no-baseline] [--baseline-src DIR]``
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
from scipy.optimize import least_squares

from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.model.fpr_model import FprModel
from flowangles.simulation.synthetic_fpr import synthetic_campaign

IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}
CFG = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))


def run(n_maneuvers: int, duration: float = 40.0):
    man, truth = synthetic_campaign(np.random.default_rng(2024), n_maneuvers, duration, noise=IMU)
    t0, c0 = time.perf_counter(), time.process_time()
    res = calibrate(man, CFG)
    return man, truth, res, time.perf_counter() - t0, time.process_time() - c0


_TIMED = """
import json, sys, time
import numpy as np
from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.simulation.synthetic_fpr import synthetic_campaign
IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}
man, _ = synthetic_campaign(np.random.default_rng(2024), 32, 40.0, noise=IMU)
cfg = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))
cpu = []
for _ in range(3):
    c0 = time.process_time()
    res = calibrate(man, cfg)
    cpu.append(time.process_time() - c0)
e = res.estimation
print(json.dumps({"cpu": sorted(cpu)[1], "params": e.params.tolist(), "std": e.std.tolist()}))
"""


def timed(src: str | None) -> dict:
    """Median CPU time [s] of 3 calibrations of the 32 maneuvers, estimates and std, in a
    process of its own with the code of `src` (None: this tree)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.path.abspath(src)
    out = subprocess.run([sys.executable, "-c", _TIMED], env=env, capture_output=True,
                         text=True, check=True, cwd=src)
    return json.loads(out.stdout.strip().splitlines()[-1])


IDENTICAL = 1e-9
"""Largest relative difference of the estimates and of their standard deviations from the
baseline's: the speed-ups change rounding only."""


def compare(src: str) -> None:
    """The 32-maneuver calibration with this code and with the tree `src`; raises
    AssertionError when the estimates or their std differ by more than :data:`IDENTICAL`
    relative (a parameter near zero: relative to its std)."""
    new, old = timed(None), timed(src)
    std, std_old = np.array(new["std"]), np.array(old["std"])
    p_new, p_old = np.array(new["params"]), np.array(old["params"])
    free = np.isfinite(std_old)
    d_par = np.max(np.abs(p_new - p_old)[free] / np.maximum(np.abs(p_old), std_old)[free])
    d_std = np.max(np.abs(std - std_old)[free] / std_old[free])
    print(f"\n32 maneuvers, median of 3 CPU times: {new['cpu']:.2f} s against "
          f"{old['cpu']:.2f} s with {src} ({old['cpu'] / new['cpu']:.2f}x); estimates "
          f"differ by at most {d_par:.2g}, their std by {d_std:.2g} relative")
    assert d_par <= IDENTICAL and d_std <= IDENTICAL, (
        f"results differ from {src}: estimates {d_par:.3g}, std {d_std:.3g} relative "
        f"(limit {IDENTICAL:g})")


def main(baseline: bool = True) -> None:
    print("output error, flight-path reconstruction, 50 Hz, 40 s maneuvers, default model")
    print(f"{'maneuvers':>9} {'samples':>8} {'params':>7} {'iter':>5} {'wall s':>7} "
          f"{'cpu s':>6} {'cpu s/iter':>10} {'cpu us/sample/iter':>19}")
    small = None
    for n in (8, 16, 32):
        man, truth, res, wall, cpu = run(n)
        if small is None:
            small = (man, res, wall, cpu)
        e = res.estimation
        it = max(e.iterations, 1)
        print(f"{n:>9} {res.t.size:>8} {int(e.free.sum()):>7} {e.iterations:>5} {wall:>7.2f} "
              f"{cpu:>6.2f} {cpu / it:>10.3f} {1e6 * cpu / it / res.t.size:>19.2f}")
    print(f"\n32 maneuvers: success={res.success}: {res.message}")
    print(f"{'parameter':>10} {'estimate':>12} {'truth':>10} {'std':>10} {'std_cr':>10} "
          f"{'z':>6}")
    for name in res.estimated:
        i = e.names.index(name)
        z = (e.params[i] - truth[name]) / e.std[i]
        print(f"{name:>10} {e.params[i]:>12.6g} {truth[name]:>10.6g} {e.std[i]:>10.3g} "
              f"{e.std_cr[i]:>10.3g} {z:>6.2f}")
    if not baseline:
        return
    # the plain baseline: same model and data, R held, dense finite-difference Jacobians
    man, res, wall, cpu = small
    e = res.estimation
    model = FprModel(list(man.items()), res.outputs, list(res.estimated),
                     {"K_alpha": 0.079, "K_beta": 0.079}, CFG.probe_position_m)
    free = model.free_default.copy()
    x0 = model.theta0[free]
    sig = np.sqrt(e.R)
    ok = np.isfinite(model.z)

    def fun(x):
        th = model.theta0.copy()
        th[free] = x
        return ((model.z - model.evaluate(th, False)[0]) / sig)[ok]

    t0, c0 = time.perf_counter(), time.process_time()
    with limited_blas_threads(1):
        ls = least_squares(fun, x0, method="trf", x_scale="jac")
    t_ls, c_ls = time.perf_counter() - t0, time.process_time() - c0
    ours = e.params[free]
    rel = np.max(np.abs(ls.x - ours) / np.maximum(e.std[free], 1e-12))
    print(f"\nscipy least_squares (finite-difference Jacobian), 8 maneuvers: {t_ls:.1f} s wall, "
          f"{c_ls:.1f} s cpu, {ls.nfev} evaluations, {ls.njev} Jacobians; ours {wall:.2f} s "
          f"wall, {cpu:.2f} s cpu; cpu ratio {c_ls / cpu:.0f}x")
    print(f"largest difference between the optima: {rel:.3g} standard deviations")


if __name__ == "__main__":
    if "--help" in sys.argv or "-h" in sys.argv:
        print(__doc__)
    elif "--baseline-src" in sys.argv:
        compare(sys.argv[sys.argv.index("--baseline-src") + 1])
    else:
        main(baseline="--no-baseline" not in sys.argv)
