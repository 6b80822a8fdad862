"""Wind-box Kalman filter and smoother (issue 7): speed, accuracy over seeds, time delays.

1. Speed: one filter + smoother pass over a 700 s wind box at 50 Hz (GPS 10 Hz), and the
   whole calibration (iterated passes) of that box.
2. Accuracy and honesty over seeds: two 700 s wind boxes (8000 and 16000 ft) per seed, truth
   drawn from the filter's own prior (attitude biases, antenna offsets, wind) with the wind and
   the attitude biases drifting as the Gauss-Markov model says. Prints the worst errors against
   the targets (C_A1, C_B1 1 %; C_A0, C_B0 0.05 deg; wind 0.3 m/s; C_p0, C_p1 3 std), the rms
   of error/std (1 for honest standard deviations) and the NIS / whiteness pass rates.
3. Time delays (beyond the paper): pda and pdb lagging by 0.13 s, analysed without delays and
   with the likelihood profile over tau; the effect on C_A1 and C_B1.

Run: .venv/bin/python benchmarks/windbox_filter.py [n_seeds]
"""

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from windbox_fixture import GEOMETRY, TRUTH, synthetic_windbox  # noqa: E402

from flowangles.windbox.airdata_navigation import (  # noqa: E402
    PAPER_STATES,
    STATE_NAMES,
    navigation_inputs,
)
from flowangles.windbox.calibration import (  # noqa: E402
    DEFAULT_STATE_NOISE,
    WindboxConfig,
    WindboxManeuver,
    calibrate_windbox,
)
from flowangles.windbox.error_state import (  # noqa: E402
    GpsNoise,
    ProcessNoise,
    error_state_system,
)
from flowangles.windbox.kalman import kalman_filter, rts_smooth  # noqa: E402

FT = 0.3048
DEG = np.pi / 180
CFG = WindboxConfig(gps_antenna_m=GEOMETRY["gps_antenna_m"],
                    probe_position_m=GEOMETRY["probe_position_m"], sigma_gps_m=0.5)
COEF = ("C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1")
WIND = ("wind_n", "wind_e", "wind_d")


def speed() -> None:
    ch, _, geo = synthetic_windbox(700.0, 50.0, 10.0, seed=0)
    t0, c0 = time.perf_counter(), time.process_time()
    nav = navigation_inputs(ch, **geo)
    noise = np.array([DEFAULT_STATE_NOISE[n] for n in STATE_NAMES[3:]])
    theta = np.array([TRUTH[n] for n in STATE_NAMES[3:]])
    a = np.array(PAPER_STATES)
    s = error_state_system(nav, theta,
                           ProcessNoise(noise[:, 2], noise[:, 1],
                                        np.array([3, 3, 2, 0.1, 0.1, 5e-4, 5e-4, 5e-4]), 1e-3),
                           GpsNoise(0.5))
    F = s.F[:, a][:, :, a]
    p0 = np.diag(np.concatenate([np.full(3, 10.0), noise[:, 0]])[a] ** 2)
    fr = kalman_filter(np.zeros(a.size), p0, F, s.Q[:, a][:, :, a], s.z, s.H[:, :, a], s.R)
    rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, F)
    one, one_cpu = time.perf_counter() - t0, time.process_time() - c0
    t0, c0 = time.perf_counter(), time.process_time()
    r = calibrate_windbox([ch], CFG)
    full, full_cpu = time.perf_counter() - t0, time.process_time() - c0
    m = r.maneuvers[0]
    print(f"speed: 700 s at 50 Hz ({ch['t'].size} samples, {m.t.size} GPS fixes): one filter + "
          f"smoother pass {one:.2f} s wall, {one_cpu:.2f} s CPU (target < 2 s); full calibration "
          f"{full:.2f} s wall, {full_cpu:.2f} s CPU ({m.passes} passes)")


def _truth(rng, k):
    s = {n: v[0] for n, v in DEFAULT_STATE_NOISE.items()}
    tr = dict(TRUTH)
    tr.update({n: rng.normal(0.0, s[n]) for n in ("bias_phi", "bias_theta", "bias_psi",
                                                    "antenna_x", "antenna_y", "antenna_z")})
    tr.update(wind_n=rng.normal(0, 8), wind_e=rng.normal(0, 8), wind_d=rng.normal(0, 0.3))
    return tr


