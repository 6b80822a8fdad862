"""Benchmark of ``flowangles diagnose``: simulated campaigns with one concealed effect.

For every effect of the catalog that the simulator can switch on, several seeds: the size
(and axis or sign) drawn at random within a plausible range, present in the truth but not in
the starting model; small campaigns (3 dynamic maneuvers of 30 s and a sideslip, realistic
sensor noise). Null runs (only what the starting model holds) at the simulator's noise and
at twice its IMU noise (more strongly coloured residuals). Prints, per effect:

- detected: the first finding names the effect and its channel and the estimate lies within
  3 standard deviations of the truth (``size ok``); ambiguous: reported together with a
  partner; wrong: another effect named first; missed: nothing named;
- the confusion matrix (true effect against the first thing named);
- the detection rate against effect size (lower and upper half of the drawn range);
- the false-alarm rate of the null runs (any finding);
- the honesty of the finding sizes: per effect, over the runs whose first finding names it,
  the RMS and the largest |z| of ``z = (size - truth) / std`` (honest: RMS z 0.8-1.2).

Usage::

    python benchmarks/diagnosis_concealed_effects.py [SEEDS_PER_EFFECT [NULL_SEEDS [FIRST]]]
    python benchmarks/diagnosis_concealed_effects.py --limits [SEEDS]

(FIRST: the index of the first seed per effect, 0 by default: the seeds ``1000 + 97 s +
crc32(effect) % 89`` for s = FIRST, FIRST + 1, ...)

(default 4 and 16; about 9 s per run on one core). ``--limits`` runs sizes below the drawn
ranges (time delay, lever arm, gyro bias, misalignment) to show where detection starts.
"""

from __future__ import annotations

import sys
import time
import zlib
from dataclasses import replace

import numpy as np

from flowangles.diagnosis.search import DiagnosisConfig, diagnose
from flowangles.simulation.sensors import SensorEffects, k_of_mach
from flowangles.simulation.simulator import SimulationConfig, default_campaign, simulate_maneuvers

CLEAN = dict(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,), tau_alpha=0.0, tau_beta=0.0,
             tau_q=0.0, dp_noseboom=(0.0, 0.0, 0.0))


def _sign(rng):
    return float(rng.choice([-1.0, 1.0]))


