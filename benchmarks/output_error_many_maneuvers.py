"""Benchmark: the output error calibration of many maneuvers at once (issue 6).

32 maneuvers of 40 s at 50 Hz (64 000 samples) with delays, realistic sensor and IMU noise,
from :func:`flowangles.calibration.synthetic_campaign`. Prints the time per Gauss-Newton
iteration and in total, the scaling with the number of samples (8, 16, 32 maneuvers), the
estimates against truth, and the 8-maneuver problem (R fixed at its final estimate) solved
by ``scipy.optimize.least_squares`` with finite-difference Jacobians as the plain baseline
(its dense Jacobian of 64 000 samples x 7 outputs x 234 parameters would need 0.8 GB).

Run: ``python benchmarks/output_error_many_maneuvers.py [--no-baseline]``
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.optimize import least_squares

from flowangles.calibration import CalibrationConfig, calibrate, synthetic_campaign
from flowangles.fpr_model import FprModel

IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}
CFG = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))


def run(n_maneuvers: int, duration: float = 40.0):
    man, truth = synthetic_campaign(np.random.default_rng(2024), n_maneuvers, duration, noise=IMU)
    t0 = time.perf_counter()
    res = calibrate(man, CFG)
    elapsed = time.perf_counter() - t0
    return man, truth, res, elapsed


def main(baseline: bool = True) -> None:
    print("output error, flight-path reconstruction, 50 Hz, 40 s maneuvers")
    print(f"{'maneuvers':>9} {'samples':>8} {'params':>7} {'iter':>5} {'total s':>8} "
          f"{'s/iter':>7} {'us/sample/iter':>15}")
    small = None
    for n in (8, 16, 32):
        man, truth, res, elapsed = run(n)
        if small is None:
            small = (man, res, elapsed)
        e = res.estimation
        it = max(e.iterations, 1)
        print(f"{n:>9} {res.t.size:>8} {int(e.free.sum()):>7} {e.iterations:>5} "
              f"{elapsed:>8.2f} {elapsed / it:>7.3f} {1e6 * elapsed / it / res.t.size:>15.2f}")
    print(f"\nsuccess={res.success}: {res.message}")
    print(f"{'parameter':>10} {'estimate':>12} {'truth':>10} {'std':>10} {'std_cr':>10} {'z':>6}")
    for name in res.estimated:
        i = e.names.index(name)
        z = (e.params[i] - truth[name]) / e.std[i]
        print(f"{name:>10} {e.params[i]:>12.6g} {truth[name]:>10.6g} {e.std[i]:>10.3g} "
              f"{e.std_cr[i]:>10.3g} {z:>6.2f}")
    if not baseline:
        return
    # the plain baseline: same model and data, R held, dense finite-difference Jacobians
    man, res, elapsed = small
    e = res.estimation
    shared = list(res.estimated)
    model = FprModel(list(man.items()), res.outputs, shared,
                     {"K_alpha": 0.079, "K_beta": 0.079}, CFG.probe_position_m)
    free = model.free_default.copy()
    x0 = model.theta0[free]
    sig = np.sqrt(e.R)
    ok = np.isfinite(model.z)

    def fun(x):
        th = model.theta0.copy()
        th[free] = x
        return ((model.z - model.evaluate(th, False)[0]) / sig)[ok]

    t0 = time.perf_counter()
    ls = least_squares(fun, x0, method="trf", x_scale="jac")
    t_ls = time.perf_counter() - t0
    ours = e.params[free]
    rel = np.max(np.abs(ls.x - ours) / np.maximum(e.std[free], 1e-12))
    print(f"\nscipy least_squares (finite-difference Jacobian): {t_ls:.1f} s, {ls.nfev} "
          f"evaluations, {ls.njev} Jacobians; ours {elapsed:.2f} s (8 maneuvers); "
          f"ratio {t_ls / elapsed:.0f}x")
    print(f"largest difference between the optima: {rel:.3g} standard deviations")


if __name__ == "__main__":
    main(baseline="--no-baseline" not in sys.argv)
