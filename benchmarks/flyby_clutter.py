"""Benchmark of `flyby process` and `flyby static` on rendered sets with clutter (issue 13).

Each set (:func:`flyby.simulation.synthetic_flybys.write_flyby_set`): the 16 passes of Table 1 at
27-59 m, lateral offsets up to 15 m, both flight directions, two cameras firing together
on the same side of the runway (the tower camera and an oblique apron camera, each with its
distortion), cloud streaks, a sky gradient, haze, glare, a treeline on the horizon, a
burnt-out light and three bad photos. The folder is measured by
:func:`flyby.photogrammetry.process.process_folder` (what ``flyby process`` runs) and the position
error fitted by :func:`flyby.static.static_io.static_from_files` (what ``flyby static`` runs); the
rows of ``flybys.csv`` are compared with the truth:

* height RMS of the photos with a height, two cameras (lateral position from both) and one
  camera (``--cameras tower``), and the normalized RMS (error / ``height_std_m``);
* wrong detections: a photo whose height is off by more than 0.5 m (and 5 stated std) with
  status ``ok`` is a silent failure; flagged ones are counted apart; photos off by more than
  5 stated std (whatever the size) are counted too (``beyond 5 std``);
* dp(V) of both sources against the hidden truth over 120-240 kt.

    python benchmarks/flyby_clutter.py [--seeds 101 102 103] [--shapes twin_jet ...]
        [--scale 0.3] [--cameras tower apron] [--no-radio] [--std-breakdown] [--sets-dir DIR]

``--sets-dir DIR`` keeps the rendered sets in ``DIR/<shape>_<cameras>_<seed>`` (rendered there
when missing, re-used when there: same measurements, only the rendering's CPU saved); the
folder must hold sets of the same ``--scale`` and clutter.

``--std-breakdown`` prints, per set, what makes the two-camera heights' errors: the part of
each camera's reference-point error across the fuselage axis (the height's largest term),
against the truth's image points, its RMS and the correlation of the two cameras' parts
(:func:`std_breakdown`).

The seeds of the benchmark (101-) are not those the detector's thresholds were set on
(1-9, in the tests).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flyby.io.site import read_site  # noqa: E402
from flyby.photogrammetry.process import process_folder  # noqa: E402
from flyby.physics.height import triangulate  # noqa: E402
from flyby.simulation.synthetic_flybys import FlybySetConfig, write_flyby_set  # noqa: E402
from flyby.simulation.synthetic_passes import KT, quadratic  # noqa: E402
from flyby.static.static_io import read_flight_log, static_from_files  # noqa: E402


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def std_breakdown(records, measurements, truth_photos, window_s: float = 0.5) -> dict:
    """The two-camera heights' error parts: per pair of ``ok`` photos of two cameras, the
    triangulated height moved by each camera's reference-point error across the fuselage
    axis alone (the detected point against the truth's): per camera its RMS [m] and that
    error's RMS [px], and the correlation of the two cameras' parts."""
    by_file = {p["file"]: p for p in truth_photos}
    ms = list(zip(records, measurements, strict=True))
    parts: dict[str, list[float]] = {}
    px: dict[str, list[float]] = {}
    for i, (ra, a) in enumerate(ms):
        if a.status != "ok" or a.lateral_source != "two cameras":
            continue
        partners = [(rb, b) for rb, b in ms[i + 1:] if b.status == "ok"
                    and b.detection is not None and rb.camera != ra.camera
                    and abs(rb.time - ra.time) <= window_s]
        if not partners:
            continue
        rb, b = partners[0]
        t = [np.asarray(by_file[r.file]["reference_px"], float) for r in (ra, rb)]
        cams = [a.camera, b.camera]
        h0 = triangulate(cams, t, cross_plane=True).height_m
        for k, (r, m) in enumerate(((ra, a), (rb, b))):
            ax = np.asarray(m.detection.axis_direction, float)
            perp = np.array([-ax[1], ax[0]])
            e = float((m.detection.reference_px - t[k]) @ perp)
            moved = list(t)
            moved[k] = t[k] + e * perp
            parts.setdefault(r.camera, []).append(
                triangulate(cams, moved, cross_plane=True).height_m - h0)
            px.setdefault(r.camera, []).append(e)
    names = sorted(parts)
    ok = len(names) == 2 and len(parts[names[0]]) > 2
    corr = float(np.corrcoef(parts[names[0]], parts[names[1]])[0, 1]) if ok else float("nan")
    return dict(n=len(parts[names[0]]) if names else 0,
                part_rms_m={c: rms(parts[c]) for c in names},
                cross_rms_px={c: rms(px[c]) for c in names}, correlation=corr)


#: A photo labelled ``border`` (taken early, the aircraft near the image border) is a bad
#: photo, one that must give no height, only if the aircraft is cut: a fuselage tip of the
#: truth within this many pixels of the border [px]. Wholly inside, it is measured as any
#: other: on set 303 (``--cameras tower``) the tail 19 px inside the border was measured
#: right to 0.5 px, as the tips of the other photos (0.18 m off with a std of 0.25 m: its
#: lateral offset from a fuselage seen 56 m along the runway).
BORDER_CUT_PX = 2.0


def bad_label(photo: dict, size_wh) -> str | None:
    """The truth's label of a bad photo, None for a good one (:data:`BORDER_CUT_PX`)."""
    bad = photo["bad"]
    if bad != "border" or "nose_px" not in photo or size_wh is None:
        return bad
    w, h = size_wh
    tips = np.array([photo["nose_px"], photo["tail_px"]], float)
    inside = float(np.min(np.concatenate([tips + 0.5, np.array([w, h]) - 0.5 - tips])))
    return bad if inside < BORDER_CUT_PX else None


def _image_size(path: Path):
    import cv2
    im = cv2.imread(str(path))
    return None if im is None else (im.shape[1], im.shape[0])


def evaluate(folder: Path, out: Path, workers: int = 2, verbose: bool = False,
             radio: bool = True, breakdown: bool = False) -> dict:
    """Process `folder` as ``flyby process [--flight LOG]`` and ``flyby static`` do; errors
    against the truth."""
    truth = json.loads((folder / "truth.json").read_text())
    res = process_folder(folder, out, workers=workers,
                         flight=folder / "flight_log.csv" if radio else None)
    details = {d["file"]: d for d in json.loads(res.details_json.read_text())["photos"]}
    photos = {p["file"]: p for p in truth["photos"]}
    err2, err1, z2, z1, silent, flagged, missed, far = [], [], [], [], [], [], [], []
    for row in res.rows:
        t = dict(photos[row.file])
        if t["bad"] == "border":
            t["bad"] = bad_label(t, _image_size(folder / row.file))
        d = details[row.file]
        if row.status != "ok":
            if t["bad"] is None:
                missed.append(f"{row.file}: {row.status}")
            if np.isfinite(row.height_m) and abs(row.height_m - t["reference_height_m"]) > 0.5:
                flagged.append(row.file)
            if verbose:
                print(f"  {row.file}: {row.status}")
            continue
        e = row.height_m - t["reference_height_m"]
        two = d.get("lateral_source") == "two cameras"
        (err2 if two else err1).append(e)
        (z2 if two else z1).append(e / row.height_std_m)
        if abs(e) > max(0.5, 5 * row.height_std_m) or t["bad"] is not None:
            silent.append(f"{row.file}: {e:+.2f} m (std {row.height_std_m:.2f} m)")
        elif abs(e) > 5 * row.height_std_m:
            far.append(f"{row.file}: {e:+.3f} m (std {row.height_std_m:.3f} m)")
    cal = static_from_files(read_site(folder), res.flybys_csv,
                            read_flight_log(folder / "flight_log.csv"))
    v = np.linspace(120, 240, 61) * KT
    dp_err = {src: float(np.max(np.abs(cal.speed_fits[src].predict(v)
                                       - quadratic(truth[src], v))))
              for src in ("noseboom", "basic")}
    used = sum(p.status == "ok" for p in cal.points)
    flagged_passes = [f"{p.name}: {p.status}" for p in cal.points if p.status != "ok"]
    extra = {}
    if breakdown:
        from flyby.io.site import read_photos
        extra["breakdown"] = std_breakdown(read_photos(folder), res.measurements,
                                           truth["photos"])
    return dict(err2=err2, err1=err1, z2=z2, z1=z1, silent=silent, flagged=flagged,
                missed=missed, far=far, dp=dp_err, n_rows=len(res.rows), n_ok=res.n_ok,
                passes_used=used, passes=len(cal.points), flagged_passes=flagged_passes,
                outliers={s: list(f.outlier_reasons) for s, f in cal.speed_fits.items()},
                **extra)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[101, 102, 103])
    ap.add_argument("--shapes", nargs="+", default=["twin_jet", "business_jet", "turboprop"])
    ap.add_argument("--scale", type=float, default=0.3)
    ap.add_argument("--cameras", nargs="+", default=["tower", "apron"])
    ap.add_argument("--no-clutter", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--no-radio", action="store_true",
                    help="flyby process without --flight (no radio altimeter to side with "
                         "one of two disagreeing cameras)")
    ap.add_argument("--std-breakdown", action="store_true",
                    help="per set, the two cameras' cross-axis error parts of the two-camera "
                         "heights and their correlation")
    ap.add_argument("--sets-dir", type=Path, default=None,
                    help="keep the rendered sets here (<shape>_<cameras>_<seed>) and re-use "
                         "them when present (same --scale and clutter)")
    args = ap.parse_args(argv)
    tot = {k: [] for k in ("err2", "err1", "z2", "z1", "silent", "flagged", "missed", "far")}
    dps = {"noseboom": [], "basic": []}
    for seed in args.seeds:
        for shape in args.shapes:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                folder = Path(tmp) / "set" if args.sets_dir is None else \
                    args.sets_dir / f"{shape}_{'-'.join(args.cameras)}_{seed}"
                cfg = FlybySetConfig(seed=seed, scale=args.scale, shape=shape,
                                     clutter=not args.no_clutter, cameras=tuple(args.cameras))
                if (folder / "truth.json").is_file():
                    kept = json.loads((folder / "truth.json").read_text())["config"]
                    want = dict(seed=seed, scale=args.scale, shape=shape,
                                clutter=not args.no_clutter, cameras=list(args.cameras))
                    if any(kept.get(k) != v for k, v in want.items()):
                        raise SystemExit(f"{folder}: a set rendered with {kept}, not {want}")
                else:
                    write_flyby_set(folder, cfg, workers=args.workers)
                t1 = time.perf_counter()
                r = evaluate(folder, Path(tmp) / "out", args.workers,
                             args.verbose, radio=not args.no_radio,
                             breakdown=args.std_breakdown)
                t2 = time.perf_counter()
            for k in tot:
                tot[k] += r[k]
            for s in dps:
                dps[s].append(r["dp"][s])
            print(f"seed {seed} {shape:12s}: {r['n_ok']}/{r['n_rows']} photos ok, height RMS "
                  f"two cameras {rms(r['err2']):.3f} m (n={len(r['err2'])}), one camera "
                  f"{rms(r['err1']):.3f} m (n={len(r['err1'])}); normalized RMS "
                  f"{rms(r['z2']):.2f} / {rms(r['z1']):.2f}; silent wrong {len(r['silent'])},"
                  f" beyond 5 std {len(r['far'])}, flagged {len(r['flagged'])}, good photos "
                  f"refused {len(r['missed'])}; "
                  f"passes used {r['passes_used']}/{r['passes']}; dp(V) worst error "
                  f"noseboom {r['dp']['noseboom']:.2f} Pa, basic {r['dp']['basic']:.2f} Pa "
                  f"(render {t1 - t0:.0f} s, process+static {t2 - t1:.0f} s)")
            if "breakdown" in r:
                b = r["breakdown"]
                each = ", ".join(f"{c} {b['part_rms_m'][c]:.4f} m RMS ({b['cross_rms_px'][c]:.3f}"
                                 f" px)" for c in b["part_rms_m"])
                print(f"    two-camera error parts across the axis ({b['n']} pairs): {each};"
                      f" correlation {b['correlation']:+.2f}")
            for s in r["silent"]:
                print(f"    SILENT {s}")
            for s in r["far"]:
                print(f"    beyond 5 std {s}")
            for s in r["missed"]:
                print(f"    refused {s}")
            for s in r["flagged_passes"]:
                print(f"    pass flagged {s}")
            for src, o in r["outliers"].items():
                for s in o:
                    print(f"    {src} outlier {s}")
    print(f"overall: height RMS two cameras {rms(tot['err2']):.3f} m (max "
          f"{np.max(np.abs(tot['err2']), initial=0):.3f} m, n={len(tot['err2'])}), one camera "
          f"{rms(tot['err1']):.3f} m (n={len(tot['err1'])}); normalized RMS two cameras "
          f"{rms(tot['z2']):.2f}, one camera {rms(tot['z1']):.2f}; silent wrong "
          f"{len(tot['silent'])}, beyond 5 std {len(tot['far'])}, flagged "
          f"{len(tot['flagged'])}, good photos refused "
          f"{len(tot['missed'])}; dp(V) worst error over 120-240 kt: noseboom max "
          f"{max(dps['noseboom']):.2f} Pa, basic max {max(dps['basic']):.2f} Pa")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