def _cases():
    """name -> (draw(rng) -> (effects, sim options, diag options, truth, size), expected)."""
    def delay(ch, field):
        def draw(rng):
            v = float(rng.uniform(0.03, 0.2))
            return {field: v}, {}, {}, v, v
        return draw, ("time_delay", ch)

    def lag(rng):
        v = float(rng.uniform(0.03, 0.15))
        return {"lag_alpha": v}, {}, {}, v, v

    def lever(rng):
        v = _sign(rng) * float(rng.uniform(0.2, 0.6))
        return {"probe_position_error": (v, 0.0, 0.0)}, {}, {}, v, abs(v)

    def mach(rng):
        d = float(rng.uniform(0.002, 0.006))
        return ({"k_alpha_per_deg": (0.0819, 0.0819, 0.0819 - d),
                 "k_alpha_mach": (0.0, 0.5, 0.6)}, {}, {}, "K(M)", d)

    def gyro(rng):
        ax = int(rng.integers(3))
        b = [0.0, 0.0, 0.0]
        b[ax] = _sign(rng) * float(rng.uniform(5e-4, 3e-3))
        return {"bias_gyro": tuple(b)}, {}, {}, b[ax], abs(b[ax]), "pqr"[ax]

    def accel(rng):
        ax = int(rng.integers(3))
        b = [0.0, 0.0, 0.0]
        b[ax] = _sign(rng) * float(rng.uniform(0.05, 0.2))
        return ({"bias_accel": tuple(b)}, {}, {"start_estimate": (
            "K_alpha", "K_beta", "bias_pda", "bias_pdb")}, b[ax], abs(b[ax]),
            ("ax", "ay", "az")[ax])

    def scale(rng):
        v = _sign(rng) * float(rng.uniform(0.01, 0.04))
        if rng.random() < 0.5:
            return {"scale_gyro": (0.0, v, 0.0)}, {}, {}, v, abs(v), "q"
        return {"scale_accel": (0.0, 0.0, v)}, {}, {}, v, abs(v), "az"

    def misalign(rng):
        v = _sign(rng) * float(rng.uniform(0.003, 0.015))
        return {"misalignment_alpha": v}, {}, {}, v, abs(v)

    def upwash(rng):
        v = float(rng.uniform(0.02, 0.08))
        return {"upwash": v}, {}, {}, "absorbed", v

    def poserr(rng):
        v = _sign(rng) * float(rng.uniform(100.0, 400.0))
        return {"dp_noseboom": (v, 0.0, 0.0)}, {}, {}, v, abs(v)

    def att(rng):
        v = _sign(rng) * float(rng.uniform(0.002, 0.005))
        return {"bias_attitude": (0.0, v, 0.0)}, {}, {}, v, abs(v)

    def wind(rng):
        s = float(rng.uniform(5.0, 15.0))
        return {}, {"gps_all": True, "maneuver_wind": (s, float(rng.uniform(0, 360)))}, {
            "gps": True}, s, s

    def turb(rng):
        s = float(rng.uniform(0.3, 2.0))
        return {}, {"turbulence": s}, {}, s, s

    def vane(rng):
        v = float(rng.uniform(0.03, 0.2))
        return {"vanes": "replace", "tau_vane": v}, {}, {}, v, v

    return {
        "time_delay:pda": delay("pda", "tau_alpha"),
        "time_delay:pdb": delay("pdb", "tau_beta"),
        "sensor_lag:pda": (lag, ("sensor_lag", "pda")),
        "lever_arm:x": (lever, ("lever_arm", "x")),
        "mach_dependence:pda": (mach, ("mach_dependence", "pda")),
        "gyro_bias": (gyro, ("gyro_bias", None)),
        "accel_bias (start without)": (accel, ("accel_bias", None)),
        "scale_factor": (scale, ("scale_factor", None)),
        "misalignment:pda": (misalign, ("misalignment", "pda")),
        "position_error:pst_nb": (poserr, ("position_error", "pst_nb")),
        "bias:theta": (att, ("bias", "theta")),
        "wind (GPS)": (wind, ("wind", None)),
        "turbulence": (turb, ("turbulence", None)),
        "time_delay (vanes)": (vane, ("time_delay", None)),
        "upwash:pda": (upwash, ("upwash", "pda")),
    }


