"""The photographs of a simulated campaign's tower flybys, rendered at their true poses.

:func:`render_campaign_photos` renders every photograph of the flyby folder with
:func:`flyby.simulation.render.render_photo`: the true tower camera (``campaign.cameras_truth``:
projection centre, intrinsics, distortion, true orientation), the surveyed lights of the
site, and the aircraft (:func:`flyby.physics.aircraft_mesh.twin_jet_mesh` of the site's fuselage)
with its reference point at the true position and the true body-to-runway rotation of
:func:`flowangles.simulation.simulator.photo_truth`. The photos are written as JPEG, atomically.

``scale`` shrinks the images (the full size is the cameras' 5472 x 3648 px): focal lengths,
principal point and size scale together (:meth:`flyby.physics.camera.CameraModel.scaled`), and the
folder's ``site.toml`` is rewritten with the scaled intrinsics so that site and images
agree. Photo names that are not ``.jpg``/``.jpeg`` get the suffix ``.jpg`` and ``photos.csv``
is rewritten with the new names (same order, cameras and times).
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from flowangles.simulation.simulator import Campaign, photo_truth
from flyby.io.atomic import atomic_write_bytes, to_jsonable
from flyby.io.site import (
    SITE_FILE,
    Camera,
    PhotoRecord,
    Site,
    read_site,
    site_from_dict,
    write_photos,
    write_site,
)
from flyby.physics.aircraft_mesh import twin_jet_mesh
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, render_all, render_photo

__all__ = ["RenderedPhoto", "RenderedCampaign", "render_campaign_photos",
           "attitude_from_rotation", "site_from_document", "scale_site_camera",
           "DEFAULT_NUISANCES"]

#: Nuisances of the simulated photographs: sensor noise, two spurious bright spots, a
#: little motion blur of the aircraft (scaled with the image).
DEFAULT_NUISANCES = Nuisances(noise_std=2.0, spurious_spots=2, aircraft_motion_px=1.0)


@dataclass(frozen=True)
class RenderedPhoto:
    """Truth in the image of one rendered photograph [px] (u right, v down)."""

    file: str
    camera: str
    reference_px: np.ndarray
    nose_px: np.ndarray
    tail_px: np.ndarray
    light_px: np.ndarray
    light_state: tuple[str, ...]


@dataclass(frozen=True)
class RenderedCampaign:
    """What :func:`render_campaign_photos` wrote.

    Attributes
    ----------
    folder : Path   the flyby folder.
    site_toml, photos_csv : Path
    photos : tuple of RenderedPhoto   in the order of ``photos.csv``.
    renamed : dict of str to str   old photo name to new (``.png`` -> ``.jpg``).
    scale : float
    image_size_px : dict of str to (int, int)   per camera.
    """

    folder: Path
    site_toml: Path
    photos_csv: Path
    photos: tuple[RenderedPhoto, ...]
    renamed: dict[str, str]
    scale: float
    image_size_px: dict[str, tuple[int, int]]


def attitude_from_rotation(rotation) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of :func:`flyby.physics.aircraft_mesh.body_to_runway_matrix` for a
    body-to-runway rotation (3, 3)."""
    r = np.asarray(rotation, float)
    if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
        raise ValueError(f"rotation must be an orthonormal 3x3 matrix, got {rotation!r}")
    r_nb = np.diag([1.0, -1.0, -1.0]) @ r                  # body -> runway-aligned NED
    return np.array([np.arctan2(r_nb[2, 1], r_nb[2, 2]),
                     -np.arcsin(np.clip(r_nb[2, 0], -1.0, 1.0)),
                     np.arctan2(r_nb[1, 0], r_nb[0, 0])])


def site_from_document(doc: dict[str, Any]) -> Site:
    """The :class:`flyby.io.site.Site` of a ``site.toml`` document (``campaign.site``),
    validated as a file would be."""
    return site_from_dict(to_jsonable(doc), "simulated site")


def _true_camera(c: dict[str, Any]) -> CameraModel:
    f = c["focal_px"]
    fx, fy = (f, f) if np.isscalar(f) else (f[0], f[-1])
    return CameraModel(c["position_m"], np.radians(np.asarray(c["orientation_deg"], float)),
                       fx, fy, c["principal_px"][0], c["principal_px"][1],
                       c.get("distortion", np.zeros(5)), tuple(c["image_size_px"]), c["name"])


