"""Static position error from tower flybys: accuracy, band coverage and honesty of the std.

Default mode (``flyby``'s own generator of 16 passes): prints the worst error of the fitted
noseboom and basic-system dp(V) over 120-240 kt against the hidden truth, and how often the
95 % confidence and prediction bands hold the truth.

``--simulator`` (issue 14: an independent path): the 16 tower passes of the paper's Table 1
flown by the 6-DOF simulator of ``flowangles`` (its static sources with their position
errors, transducer noise and quantization, the flight log at 50 Hz, the static sources at
their own heights), each photo's height the true height of the reference point plus
realistic errors: per photo a stated standard deviation drawn from 0.1-0.4 m (the pixel
uncertainty propagated by ``flyby process``, which differs with range and pose) and an
error of that size, and per pass an error of 0.15 m common to its photos that no stated std
holds (the point picked on the fuselage, the flight-path plane); ``flyby static``'s fit
(``calibrate_static`` with its defaults: robust start, outliers flagged) on each seed. Per
source it prints the RMS and the largest |z| of ``z = (estimate - truth) / std`` of the
coefficients c0, c1, c2 and of dp(V) at 120, 180 and 240 kt over the seeds (honest: RMS z
0.8-1.2; the fit's std rest on 13 degrees of freedom, so their RMS z is sqrt(13/11) = 1.09
for Student's t).

Run: ``.venv/bin/python benchmarks/static_position_error.py [n_seeds]`` or
``.venv/bin/python benchmarks/static_position_error.py --simulator --seeds 50
[--first-seed 0]`` (about 5 s a seed).
"""

import argparse
import time

import numpy as np

from flyby.simulation.synthetic_passes import quadratic, synthetic_flyby_passes
from flyby.static.flyby_passes import (
    PhotoHeight,
    RunwayAtmosphere,
    StaticSources,
    build_pass_points,
)
from flyby.static.static_calibration import calibrate_static

KT = 1852 / 3600
NB, BASIC = (15.0, -0.6, 0.011), (1.0, 0.0, 1e-4)
SPEEDS_KT = (120.0, 180.0, 240.0)

ATM = RunwayAtmosphere(83.0, 101200.0, 291.15)
"""The test-day atmosphere of the synthetic passes."""


def main(n_seeds: int = 500) -> None:
    v = np.linspace(120, 240, 25) * KT
    worst_nb, worst_basic, conf, pred, n = [], [], 0, 0, 0
    t0 = time.perf_counter()
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        photos, log = synthetic_flyby_passes(rng, noseboom=NB, basic=BASIC, rate=10.0)
        cal = calibrate_static(build_pass_points(photos, log, ATM),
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
        fresh = calibrate_static(build_pass_points(photos2, log2, ATM),
                                 outlier_threshold=None).fit_points
        vx = np.array([p.vcas for p in fresh])
        lo, hi = nb.prediction_band(vx)
        y = np.array([p.dp_noseboom for p in fresh])
        pred += np.sum((lo <= y) & (y <= hi))
        n += v.size
    elapsed = time.perf_counter() - t0
    print(f"seeds: {n_seeds}  ({elapsed / n_seeds * 1e3:.1f} ms wall per campaign, two fits)")
    print("\n| figure | measured |\n|---|---|")       # the README's table, in its form
    for src, worst, target in (("noseboom", worst_nb, 5), ("basic", worst_basic, 3)):
        print(f"| {src} dp(V) worst error over 120\u2013240 kt, median / 95th percentile | "
              f"{np.median(worst):.2f} / {np.percentile(worst, 95):.2f} Pa "
              f"(target < {target} Pa) |")
    print(f"| 95 % confidence band holds the truth | {100 * conf / n:.1f} % of {n} checks |")
    print(f"| 95 % prediction band holds a new flyby | {100 * pred / (16 * n_seeds):.1f} % of "
          f"{16 * n_seeds} passes |")


def simulated_seed(seed: int, common_m: float = 0.15, stated_m=(0.1, 0.4)) -> dict:
    """One seed of the 6-DOF simulator's 16 flybys through ``calibrate_static``: per source
    the z of c0, c1, c2 and of dp(V) at :data:`SPEEDS_KT`."""
    import flowangles.simulation.simulator as sim

    cfg = sim.SimulationConfig(seed=seed)
    camp = sim.build_campaign(cfg, [s for s in sim.default_campaign(cfg) if s.kind == "flyby"])
    rng = np.random.default_rng(10**5 + seed)
    photos, common = [], {}
    for p in camp.photos:
        key = p.file.rsplit("_", 1)[0]                       # the pass
        common.setdefault(key, rng.normal(0.0, common_m))
        s = float(rng.uniform(*stated_m))
        photos.append(PhotoHeight(p.file, p.camera, p.time,
                                  p.reference_height_m + common[key] + rng.normal(0.0, s), s))
    site = camp.site
    atm = site["atmosphere"]
    ac = site["aircraft"]
    points = build_pass_points(photos, camp.flyby_log,
                               RunwayAtmosphere(cfg.runway_elevation, 100.0 * atm["qnh_hpa"],
                                                273.15 + atm["t0_degc"]),
                               sources=StaticSources(ac["static_port_m"],
                                                     ac["noseboom_static_m"]))
    cal = calibrate_static(points)
    eff = cfg.effects
    v = np.asarray(SPEEDS_KT) * KT
    out = {}
    for src, truth in (("noseboom", eff.dp_noseboom), ("basic", eff.dp_basic)):
        fit = cal.speed_fits[src]
        a = np.vander(v, 3, increasing=True)
        se = np.sqrt(np.einsum("ij,jk,ik->i", a, fit.covariance, a))
        out[src] = np.concatenate([(fit.coefficients - np.asarray(truth)) / fit.std,
                                   (fit.predict(v) - quadratic(truth, v)) / se])
        out[f"{src}_flagged"] = int(np.sum(~fit.used))
    return out


def honesty(n_seeds: int, first_seed: int = 0) -> None:
    t0 = time.perf_counter()
    rows = [simulated_seed(first_seed + s) for s in range(n_seeds)]
    names = ["c0", "c1", "c2"] + [f"dp({v:g} kt)" for v in SPEEDS_KT]
    print(f"flyby static on the 6-DOF simulator's 16 tower flybys, {n_seeds} seeds "
          f"({first_seed}-{first_seed + n_seeds - 1}), {time.perf_counter() - t0:.0f} s wall: "
          "RMS z (max |z|)")
    print("\n| source | " + " | ".join(names) + " |")          # the README's table, its form
    print("|---" * (len(names) + 1) + "|")
    for src in ("noseboom", "basic"):
        z = np.array([r[src] for r in rows])
        cells = [f"{np.sqrt(np.mean(z[:, j] ** 2)):.2f} ({np.max(np.abs(z[:, j])):.1f})"
                 for j in range(z.shape[1])]
        print(f"| {src} | " + " | ".join(cells) + " |")
    print("passes flagged as outliers: " + ", ".join(
        f"{src} {sum(r[f'{src}_flagged'] for r in rows)}" for src in ("noseboom", "basic")))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n_seeds", nargs="?", type=int, default=500,
                    help="seeds of the default mode")
    ap.add_argument("--simulator", action="store_true",
                    help="honesty of the std on the 6-DOF simulator's flybys")
    ap.add_argument("--seeds", type=int, default=50, help="seeds of --simulator")
    ap.add_argument("--first-seed", type=int, default=0)
    args = ap.parse_args()
    if args.simulator:
        honesty(args.seeds, args.first_seed)
    else:
        main(args.n_seeds)
