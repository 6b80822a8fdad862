"""Benchmark of the whole flyby chain on the simulated campaign: photos -> heights -> sources.

Simulates the tower passes of the campaign (the paper's 16 flybys of Table 1 at 150 ft,
``flowangles.simulation.simulator``), renders each photograph at its true pose
(:func:`flowangles.simulation.photos.render_campaign_photos`), measures them with
``flyby process`` (:func:`flyby.photogrammetry.process.process_folder`) and compares the heights
with the truth; then reduces the passes with the flight log as ``flyby static`` does and compares
the two height sources, cameras and radio altimeter (antenna lever arm corrected, as in the
paper's Fig. 4), with the truth. The two tower cameras stand side by side, so every height
is a single-camera one with the lateral offset from the apparent fuselage length.

    python benchmarks/flyby_campaign_photos.py [--scale 1.0] [--seed 2003] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from flowangles.simulation.io import write_simulation  # noqa: E402
from flowangles.simulation.photos import render_campaign_photos  # noqa: E402
from flowangles.simulation.simulator import (  # noqa: E402
    NOSE_TIP,
    REFERENCE_STATION,
    SimulationConfig,
    build_campaign,
    default_campaign,
)
from flyby.io.site import read_photos, read_site, write_site  # noqa: E402
from flyby.photogrammetry.photo_measure import measure_photo  # noqa: E402
from flyby.photogrammetry.process import process_folder, read_image  # noqa: E402
from flyby.static.static_io import read_flight_log, static_from_files  # noqa: E402

cv2.setNumThreads(1)


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="image scale (1 = 5472x3648)")
    ap.add_argument("--seed", type=int, default=2003)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    cfg = SimulationConfig(seed=args.seed)
    t0 = time.perf_counter()
    campaign = build_campaign(cfg, [s for s in default_campaign(cfg) if s.kind == "flyby"])
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_simulation(tmp, campaign, photos=False)
        flyby = paths["flyby"]
        t1 = time.perf_counter()
        rendered = render_campaign_photos(campaign, flyby, scale=args.scale,
                                          workers=args.workers)
        t2 = time.perf_counter()
        site = read_site(flyby)
        truth = json.loads(paths["truth"].read_text())
        antenna = np.asarray(truth["positions_m"]["radio_altimeter_antenna"], float) - (
            NOSE_TIP - [REFERENCE_STATION, 0.0, 0.0])        # from the reference point
        write_site(flyby, replace(site, path=None, radio_antenna_m=antenna))
        res = process_folder(flyby, Path(tmp) / "out", workers=args.workers)
        t3 = time.perf_counter()
        records = read_photos(flyby)
        cpu = []
        for rec in records[:4]:                         # one core, in this process
            c0 = time.process_time()
            img = read_image(rec.resolve(flyby))
            measure_photo(img, site.camera(rec.camera), site.light_positions,
                          fuselage_length_m=site.fuselage_length_m,
                          fuselage_diameter_m=site.fuselage_diameter_m,
                          reference_station_m=site.reference_station_m)
            cpu.append(time.process_time() - c0)
        cal = static_from_files(read_site(flyby), res.flybys_csv,
                                read_flight_log(paths["campaign"] / "flyby_log.csv"))
    photos = {Path(p["file"]).stem: p for p in truth["flyby"]["photos"]}
    dz, z, dy = [], [], []
    for row in res.rows:
        if row.status != "ok":
            print(f"{row.file}: {row.status}")
            continue
        t = photos[Path(row.file).stem]
        dz.append(row.height_m - t["reference_height_m"])
        z.append(dz[-1] / row.height_std_m)
        dy.append(row.y_m - t["reference_position_m"][1])
    n = len(res.rows)
    w, h = rendered.image_size_px["east"]
    print(f"{len(cal.points)} passes, {n} photos of {w}x{h} px; simulation {t1 - t0:.1f} s wall")
    print(f"render: {(t2 - t1) / n:.2f} s per photo wall ({args.workers} workers); flyby process: "
          f"{(t3 - t2) / n:.2f} s per photo wall ({args.workers} workers); JPEG decoding and "
          f"measurement {np.mean(cpu):.2f} s CPU per photo on one core")
    print(f"photos with a height: {res.n_ok} of {n}")
    print(f"height of the reference point, one camera (offset from length): RMS "
          f"{rms(dz):.3f} m, mean {np.mean(dz):+.3f} m, max |{np.max(np.abs(dz)):.3f}| m; "
          f"normalized RMS {rms(z):.2f}; lateral offset RMS {rms(dy):.2f} m")
    print("pass  cameras-truth  radio-truth  cameras-radio [m]")
    cam_err, rad_err = [], []
    for p in cal.points:
        tt = np.mean([photos[Path(f).stem]["reference_height_m"] for f in p.files])
        cam_err.append(p.height_m - tt)
        rad_err.append(p.height_radio_m - tt)
        print(f"{p.name}  {cam_err[-1]:+13.3f}  {rad_err[-1]:+11.3f}  "
              f"{p.height_m - p.height_radio_m:+13.3f}")
    print(f"sources over the passes: cameras RMS {rms(cam_err):.3f} m, radio altimeter "
          f"(window mean, lever arm corrected) RMS {rms(rad_err):.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
