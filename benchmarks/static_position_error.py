"""Static position error from 16 synthetic flybys: accuracy and band coverage over seeds.

Prints the worst error of the fitted noseboom and basic-system dp(V) over 120-240 kt against
the hidden truth, and how often the 95 % confidence and prediction bands hold the truth.
Run: .venv/bin/python benchmarks/static_position_error.py [n_seeds]
"""

import sys
import time

import numpy as np

from flyby.flyby_passes import build_pass_points
from flyby.static_calibration import calibrate_static
from flyby.synthetic_passes import quadratic, synthetic_flyby_passes

KT = 1852 / 3600
NB, BASIC = (15.0, -0.6, 0.011), (1.0, 0.0, 1e-4)


def main(n_seeds: int = 500) -> None:
    v = np.linspace(120, 240, 25) * KT
    worst_nb, worst_basic, conf, pred, n = [], [], 0, 0, 0
    t0 = time.perf_counter()
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        photos, log = synthetic_flyby_passes(rng, noseboom=NB, basic=BASIC, rate=10.0)
        cal = calibrate_static(build_pass_points(photos, log, runway_elevation=83.0,
                                                 qnh=101200.0, t0=291.15),
                               outlier_threshold=None)
        nb = cal.speed_fits["noseboom"]
        worst_nb.append(np.max(np.abs(nb.predict(v) - quadratic(NB, v))))
        worst_basic.append(np.max(np.abs(cal.speed_fits["basic"].predict(v)
                                         - quadratic(BASIC, v))))
        lo, hi = nb.confidence_band(v)
        conf += np.sum((lo <= quadratic(NB, v)) & (quadratic(NB, v) <= hi))
        # A new flyby at each speed, made the same way as the data.
        photos2, log2 = synthetic_flyby_passes(np.random.default_rng(10**6 + seed),
                                               noseboom=NB, basic=BASIC, rate=10.0)
        fresh = calibrate_static(build_pass_points(photos2, log2, runway_elevation=83.0,
                                                   qnh=101200.0, t0=291.15),
                                 outlier_threshold=None).fit_points
        vx = np.array([p.vcas for p in fresh])
        lo, hi = nb.prediction_band(vx)
        y = np.array([p.dp_noseboom for p in fresh])
        pred += np.sum((lo <= y) & (y <= hi))
        n += v.size
    elapsed = time.perf_counter() - t0
    print(f"seeds: {n_seeds}  ({elapsed / n_seeds * 1e3:.1f} ms per campaign, two fits)")
    print(f"noseboom dp(V) worst error over 120-240 kt: median {np.median(worst_nb):.2f} Pa,"
          f" 95th percentile {np.percentile(worst_nb, 95):.2f} Pa (target < 5 Pa)")
    print(f"basic    dp(V) worst error over 120-240 kt: median {np.median(worst_basic):.2f} Pa,"
          f" 95th percentile {np.percentile(worst_basic, 95):.2f} Pa (target < 3 Pa)")
    print(f"95 % confidence band holds the truth: {100 * conf / n:.1f} % of {n} checks")
    print(f"95 % prediction band holds a new flyby: {100 * pred / (16 * n_seeds):.1f} % of "
          f"{16 * n_seeds} new passes")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 500)
