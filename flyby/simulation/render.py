"""Synthetic tower photographs with exact truth (issue 4).

A photograph is composed in this order: sky and hazy textured ground (computed on a coarse
grid of rays, then resized: both are smooth), the runway and its markings (polygons clipped
to the view frustum, edges densified so that lens distortion bends them, anti-aliased),
marker/edge lights (pixel-integrated Gaussian blobs at the projection of their surveyed
positions), the aircraft (its mesh rasterized by the painter's algorithm in a 4x
supersampled crop, flat Lambert shading, then area-averaged: anti-aliased edges), and the
nuisances asked for (vignetting, exposure, blur, noise, JPEG). A 5472 x 3648 photograph takes
about half a second.

Images are ``uint8`` arrays of shape (H, W, 3) in **RGB** order (convert before
``cv2.imwrite``). Pixel coordinates are ``(u, v)`` = (column, row), OpenCV's convention.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

import cv2
import numpy as np

from flyby.physics.aircraft_mesh import AircraftMesh, body_to_runway
from flyby.physics.camera import as_camera
from flyby.simulation.raster import add_blob, add_noise, draw_aircraft, draw_background, draw_runway
from flyby.simulation.scene import (
    LIGHT_COLOUR,
    Nuisances,
    RenderResult,
    RunwayLayout,
    check_nuisances,
    default_lights,
    transmission,
)

__all__ = ["RunwayLayout", "Nuisances", "RenderResult", "default_lights", "render_all",
           "render_photo"]

_RUNWAY, _CLEAN = RunwayLayout(), Nuisances()


def render_photo(camera, lights_m, *, aircraft: AircraftMesh | None = None,
                 aircraft_position_m=None, aircraft_attitude_rad=(0.0, 0.0, 0.0),
                 runway: RunwayLayout = _RUNWAY, nuisances: Nuisances = _CLEAN,
                 seed: int = 0) -> RenderResult:
    """Render a tower photograph and its truth.

    Parameters
    ----------
    camera : CameraModel or site camera
        Needs ``image_size_px`` and an orientation (the true one).
    lights_m : array_like (N, 3)
        Surveyed light positions, runway frame [m].
    aircraft : AircraftMesh, optional
        From :func:`flyby.physics.aircraft_mesh.twin_jet_mesh`.
    aircraft_position_m : array_like (3,)
        Runway-frame position of the aircraft reference point [m].
    aircraft_attitude_rad : array_like (3,)
        (roll, pitch, yaw) [rad] relative to the runway-aligned NED frame.
    runway : RunwayLayout
    nuisances : Nuisances
    seed : int
        Seed of the noise, the spurious spots and the ground texture.

    Returns
    -------
    RenderResult
    """
    cam = as_camera(camera)
    if cam.image_size_px is None:
        raise ValueError(f"camera {cam.name!r}: image_size_px is needed to render")
    lights = np.asarray(lights_m, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(lights)):
        raise ValueError("lights_m must be finite positions (N, 3) [m]")
    nz = nuisances
    check_nuisances(nz, len(lights))
    if aircraft is not None and aircraft_position_m is None:
        raise ValueError("aircraft_position_m is required with an aircraft")
    rng = np.random.default_rng(seed)
    w, h = cam.image_size_px
    img = draw_background(cam, nz, rng.uniform(0, 2 * np.pi, 3))
    draw_runway(img, cam, runway, nz)
    light_px = cam.project(lights)
    state = []
    for i, (p, uv) in enumerate(zip(lights, light_px, strict=True)):
        inside = bool(np.all(np.isfinite(uv)) and cam.in_image(uv))
        if i in nz.missing_lights:
            state.append("missing" if inside else "outside")
            continue
        if not np.all(np.isfinite(uv)):
            state.append("outside")
            continue
        dist = np.linalg.norm(p - cam.position_m)
        amp = nz.light_peak_dn * transmission(dist, nz.visibility_m) * np.clip(
            (150.0 / dist) ** 2, 0.25, 4.0)
        occl = i in nz.occluded_lights
        add_blob(img, uv[0], uv[1], nz.light_sigma_px, amp, LIGHT_COLOUR,
              halfplane=rng.uniform(0, 2 * np.pi) if occl else None)
        state.append(("occluded" if occl else "visible") if inside else "outside")
    spur = np.column_stack([rng.uniform(0, w - 1, nz.spurious_spots),
                            rng.uniform(0, h - 1, nz.spurious_spots)])
    for u, v in spur:
        add_blob(img, u, v, nz.light_sigma_px * rng.uniform(0.8, 2.0),
              nz.light_peak_dn * rng.uniform(0.3, 1.2), LIGHT_COLOUR)
    silhouette = np.zeros((h, w), bool)
    nan2 = np.full(2, np.nan)
    ref_px, nose_px, tail_px = nan2, nan2.copy(), nan2.copy()
    if aircraft is not None:
        pos = np.asarray(aircraft_position_m, dtype=float)
        att = np.asarray(aircraft_attitude_rad, dtype=float)
        draw_aircraft(img, cam, aircraft, pos, att, nz, silhouette)
        ref_px, nose_px, tail_px = cam.project(
            body_to_runway(np.stack([np.zeros(3), aircraft.nose_m, aircraft.tail_m]), pos, att))
        for i, uv in enumerate(light_px):
            if state[i] in ("visible", "occluded") and silhouette[int(round(uv[1])),
                                                                   int(round(uv[0]))]:
                state[i] = "hidden"
    if nz.vignetting > 0:
        gu, gv = np.meshgrid(np.linspace(-1, 1, 64), np.linspace(-1, 1, 64))
        gain = (1.0 - nz.vignetting * (gu ** 2 + gv ** 2) / 2.0) * 255.0
        gain = cv2.resize(gain.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
        gain = cv2.merge([np.round(gain).astype(np.uint8)] * 3)
        img = cv2.multiply(img, gain, scale=1.0 / 255.0)
    if nz.exposure_gradient != 0:
        ramp = 1.0 + nz.exposure_gradient * np.linspace(1.0, 0.0, h, dtype=np.float32)
        img = np.clip(img * ramp[:, None, None], 0, 255).astype(np.uint8)
    if nz.exposure != 1.0:
        img = cv2.LUT(img, np.clip(np.arange(256) * nz.exposure, 0, 255).astype(np.uint8))
    if nz.blur_sigma_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), nz.blur_sigma_px)
    if nz.noise_std > 0:
        img = add_noise(img, nz.noise_std, rng)
    if nz.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, int(nz.jpeg_quality)])
        img = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return RenderResult(image=img, light_px=light_px, light_state=tuple(state),
                        spurious_px=spur, reference_px=ref_px, nose_px=nose_px,
                        tail_px=tail_px, silhouette=silhouette, camera=cam)


def render_all(job: Callable, tasks: Sequence, workers: int = 1,
               progress: Callable[[int, int], None] | None = None) -> list:
    """``[job(t) for t in tasks]``, in `workers` processes when more than one (the photos of
    a campaign or a set are independent), calling ``progress(done, total)`` after each."""
    tasks = list(tasks)
    out: list = []

    def tick(r) -> None:
        out.append(r)
        if progress is not None:
            progress(len(out), len(tasks))

    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            for r in pool.map(job, tasks):
                tick(r)
    else:
        for task in tasks:
            tick(job(task))
    return out
