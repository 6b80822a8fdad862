"""Benchmark of the tower-flyby photogrammetry on rendered 20-megapixel photographs.

Renders N flyby passes seen by two cameras (the tower camera 'east' and a second camera
'west' across the runway), each with a random aircraft position (lateral offset up to
+-15 m), attitude and camera orientation (first guess off by about a degree), and
moderate nuisances; then measures each photograph with `flyby process`'s
:func:`flyby.photogrammetry.process.measure_photo` (lights -> orientation -> aircraft -> height
with the lateral offset from the apparent fuselage length), and also the centreline-plane height
(every third pass flies on the centreline) and the two-camera triangulation. Prints the
time per photograph on one thread and the errors against the truth.

    python benchmarks/flyby_photogrammetry.py [N] [--scale S]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")        # one core, as the target says
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from flyby.io.site import Camera  # noqa: E402
from flyby.photogrammetry.lights import detect_spots  # noqa: E402
from flyby.photogrammetry.process import measure_photo  # noqa: E402
from flyby.physics.aircraft_mesh import twin_jet_mesh  # noqa: E402
from flyby.physics.camera import CameraModel  # noqa: E402
from flyby.physics.height import height_from_plane, triangulate  # noqa: E402
from flyby.simulation.render import Nuisances, default_lights, render_photo  # noqa: E402

cv2.setNumThreads(1)

LENGTH, DIAM, REF = 20.6, 2.8, 6.0


def cameras(rng, scale):
    """True cameras (orientation off the nominal by about a degree) and their site entries."""
    nominal = {"east": ([0.0, -152.0, 31.0], [90.0, 2.0, 0.0]),
               "west": ([0.0, 160.0, 12.0], [-90.0, 4.0, 0.0])}
    out = {}
    for name, (pos, ori) in nominal.items():
        true = np.radians(np.array(ori) + rng.normal(0.0, [0.8, 0.3, 0.5]))
        cam = CameraModel(pos, true, 6200.0, 6200.0, 2735.5, 1823.5,
                          [-0.03, 0.01, 0.0, 0.0, 0.0], (5472, 3648), name).scaled(scale)
        site = Camera(name, cam.position_m, cam.fx, cam.fy, cam.cx, cam.cy, cam.distortion,
                      np.array(ori, float), cam.image_size_px)
        out[name] = (cam, site)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=6, help="number of passes")
    ap.add_argument("--scale", type=float, default=1.0, help="image scale (1 = 5472x3648)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    names, lights = default_lights()
    mesh = twin_jet_mesh(LENGTH, DIAM, REF)
    rng = np.random.default_rng(args.seed)
    t_render, t_measure, c_render, c_measure = [], [], [], []
    cen, ori_err, ori_z, ref_err = [], [], [], []
    h_plane, h_len, h_tri, y_len, y_tri, z_len, z_tri, z_plane = [], [], [], [], [], [], [], []
    for k in range(args.n):
        cams = cameras(rng, args.scale)
        pos = np.array([rng.uniform(-40, 40), 0.0 if k % 3 == 0 else rng.uniform(-15, 15),
                        rng.uniform(38, 55)])
        att = np.radians([rng.uniform(-2, 2), rng.uniform(1, 6),
                          (0.0 if k % 2 == 0 else 180.0) + rng.uniform(-1, 1)])
        nz = Nuisances(noise_std=2.0, blur_sigma_px=0.5, spurious_spots=3, jpeg_quality=92,
                       aircraft_motion_px=1.0 * args.scale * 4)
        seen = {}
        for name, (cam, guess) in cams.items():  # guess: the site camera (first guess)
            t0, p0 = time.perf_counter(), time.process_time()
            r = render_photo(cam, lights, aircraft=mesh, aircraft_position_m=pos,
                             aircraft_attitude_rad=att, nuisances=nz, seed=100 * k + len(seen))
            t1, p1 = time.perf_counter(), time.process_time()
            m = measure_photo(r.image, guess, lights, fuselage_length_m=LENGTH,
                              fuselage_diameter_m=DIAM, reference_station_m=REF,
                              light_sigma_px=float(np.hypot(1.6, 0.5)))
            t2, p2 = time.perf_counter(), time.process_time()
            t_render.append(t1 - t0)
            t_measure.append(t2 - t1)
            c_render.append(p1 - p0)
            c_measure.append(p2 - p1)
            if m.status != "ok":
                print(f"pass {k} {name}: {m.status}")
                continue
            spots_uv = detect_spots(r.image, sigma_px=np.hypot(1.6, 0.5)).uv
            pcam, det, pose, hl = m.camera, m.detection, m.pose, m.height
            clear = [s == "visible" and cam.in_image(uv, 8.0)
                     for s, uv in zip(r.light_state, r.light_px, strict=True)]
            for uv_true in r.light_px[clear]:
                d = np.linalg.norm(spots_uv - uv_true, axis=1)
                if d.min() < 1.0:
                    cen.append((spots_uv[np.argmin(d)] - uv_true)[None])
            d_or = pose.orientation_rad - cam.orientation_rad
            ori_err.append(np.degrees(d_or))
            ori_z.append(d_or / pose.std_rad)
            ref_err.append(np.linalg.norm(det.reference_px - r.reference_px))
            hp = height_from_plane(pcam, det.reference_px, pixel_cov=det.reference_cov_px2,
                                   orientation_cov=pose.covariance)
            if abs(pos[1]) < 1.0:
                h_plane.append(hp.height_m - pos[2])
                z_plane.append((hp.height_m - pos[2]) / hp.height_std_m)
            h_len.append(hl.height_m - pos[2])
            y_len.append(hl.y_plane_m - pos[1])
            z_len.append((hl.height_m - pos[2]) / hl.height_std_m)
            seen[name] = (pcam, det, pose)
        if len(seen) == 2:
            (c1, d1, p1), (c2, d2, p2) = seen.values()
            ht = triangulate([c1, c2], [d1.reference_px, d2.reference_px],
                             pixel_covs=[d1.reference_cov_px2, d2.reference_cov_px2],
                             orientation_covs=[p1.covariance, p2.covariance])
            h_tri.append(ht.height_m - pos[2])
            y_tri.append(ht.y_plane_m - pos[1])
            z_tri.append((ht.height_m - pos[2]) / ht.height_std_m)

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")

    w, h = cams["east"][0].image_size_px
    cen = np.concatenate(cen) if cen else np.zeros((0, 2))
    print(f"{args.n} passes x 2 cameras, {w}x{h} px")
    print(f"time per photo, one thread: render {np.mean(t_render):.2f} s wall / "
          f"{np.mean(c_render):.2f} s CPU, measure {np.mean(t_measure):.2f} s wall / "
          f"{np.mean(c_measure):.2f} s CPU (max {np.max(c_measure):.2f} s CPU)")
    print(f"light centroids (8 px or more inside the frame): RMS {rms(cen):.3f} px, max "
          f"{np.abs(cen).max():.3f} px ({len(cen)} lights)")
    ori_err, ori_z = np.array(ori_err), np.array(ori_z)
    print(f"orientation error: max |yaw, pitch, roll| = {np.abs(ori_err).max(0).round(5)} deg; "
          f"normalized RMS {np.sqrt((ori_z ** 2).mean(0)).round(2)}")
    print(f"reference point: RMS {rms(ref_err):.2f} px, max {np.max(ref_err):.2f} px")
    print(f"height, one camera, centreline plane (|y| < 1 m): RMS {rms(h_plane):.3f} m "
          f"(n={len(h_plane)}), normalized RMS {rms(z_plane):.2f}")
    print(f"height, one camera, offset from length: RMS {rms(h_len):.3f} m, max "
          f"{np.max(np.abs(h_len)):.3f} m; lateral RMS {rms(y_len):.2f} m; "
          f"normalized RMS {rms(z_len):.2f}")
    print(f"height, two cameras: RMS {rms(h_tri):.3f} m, max {np.max(np.abs(h_tri)):.3f} m; "
          f"lateral RMS {rms(y_tri):.3f} m; normalized RMS {rms(z_tri):.2f} (n={len(h_tri)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
