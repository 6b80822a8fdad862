"""A rendered tower-flyby set with the nuisances of issue 13, and its flight log and truth.

The 16 passes of the paper's Table 1 at 27-59 m above the runway, lateral offsets up to
15 m, flown in both directions, photographed by two cameras firing together from different
positions on the same side of the runway: the tower camera (``tower``, 4000 x 2667 px at
full size) and an oblique camera on the apron (``apron``, 3000 x 2000 px), each with its own
distortion and a first-guess orientation off by a fraction of a degree. With ``clutter``:
thin cloud streaks fixed in the world, a sky gradient, haze, a little glare and a treeline
beyond the runway (the lowest passes are seen against it from the tower). One light is
burnt out in every photo. ``bad_photos`` adds three photos that must give no height: an
unreadable file, a photo shot before the aircraft entered the frame, one with the aircraft
cut by the image border.

The flight log (``flight_log.csv``: ``t, pst, pst_nb, ptot, oat, h_rad, theta, phi, flaps``
at 20 Hz over 20 s per pass) carries hidden position errors of both static sources
(:func:`flyby.simulation.synthetic_passes.quadratic` of the calibrated airspeed) and a radio
altimeter of the reference point's height with noise. :func:`write_flyby_set` writes the folder and
returns the truth (also written as ``truth.json``). Deterministic for a seed.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

from flyby.io.atomic import atomic_write_bytes, write_json
from flyby.io.flightdata import write_flight_csv
from flyby.io.site import Camera, Light, PhotoRecord, Site, write_photos, write_site
from flyby.physics.aircraft_mesh import aircraft_mesh
from flyby.physics.airdata import impact_pressure_from_cas
from flyby.physics.atmosphere import height_to_pressure
from flyby.physics.camera import CameraModel, look_at_orientation
from flyby.simulation.render import Nuisances, default_lights, render_all, render_photo
from flyby.simulation.scene import CLUTTER
from flyby.simulation.synthetic_passes import KT, TABLE1, quadratic

__all__ = ["FlybySetConfig", "FlybySet", "write_flyby_set", "set_cameras", "FLIGHT_LOG"]

FLIGHT_LOG = "flight_log.csv"
_DIMS = {"twin_jet": (20.6, 2.8, 6.0), "business_jet": (15.4, 1.9, 4.5),
         "turboprop": (22.7, 2.6, 6.0)}


@dataclass(frozen=True)
class FlybySetConfig:
    """What to render.

    Attributes
    ----------
    seed : int   of everything (positions, orientations, noise, clouds).
    scale : float   image size relative to the full size, in (0, 1].
    shape : str   ``twin_jet``, ``business_jet`` or ``turboprop``.
    clutter : bool   clouds, sky gradient, haze, glare and the treeline.
    cameras : tuple of str   of ``tower`` and ``apron``.
    bad_photos : bool   the three photos that must give no height.
    heights_m : tuple (lo, hi)   of the passes' heights [m] (the lowest pass is at `lo`).
    max_lateral_m : float   largest lateral offset of a pass [m].
    radio_std_m : float   noise of the radio altimeter [m].
    noseboom, basic : tuple of 3 floats   hidden position errors ``c0 + c1 V + c2 V^2`` [Pa].
    nuisances : dict   overrides of the photos' :class:`flyby.simulation.scene.Nuisances`.
    passes : tuple of int or None   render only these passes (0-based indices into Table 1;
        the flight log and the truth hold them only), e.g. for fast tests.
    """

    seed: int = 0
    scale: float = 0.3
    shape: str = "twin_jet"
    clutter: bool = True
    cameras: tuple[str, ...] = ("tower", "apron")
    bad_photos: bool = True
    heights_m: tuple[float, float] = (27.0, 59.0)
    max_lateral_m: float = 15.0
    radio_std_m: float = 0.15
    noseboom: tuple[float, float, float] = (15.0, -0.6, 0.011)
    basic: tuple[float, float, float] = (1.0, 0.0, 1e-4)
    nuisances: dict = field(default_factory=dict)
    passes: tuple[int, ...] | None = None


@dataclass(frozen=True)
class FlybySet:
    """What :func:`write_flyby_set` wrote, and the truth."""

    folder: Path
    flight_log: Path
    truth: dict


def set_cameras(rng: np.random.Generator, scale: float, names=("tower", "apron")):
    """True cameras and their site entries (first guesses rounded to the degree)."""
    specs = {"tower": ([0.0, -152.0, 31.0], 4400.0, (4000, 2667),
                       [-0.045, 0.012, 0.0, 0.0, 0.0], None, [90.0, -2.0, 0.0]),
             "apron": ([-80.0, -115.0, 10.0], 3000.0, (3000, 2000),
                       [-0.085, 0.03, 0.0004, -0.0003, 0.0], [5.0, 0.0, 36.0], None)}
    out = {}
    for name in names:
        pos, f, size, dist, target, ori = specs[name]
        if ori is None:
            ori = np.degrees(look_at_orientation(pos, target))
            ori[2] = 0.0
        guess = np.round(np.asarray(ori, float), 0)
        true = np.radians(guess + rng.normal(0.0, [0.5, 0.3, 0.3]))
        w, h = size
        cam = CameraModel(pos, true, f, f * 1.0003, (w - 1) / 2 + 3.5, (h - 1) / 2 - 2.5, dist,
                          size, name).scaled(scale)
        site = Camera(name, cam.position_m, cam.fx, cam.fy, cam.cx, cam.cy, cam.distortion,
                      guess, cam.image_size_px)
        out[name] = (cam, site)
    return out


def _render(task):
    path, cam, lights, mesh, pos, att, nz, seed = task
    r = render_photo(cam, lights, aircraft=mesh, aircraft_position_m=pos,
                     aircraft_attitude_rad=att, nuisances=nz, seed=seed)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(r.image, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, 92])
    atomic_write_bytes(path, buf.tobytes())
    return {"reference_px": r.reference_px, "nose_px": r.nose_px, "tail_px": r.tail_px}


def write_flyby_set(folder: str | os.PathLike, config: FlybySetConfig = FlybySetConfig(),
                    *, workers: int = 2,
                    progress: Callable[[int, int], None] | None = None) -> FlybySet:
    """Write ``site.toml``, ``photos.csv``, the photos, ``flight_log.csv`` and
    ``truth.json`` of a rendered flyby set into `folder` (module docstring)."""
    cfg = config
    if cfg.shape not in _DIMS:
        raise ValueError(f"shape must be one of {', '.join(_DIMS)}, got {cfg.shape!r}")
    if not 0 < cfg.scale <= 1:
        raise ValueError(f"scale must be in (0, 1], got {cfg.scale!r}")
    unknown = [c for c in cfg.cameras if c not in ("tower", "apron")]
    if unknown or not cfg.cameras:
        raise ValueError(f"cameras must be 'tower' and/or 'apron', got {cfg.cameras!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng([cfg.seed, 13])
    length, diam, ref = _DIMS[cfg.shape]
    mesh = aircraft_mesh(cfg.shape)
    names, lights = default_lights()
    cams = set_cameras(rng, cfg.scale, cfg.cameras)
    site = Site(None, 83.0, 1012.0, 18.0, length, diam, ref,
                tuple(s for _, s in cams.values()),
                tuple(Light(n, p) for n, p in zip(names, lights, strict=True)))
    write_site(folder, site)
    base = dict(noise_std=2.0, spurious_spots=2, jpeg_quality=None,
                aircraft_motion_px=1.0 * cfg.scale, missing_lights=(int(rng.integers(22, 30)),),
                cloud_seed=cfg.seed)
    if cfg.clutter:
        base.update(CLUTTER)
    base.update(cfg.nuisances)
    nz = Nuisances(**base)
    lo, hi = cfg.heights_m
    heights = np.concatenate([[lo], rng.uniform(lo, hi, len(TABLE1) - 2), [hi]])
    rng.shuffle(heights)
    t0_k, qnh, elev = 291.15, 101200.0, 83.0
    log_chunks, records, tasks, photos, passes = [], [], [], [], []
    t = 1000.0
    for k, (flaps, kias) in enumerate(TABLE1):
        v = kias * KT
        direction = 1.0 if k % 2 == 0 else -1.0
        y = float(rng.uniform(-cfg.max_lateral_m, cfg.max_lateral_m))
        h = float(heights[k])
        pitch = np.radians({14: 1.5, 5: 3.0, 1: 4.0, -6: 5.0}[flaps] - (kias - 120) / 60.0)
        att = np.array([np.radians(rng.normal(0, 1.0)), pitch,
                        (0.0 if direction > 0 else np.pi) + np.radians(rng.normal(0, 0.8))])
        x_abeam = float(rng.uniform(-12.0, 12.0))
        shots = [(c, 0.0) for c in cfg.cameras]
        if cfg.bad_photos and k in (3, 9, 12):
            shots.append((cfg.cameras[0], {3: 0.0, 9: -1.8, 12: -0.9}[k]))
        for j, (cname, dt) in enumerate(shots):
            bad = j >= len(cfg.cameras)
            tt = t + dt + (float(rng.normal(0, 0.01)) if not bad else 0.0)
            x = x_abeam + direction * v * (tt - t)
            pos = np.array([x, y, h])
            suffix = "" if not bad else {3: "_unreadable", 9: "_early", 12: "_border"}[k]
            file = f"pass{k + 1:02d}_{cname}{suffix}.jpg"
            records.append(PhotoRecord(file, cname, round(tt, 4)))
            photos.append({"file": file, "camera": cname, "time": tt, "pass": k,
                           "reference_position_m": pos.tolist(), "reference_height_m": h,
                           "bad": suffix[1:] if bad else None})
            if suffix == "_unreadable":
                atomic_write_bytes(folder / file, b"\xff\xd8\xff\xe0 truncated")
                continue
            seed = zlib.crc32(f"{cfg.seed}:{file}".encode())
            tasks.append((folder / file, cams[cname][0], lights, mesh, pos, att, nz, seed))
        passes.append({"pass": k, "flaps": flaps, "kias": kias, "vcas": v, "height_m": h,
                       "y_m": y, "direction": direction, "time": t})
        tl = np.arange(t - 10.0, t + 10.0, 0.05)
        n = tl.size
        p = height_to_pressure(elev + h, qnh, t0_k)
        log_chunks.append(dict(
            t=tl, pst=p + quadratic(cfg.basic, v) + rng.normal(0, 2.0, n),
            pst_nb=p + quadratic(cfg.noseboom, v) + rng.normal(0, 2.0, n),
            ptot=p + impact_pressure_from_cas(v) + rng.normal(0, 1.0, n),
            oat=np.full(n, t0_k - 0.0065 * (elev + h)),
            h_rad=h + rng.normal(0, cfg.radio_std_m, n),
            theta=np.full(n, pitch), phi=np.full(n, att[0]), flaps=np.full(n, float(flaps))))
        t += 150.0
    if cfg.passes is not None:
        keep = set(cfg.passes)
        sel = [i for i, ph in enumerate(photos) if ph["pass"] in keep]
        records = [records[i] for i in sel]
        photos = [photos[i] for i in sel]
        tasks = [tk for tk in tasks if int(Path(tk[0]).name[4:6]) - 1 in keep]
        passes = [p for p in passes if p["pass"] in keep]
        log_chunks = [c for k, c in enumerate(log_chunks) if k in keep]
    write_photos(folder, records)
    log = {name: np.concatenate([c[name] for c in log_chunks]) for name in log_chunks[0]}
    flight = write_flight_csv(folder / FLIGHT_LOG, log)
    done = render_all(_render, tasks, workers, progress)
    by_file = {Path(task[0]).name: r for task, r in zip(tasks, done, strict=True)}
    for ph in photos:
        ph.update({k: np.asarray(v).tolist() for k, v in by_file.get(ph["file"], {}).items()})
    truth = {"config": {**{k: getattr(cfg, k) for k in ("seed", "scale", "shape", "clutter",
                                                          "bad_photos", "radio_std_m")},
                        "cameras": list(cfg.cameras)},
             "noseboom": list(cfg.noseboom), "basic": list(cfg.basic),
             "passes": passes, "photos": photos,
             "nuisances": {k: v for k, v in replace(nz).__dict__.items()}}
    write_json(folder / "truth.json", truth)
    return FlybySet(folder, flight, truth)