def _run(seed, effects, sim_opts, diag_opts):
    eff = SensorEffects(**{**CLEAN, **effects.get("_base", {})})
    eff = replace(eff, **{k: v for k, v in effects.items() if k != "_base"})
    cfg = SimulationConfig(seed=seed, effects=eff, small=True, n_dynamic=3, **sim_opts)
    specs = [s for s in default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    flown = simulate_maneuvers(specs, cfg)
    man = {m.spec.name: m.channels for m, _ in flown}
    gps = diag_opts.pop("gps", False)
    conf = DiagnosisConfig(probe_position_m=tuple(eff.declared("probe")),
                           imu_position_m=tuple(eff.declared("imu")),
                           gps_antenna_m=tuple(eff.declared("gps")) if gps else None,
                           seed=seed, **diag_opts)
    return diagnose(man, conf), man, eff


def _mach_slope(man, eff, res):
    """Least-squares slope of the true K(M) over the compared pda samples [1/deg per Mach]."""
    m = np.concatenate([ch["mach"] for ch in man.values()])
    k = k_of_mach(eff.k_alpha_per_deg, eff.k_alpha_mach, m)
    return float(np.polyfit(m - m.mean(), k, 1)[0])


def _classify(res, expected, truth, channel, man, eff):
    eff_name, ch = expected
    ch = channel or ch
    first = res.findings[0] if res.findings else None
    amb = [a for a in res.ambiguous
           if any(c.effect == eff_name and (ch is None or c.channel == ch)
                  for c in a.candidates)]
    if eff_name == "upwash":
        k = res.final.params[list(res.final.names).index("K_alpha")]
        named = first.effect + ":" + str(first.channel) if first else "none (absorbed by K)"
        ok = first is None
        return ("detected" if ok else "wrong"), named, (
            f"K_alpha {k:.5f} vs K(1+u) {0.0819 * (1 + eff.upwash):.5f}")
    if first is None:
        return ("ambiguous" if amb else "missed"), (
            "ambiguous" if amb else "none"), ""
    named = f"{first.effect}:{first.channel or '-'}"
    if first.effect != eff_name or (ch is not None and first.channel != ch):
        if amb:
            return "ambiguous", named, ""
        return "wrong", named, ""
    if truth == "K(M)":
        truth = _mach_slope(man, eff, res)
    ok = abs(first.value - truth) <= 3 * first.std if np.isfinite(first.std) else False
    if eff_name == "turbulence":
        ok = abs(first.value - truth) <= 0.3 * truth
    return ("detected" if ok else "detected (size off)"), named, (
        f"{first.value:.4g} +- {first.std:.2g} vs {truth:.4g}")


def main(n_seeds: int = 4, n_null: int = 16, first: int = 0) -> None:
    cases = _cases()
    rows, confusion, by_size, zs = [], {}, {}, {}
    t0 = time.perf_counter()
    for name, (draw, expected) in cases.items():
        counts = {}
        for s in range(first, first + n_seeds):
            seed = 1000 + 97 * s + zlib.crc32(name.encode()) % 89
            rng = np.random.default_rng(seed)
            out = draw(rng)
            effects, sim_opts, diag_opts, truth, size = out[:5]
            channel = out[5] if len(out) > 5 else None
            base = dict(effects)
            if name.startswith("accel_bias"):
                base = {"_base": {"bias_accel": (0.0, 0.0, 0.0)}, **effects}
            res, man, eff = _run(seed, base, dict(sim_opts), dict(diag_opts))
            verdict, named, note = _classify(res, expected, truth, channel, man, eff)
            if verdict.startswith("detected") and not isinstance(truth, str) and np.isfinite(
                    res.findings[0].std) and expected[0] != "turbulence":
                zs.setdefault(name, []).append((res.findings[0].value - truth)
                                               / res.findings[0].std)
            elif verdict.startswith("detected") and truth == "K(M)":
                f = res.findings[0]
                zs.setdefault(name, []).append((f.value - _mach_slope(man, eff, res)) / f.std)
            counts[verdict] = counts.get(verdict, 0) + 1
            confusion.setdefault(name, {}).setdefault(named, 0)
            confusion[name][named] += 1
            by_size.setdefault(name, []).append((size, verdict.startswith("detected")))
            extra = sum(1 for f in res.findings[1:] if f.effect != expected[0])
            counts["extra"] = counts.get("extra", 0) + (extra > 0)
            print(f"{name:28s} seed {seed}: {verdict:20s} named {named:28s} {note}"
                  f"{f'  (+{extra} more)' if extra > 0 else ''}", flush=True)
        rows.append((name, counts))
    nulls = []
    for label, imu in (("simulator noise", 1.0), ("2x IMU noise", 2.0)):
        for s in range(n_null // 2):
            seed = 5000 + 31 * s + int(imu)
            base = SensorEffects()
            e = {"noise_accel": base.noise_accel * imu, "noise_gyro": base.noise_gyro * imu}
            res, _, _ = _run(seed, e, {}, {})
            names = [f"{f.effect}:{f.channel or '-'}" for f in res.findings]
            nulls.append((label, seed, names, [a.to_json()["explanation"][:60]
                                               for a in res.ambiguous]))
            print(f"null ({label}) seed {seed}: findings {names or 'none'}", flush=True)
    print(f"\n{n_seeds} seeds per effect, {len(nulls)} null runs, "
          f"{time.perf_counter() - t0:.0f} s wall\n")
    print(f"{'concealed effect':30s} {'detected':>9s} {'size off':>9s} {'ambig.':>7s} "
          f"{'wrong':>6s} {'missed':>7s} {'+other':>7s}")
    for name, c in rows:
        print(f"{name:30s} {c.get('detected', 0):9d} {c.get('detected (size off)', 0):9d} "
              f"{c.get('ambiguous', 0):7d} {c.get('wrong', 0):6d} {c.get('missed', 0):7d} "
              f"{c.get('extra', 0):7d}")
    print("(+other: runs that named a further, different effect after the first)")
    print("\nconfusion (true effect: first named -> count)")
    for name, c in confusion.items():
        print(f"  {name:30s} " + ", ".join(f"{k} x{v}" for k, v in sorted(c.items())))
    print("\ndetection rate against size (lower half / upper half of the drawn sizes)")
    for name, runs in by_size.items():
        runs.sort()
        h = len(runs) // 2
        lo, hi = runs[:h], runs[h:]
        rate = [f"{sum(d for _, d in part)}/{len(part)}" if part else "-" for part in (lo, hi)]
        print(f"  {name:30s} {rate[0]:>5s} (size {lo[0][0] if lo else 0:.3g}-"
              f"{lo[-1][0] if lo else 0:.3g})   {rate[1]:>5s} (size {hi[0][0]:.3g}-"
              f"{hi[-1][0]:.3g})")
    print("\nhonesty of the finding sizes (runs whose first finding names the effect): "
          "RMS z (max |z|, runs)")
    for name, z in zs.items():
        z = np.asarray(z)
        print(f"  {name:30s} {np.sqrt(np.mean(z**2)):5.2f} ({np.max(np.abs(z)):4.1f}, {z.size})")
    if zs:
        z = np.concatenate([np.asarray(v) for v in zs.values()])
        print(f"  {'all':30s} {np.sqrt(np.mean(z**2)):5.2f} ({np.max(np.abs(z)):4.1f}, {z.size})")
    fa = sum(1 for _, _, n, _ in nulls if n)
    print(f"\nfalse alarms: {fa} of {len(nulls)} null runs named an effect "
          f"({100 * fa / max(1, len(nulls)):.0f} %); ambiguous reports in "
          f"{sum(1 for *_, a in nulls if a)}")


LIMITS = (("time_delay:pda", "tau_alpha", (0.003, 0.01, 0.03)),
          ("lever_arm:x", "probe_position_error", (0.05, 0.1, 0.2)),
          ("gyro_bias:p", "bias_gyro", (1e-5, 3e-5, 1e-4)),
          ("misalignment:pda", "misalignment_alpha", (3e-4, 1e-3, 3e-3)))


def detection_limits(n_seeds: int = 2) -> None:
    """Sizes below the drawn ranges: where detection starts (first finding right)."""
    print("\ndetection against size below the drawn ranges, per size: first finding right "
          "(D), reported ambiguous with a partner (A), another effect named (W), nothing (-)")
    for name, field, sizes in LIMITS:
        eff_name, ch = name.split(":")
        cells = []
        for v in sizes:
            value = (v, 0.0, 0.0) if field in ("probe_position_error", "bias_gyro") else v
            marks = ""
            for s in range(n_seeds):
                res, _, _ = _run(2000 + s, {field: value}, {}, {})
                f = res.findings[0] if res.findings else None
                amb = any(c.effect == eff_name and c.channel == ch
                          for a in res.ambiguous for c in a.candidates)
                marks += ("D" if f and f.effect == eff_name and f.channel == ch else
                          "A" if amb else "W" if f else "-")
            cells.append(f"{v:g}: {marks}")
        print(f"  {name:20s} " + "   ".join(cells), flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--limits"]:
        detection_limits(*[int(a) for a in sys.argv[2:3]])
    else:
        main(*[int(a) for a in sys.argv[1:4]])
