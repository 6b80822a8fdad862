"""A small flyby folder of rendered photographs with known truth, for the picks tests.

Cameras (1368 x 912 px, a quarter of 5472 x 3648): ``east`` on the tower, ``west`` across
the runway, and ``bumped``: the east camera again, but its first-guess orientation in the
site file is 15 deg off in yaw (beyond what the automatic light matching searches), as if
the camera had been knocked. Photos:

* ``p0_east.png``, ``p0_west.png``: a pass 9 m right of the centreline at 45 m;
* ``low_east.png``: a pass at 20 m, below the tower camera, so that the aircraft is seen
  against the ground, and smeared by 30 px of motion blur (the camera did not pan with
  it): no sharp silhouette, so the automatic detection finds no aircraft;
* ``bumped.png``: the pass of ``p0`` seen by the bumped camera (lights not matched).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from flyby.io.site import Camera, Light, PhotoRecord, Site, write_photos, write_site
from flyby.physics.aircraft_mesh import twin_jet_mesh
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, default_lights, render_photo

NAMES, LIGHTS = default_lights()
LENGTH, DIAM, REF = 20.6, 2.8, 6.0
MESH = twin_jet_mesh(LENGTH, DIAM, REF)
NOMINAL = {"east": ([0.0, -152.0, 31.0], [90.0, 2.0, 0.0]),
           "west": ([0.0, 160.0, 12.0], [-90.0, 4.0, 0.0])}
TRUE_OFFSET_DEG = {"east": [0.7, -0.3, 0.4], "west": [-0.5, 0.2, -0.3]}
SCALE = 0.25
P0 = (np.array([4.0, -9.0, 45.0]), np.radians([1.0, 3.0, 0.0]))
LOW = (np.array([-3.0, 2.0, 20.0]), np.radians([0.5, 2.0, 0.0]))


def true_camera(name: str) -> CameraModel:
    pos, ori = NOMINAL[name]
    return CameraModel(pos, np.radians(np.add(ori, TRUE_OFFSET_DEG[name])), 6200.0, 6200.0,
                       2735.5, 1823.5, [-0.03, 0.01, 0, 0, 0], (5472, 3648), name).scaled(SCALE)


def site_camera(name: str, guess_deg=None) -> Camera:
    cam = true_camera("east" if name == "bumped" else name)
    guess = NOMINAL["east" if name == "bumped" else name][1] if guess_deg is None else guess_deg
    return Camera(name, cam.position_m, cam.fx, cam.fy, cam.cx, cam.cy, cam.distortion,
                  np.array(guess, float), cam.image_size_px)


def make_folder(d: Path) -> dict[str, object]:
    """Write the folder into `d`; returns the RenderResult of each photo by file name."""
    site = Site(None, 83.0, 1012.0, 18.0, LENGTH, DIAM, REF,
                (site_camera("east"), site_camera("west"),
                 site_camera("bumped", [105.0, 2.0, 0.0])),
                tuple(Light(n, p) for n, p in zip(NAMES, LIGHTS, strict=True)))
    write_site(d, site)
    nz = Nuisances(noise_std=2.0, spurious_spots=1, jpeg_quality=95)
    shots = [("p0_east.png", "east", "east", P0, 10.0), ("p0_west.png", "west", "west", P0, 10.05),
             ("low_east.png", "east", "east", LOW, 60.0),
             ("bumped.png", "bumped", "east", P0, 10.02)]
    out = {}
    for k, (fname, _, true_name, (pos, att), _) in enumerate(shots):
        blur = replace(nz, aircraft_motion_px=30.0) if fname == "low_east.png" else nz
        r = render_photo(true_camera(true_name), LIGHTS, aircraft=MESH, aircraft_position_m=pos,
                         aircraft_attitude_rad=att, nuisances=blur,
                         seed=31 + (k if k != 3 else 0))
        cv2.imwrite(str(d / fname), cv2.cvtColor(r.image, cv2.COLOR_RGB2BGR))
        out[fname] = r
    write_photos(d, [PhotoRecord(f, c, t) for f, c, _, _, t in shots])
    return out
