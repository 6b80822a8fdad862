"""Renders the tower photographs shown in the README into images/ (and prints their sizes).

* ``flyby_tower_east.jpg``: a pass of the simulated campaign (``flowangles simulate``'s
  small campaign, pass 1) seen by the tower camera ``east``, at its true pose;
* ``flyby_hazy_west.jpg``: a camera across the runway, a pass 12 m left of the centreline
  flown the other way, with haze, vignetting, blur, spurious bright spots and two lights
  out;
* ``flyby_overlay.jpg``: what ``flyby process`` found in the first: lights reprojected with
  the refined orientation, fuselage axis, nose, tail, reference point, height (with a
  magnified inset of the aircraft).

    python benchmarks/flyby_images.py [--out images] [--scale 0.3]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import cv2
import numpy as np

from flowangles.simulation.io import write_simulation
from flowangles.simulation.photos import render_campaign_photos
from flowangles.simulation.simulator import SimulationConfig, build_campaign, default_campaign
from flyby.io.atomic import atomic_write_bytes
from flyby.io.site import read_photos, read_site
from flyby.photogrammetry.overlay import draw_overlay
from flyby.photogrammetry.photo_measure import measure_photo
from flyby.photogrammetry.process import read_image
from flyby.physics.aircraft_mesh import twin_jet_mesh
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, default_lights, render_photo


def _jpeg(path: Path, rgb: np.ndarray, quality: int) -> int:
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    atomic_write_bytes(path, buf.tobytes())
    return len(buf)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("images"))
    ap.add_argument("--scale", type=float, default=0.3)
    ap.add_argument("--quality", type=int, default=85)
    args = ap.parse_args(argv)
    cfg = SimulationConfig(small=True)
    campaign = build_campaign(cfg, [s for s in default_campaign(cfg) if s.kind == "flyby"])
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_simulation(tmp, campaign, photos=False)
        render_campaign_photos(campaign, paths["flyby"], scale=args.scale, jpeg_quality=95)
        site = read_site(paths["flyby"])
        rec = read_photos(paths["flyby"])[0]
        img = read_image(rec.resolve(paths["flyby"]))
    m = measure_photo(img, site.camera(rec.camera), site.light_positions,
                      fuselage_length_m=site.fuselage_length_m,
                      fuselage_diameter_m=site.fuselage_diameter_m,
                      reference_station_m=site.reference_station_m)
    truth = campaign.photos[0]
    sizes = {"flyby_tower_east.jpg": _jpeg(args.out / "flyby_tower_east.jpg", img, args.quality)}
    sizes["flyby_overlay.jpg"] = _jpeg(args.out / "flyby_overlay.jpg",
                                       draw_overlay(img, m, site.light_positions), args.quality)
    names, lights = default_lights()
    cam = CameraModel([0.0, 160.0, 12.0], np.radians([-89.4, 4.2, -0.3]), 6200.0, 6200.0,
                      2735.5, 1823.5, [-0.03, 0.01, 0, 0, 0], (5472, 3648), "west"
                      ).scaled(args.scale)
    nz = Nuisances(noise_std=2.5, blur_sigma_px=0.6, visibility_m=6000.0, vignetting=0.3,
                   spurious_spots=4, missing_lights=(3, 14), jpeg_quality=None,
                   aircraft_motion_px=1.5)
    hazy = render_photo(cam, lights, aircraft=twin_jet_mesh(), aircraft_position_m=[8.0, 12.0,
                                                                                     41.0],
                        aircraft_attitude_rad=np.radians([-2.0, 3.5, 181.0]), nuisances=nz,
                        seed=5).image
    sizes["flyby_hazy_west.jpg"] = _jpeg(args.out / "flyby_hazy_west.jpg", hazy, args.quality)
    h, w = img.shape[:2]
    for name, n in sizes.items():
        print(f"{args.out / name}: {n / 1024:.0f} KB")
    print(f"{w}x{h} px; pass 1 east: true height {truth.reference_height_m:.2f} m, measured "
          f"{m.height.height_m:.2f} +- {m.height.height_std_m:.2f} m ({m.status})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