def accuracy(n_seeds: int) -> None:
    gm = {n: DEFAULT_STATE_NOISE[n][1] for n in DEFAULT_STATE_NOISE}
    z = {n: [] for n in COEF + WIND}
    worst = {n: 0.0 for n in COEF + WIND}
    nis_ok = white_ok = n_box = 0
    t0 = time.perf_counter()
    for seed in range(n_seeds):
        rng = np.random.default_rng(1000 + seed)
        mans, truths = [], []
        for k, h_ft in enumerate((8000.0, 16000.0)):
            tr = _truth(rng, k)
            ch, trd, _ = synthetic_windbox(
                700.0, 20.0, 5.0, altitude_m=h_ft * FT, seed=10 * seed + k, truth=tr,
                psi0=rng.uniform(-np.pi, np.pi),
                wind_drift_std=[gm["wind_n"], gm["wind_e"], gm["wind_d"]],
                bias_drift_std=[gm["bias_phi"], gm["bias_theta"], gm["bias_psi"]])
            mans.append(WindboxManeuver(f"{int(h_ft)} ft", ch))
            truths.append((ch, trd))
        res = calibrate_windbox(mans, CFG)
        for m, (ch, trd) in zip(res.maneuvers, truths, strict=True):
            n_box += 1
            i = int(np.searchsorted(ch["t"], m.t[m.t.size // 2]))
            true = dict(trd, wind_n=trd["wind_t"][i, 0], wind_e=trd["wind_t"][i, 1],
                        wind_d=trd["wind_t"][i, 2])
            for n in COEF + WIND:
                e = m.estimates[n]
                err = e.value - true[n]
                z[n].append(err / e.std)
                rel = abs(err) / true[n] if n in ("C_A1", "C_B1") else abs(err)
                worst[n] = max(worst[n], rel)
            nis_ok += m.nis_statistics["consistent"]
            white_ok += m.whiteness["white"]
        comb = res.parameters
        for n in ("C_A1", "C_B1"):
            worst.setdefault(n + " combined", 0.0)
            worst[n + " combined"] = max(worst[n + " combined"],
                                         abs(comb[n].value / TRUTH[n] - 1))
    dt = time.perf_counter() - t0
    print(f"\naccuracy over {n_seeds} seeds x 2 wind boxes of 700 s (20 Hz data, 5 Hz GPS, "
          f"{dt:.0f} s):")
    print(f"  worst |C_A1 err| {100 * worst['C_A1']:.2f} %, |C_B1 err| {100 * worst['C_B1']:.2f} "
          f"% per box (target 1 %); combined {100 * worst['C_A1 combined']:.2f} %, "
          f"{100 * worst['C_B1 combined']:.2f} %")
    print(f"  worst |C_A0 err| {worst['C_A0']:.4f} deg, |C_B0 err| {worst['C_B0']:.4f} deg "
          "(target 0.05 deg)")
    print(f"  worst |wind err| n {worst['wind_n']:.3f}, e {worst['wind_e']:.3f}, "
          f"d {worst['wind_d']:.3f} m/s (target 0.3 m/s)")
    zp = {n: np.abs(z[n]).max() for n in ("C_p0", "C_p1")}
    print(f"  worst |err|/std C_p0 {zp['C_p0']:.2f}, C_p1 {zp['C_p1']:.2f} (target 3)")
    print("  rms(err/std), honest = 1:  " + "  ".join(
        f"{n} {np.sqrt(np.mean(np.square(z[n]))):.2f}" for n in COEF + WIND))
    print(f"  NIS inside its 95 % chi-square bounds: {nis_ok}/{n_box} boxes; innovations "
          f"white: {white_ok}/{n_box}")


def delays() -> None:
    ch, tr, geo = synthetic_windbox(700.0, 20.0, 5.0, seed=3, tau_alpha=0.13, tau_beta=0.13)
    plain = calibrate_windbox([ch], CFG).maneuvers[0]
    grid = tuple(np.round(np.arange(0.0, 0.301, 0.05), 3))
    prof = calibrate_windbox([ch], dataclasses.replace(CFG, delay_grid=grid))
    m = prof.maneuvers[0]
    print("\ntime delays: pda and pdb recorded 0.13 s late (700 s, 20 Hz, GPS 5 Hz):")
    for label, r in (("no delays (as the paper)", plain), ("likelihood profile", m)):
        e = r.estimates
        print(f"  {label:26s} C_A1 {e['C_A1'].value:.4f} +- {e['C_A1'].std:.4f} "
              f"(truth {tr['C_A1']:.4f}), C_B1 {e['C_B1'].value:.4f} +- {e['C_B1'].std:.4f} "
              f"(truth {tr['C_B1']:.4f}), mean NIS {r.nis_statistics['mean']:.3f} "
              f"[{r.nis_statistics['lower']:.3f}, {r.nis_statistics['upper']:.3f}], "
              f"loglik {r.loglik:.1f}")
    for p in m.profiles:
        c = "C_A1" if p.channel == "pda" else "C_B1"
        print(f"  {p.channel}: tau = {p.tau_best:.3f} +- {p.tau_std:.3f} s; over tau "
              + ", ".join(f"{t:.2f}: dL {ll - p.loglik.max():.1f} {c} {v:.4f}"
                          for t, ll, v in zip(p.tau, p.loglik, p.coefficient(c), strict=True)))


def simulator() -> None:
    from flowangles.simulation.simulator import (
        SimulationConfig,
        default_campaign,
        simulate_maneuvers,
    )
    cfg = SimulationConfig()
    eff = cfg.effects
    flown = simulate_maneuvers([s for s in default_campaign(cfg) if s.kind == "windbox"], cfg)
    mans = [WindboxManeuver(m.spec.name, m.channels) for m, _ in flown]
    base = WindboxConfig(gps_antenna_m=tuple(eff.declared("gps")),
                         probe_position_m=tuple(eff.declared("probe")),
                         sigma_attitude_rad=eff.noise_attitude, sigma_pda_pa=eff.noise_pda,
                         sigma_pdb_pa=eff.noise_pdb, sigma_gps_m=eff.noise_gps_position,
                         sigma_gps_velocity_mps=eff.noise_gps_velocity)
    oe = {"start": {"bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb}}
    variants = {"paper's Eq. 12 (no pd biases, no delays)": {},
                "pd biases of the OE method held": oe,
                "pd biases held + delays 0.13 s": {**oe, "tau_alpha": eff.tau_alpha,
                                                   "tau_beta": eff.tau_beta},
                "pd biases estimated (20 states)": {"estimate_pressure_biases": True}}
    k = eff.k_alpha_per_deg[0]
    print(f"\nsimulator: the two default wind boxes (710 s, 20 Hz, GPS 5 Hz, K = {k}/deg, "
          f"bias_pda {eff.bias_pda} Pa, bias_pdb {eff.bias_pdb} Pa, delays 0.13 s); "
          f"truth C_A1 = C_B1 = {1 / k:.3f}, C_A0 = C_B0 = 0, wind "
          f"{np.round(flown[0][0].truth['wind_ned'], 2)} m/s")
    for label, kw in variants.items():
        r = calibrate_windbox(mans, dataclasses.replace(base, **kw))
        p = r.parameters
        nis = ", ".join(f"{m.nis_statistics['mean']:.2f}" for m in r.maneuvers)
        extra = ""
        if kw.get("estimate_pressure_biases"):
            extra = "; bias_pda " + ", ".join(
                f"{m.estimates['bias_pda'].value:.0f} +- {m.estimates['bias_pda'].std:.0f}"
                for m in r.maneuvers)
        print(f"  {label:42s} C_A1 {p['C_A1'].value:.3f} +- {p['C_A1'].std:.3f} "
              f"({100 * (p['C_A1'].value * k - 1):+.2f} %), C_B1 {p['C_B1'].value:.3f} "
              f"({100 * (p['C_B1'].value * k - 1):+.2f} %), C_A0 {p['C_A0'].value:+.3f}, "
              f"C_B0 {p['C_B0'].value:+.3f} deg, wind ({p['wind_n'].value:.2f}, "
              f"{p['wind_e'].value:.2f}, {p['wind_d'].value:.2f}), mean NIS {nis} (6){extra}")


def main(n_seeds: int = 8) -> None:
    speed()
    accuracy(n_seeds)
    delays()
    simulator()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)