def scale_site_camera(cam: Camera, full: CameraModel, scaled: CameraModel) -> Camera:
    """`cam` of ``site.toml`` for images of `scaled`'s size: unchanged if it already has that
    size, scaled like `full` -> `scaled` if it has the full size (else ValueError)."""
    if cam.image_size_px == scaled.image_size_px:
        return cam
    if cam.image_size_px not in (None, full.image_size_px):
        raise ValueError(f"site camera {cam.name!r}: image_size_px {cam.image_size_px} is "
                         f"neither the full size {full.image_size_px} nor the rendered "
                         f"size {scaled.image_size_px} (photos rendered before at another "
                         f"scale? write the flyby folder again with the simulator)")
    k = scaled.fx / full.fx
    return replace(cam, fx=cam.fx * k, fy=cam.fy * k, cx=(cam.cx + 0.5) * k - 0.5,
                   cy=(cam.cy + 0.5) * k - 0.5, image_size_px=scaled.image_size_px)


def _render_one(task) -> RenderedPhoto:
    file, path, cam, lights, mesh, pos, att, nz, seed, quality = task
    r = render_photo(cam, lights, aircraft=mesh, aircraft_position_m=pos,
                     aircraft_attitude_rad=att, nuisances=nz, seed=seed)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(r.image, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError(f"{file}: JPEG encoding failed")
    atomic_write_bytes(path, buf.tobytes())
    return RenderedPhoto(file, cam.name, r.reference_px, r.nose_px, r.tail_px, r.light_px,
                         r.light_state)


def render_campaign_photos(campaign: Campaign, flyby_dir: str | os.PathLike, scale: float = 0.5,
                           jpeg_quality: int = 92, workers: int = 2,
                           progress: Callable[[int, int], None] | None = None, *,
                           nuisances: Nuisances = DEFAULT_NUISANCES) -> RenderedCampaign:
    """Render and write every photograph of the campaign's flyby folder.

    Parameters
    ----------
    campaign : Campaign   from :func:`flowangles.simulation.simulator.build_campaign`.
    flyby_dir : path-like   the flyby folder (``site.toml`` there is used and rewritten with
        intrinsics scaled to the images; without one, the campaign's site is written).
    scale : float   image size relative to the cameras' full size, in (0, 1].
    jpeg_quality : int   1..100.
    workers : int   processes rendering in parallel.
    progress : callable(done, total), optional
    nuisances : Nuisances   of every photo; ``aircraft_motion_px`` is given at full size
        and scaled.

    Returns
    -------
    RenderedCampaign
    """
    if not 0 < scale <= 1:
        raise ValueError(f"scale must be in (0, 1], got {scale!r}")
    if isinstance(jpeg_quality, bool) or not isinstance(jpeg_quality, int) \
            or not 1 <= jpeg_quality <= 100:
        raise ValueError(f"jpeg_quality must be an integer 1..100, got {jpeg_quality!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    truths = photo_truth(campaign)
    if not truths:
        raise ValueError("campaign has no tower-flyby photographs to render")
    folder = Path(flyby_dir)
    full = {c["name"]: _true_camera(c) for c in campaign.cameras_truth}
    cams = {n: c.scaled(scale) for n, c in full.items()}
    site = read_site(folder) if (folder / SITE_FILE).is_file() else \
        site_from_document(campaign.site)
    missing = [c.name for c in site.cameras if c.name not in cams]
    if missing:
        raise ValueError(f"site camera {missing[0]!r} has no true camera in the campaign")
    site = replace(site, path=None, cameras=tuple(scale_site_camera(c, full[c.name],
                                                                    cams[c.name])
                                                  for c in site.cameras))
    site_toml = write_site(folder, site)
    renamed = {t.file: t.file if Path(t.file).suffix.lower() in (".jpg", ".jpeg")
               else str(Path(t.file).with_suffix(".jpg")) for t in truths}
    photos_csv = write_photos(folder, [PhotoRecord(renamed[t.file], t.camera, t.time)
                                       for t in truths])
    mesh = twin_jet_mesh(site.fuselage_length_m, site.fuselage_diameter_m,
                         site.reference_station_m)
    nz = replace(nuisances, aircraft_motion_px=nuisances.aircraft_motion_px * scale)
    lights = site.light_positions
    tasks = []
    for t in truths:
        if t.camera not in cams:
            raise ValueError(f"photo {t.file}: camera {t.camera!r} has no true camera")
        name = renamed[t.file]
        seed = zlib.crc32(f"{campaign.config.seed}:{name}".encode())
        tasks.append((name, folder / name, cams[t.camera], lights, mesh,
                      np.asarray(t.reference_position_m, float),
                      attitude_from_rotation(t.rotation), nz, seed, jpeg_quality))
    if progress is not None:
        progress(0, len(tasks))
    out: list[RenderedPhoto] = render_all(_render_one, tasks, workers, progress)
    return RenderedCampaign(folder, site_toml, photos_csv, tuple(out),
                            {k: v for k, v in renamed.items() if k != v}, float(scale),
                            {n: c.image_size_px for n, c in cams.items()})
