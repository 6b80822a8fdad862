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

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.special import ndtr, ndtri

from flyby.aircraft_mesh import AircraftMesh, body_to_runway, body_to_runway_matrix
from flyby.camera import CameraModel, as_camera

__all__ = ["RunwayLayout", "Nuisances", "RenderResult", "default_lights", "render_photo"]

_SKY_ZENITH = np.array([62.0, 112.0, 192.0])
_SKY_HORIZON = np.array([186.0, 201.0, 216.0])
_GRASS = np.array([92.0, 118.0, 66.0])
_ASPHALT = np.array([84.0, 85.0, 88.0])
_PAINT = np.array([228.0, 228.0, 222.0])
_LIGHT = np.array([1.0, 0.94, 0.78])
_ALBEDO = {0: (0.93, 0.93, 0.94), 1: (0.78, 0.79, 0.81), 2: (0.90, 0.90, 0.92),
           3: (0.86, 0.86, 0.88), 4: (0.62, 0.62, 0.64), 5: (0.70, 0.70, 0.72)}
_SUN = np.array([-0.35, -0.55, 0.76]) / np.linalg.norm([-0.35, -0.55, 0.76])


@dataclass(frozen=True)
class RunwayLayout:
    """Runway geometry in the runway frame [m]: surface, centreline dashes, thresholds."""

    half_length_m: float = 1200.0
    half_width_m: float = 21.0
    dash_length_m: float = 30.0
    dash_gap_m: float = 20.0
    dash_width_m: float = 0.9
    side_stripes: bool = False


@dataclass(frozen=True)
class Nuisances:
    """What makes a photograph hard. Defaults: a clean photo with 1.5 DN of noise.

    Attributes
    ----------
    noise_std : float   Gaussian noise per channel [DN].
    blur_sigma_px : float   Gaussian blur of the whole image [px].
    visibility_m : float   meteorological visibility (haze) [m].
    vignetting : float   relative brightness lost in the image corners [-].
    exposure : float   brightness gain [-].
    jpeg_quality : int or None   JPEG round trip at this quality.
    missing_lights : tuple of int   lights not shown at all.
    occluded_lights : tuple of int   lights half hidden (centroid biased).
    spurious_spots : int   random bright blobs anywhere in the image.
    light_sigma_px : float   PSF standard deviation of the lights [px].
    light_peak_dn : float   peak of a light at 150 m before saturation [DN].
    aircraft_motion_px : float   motion blur of the aircraft along its path [px].
    """

    noise_std: float = 1.5
    blur_sigma_px: float = 0.0
    visibility_m: float = 20000.0
    vignetting: float = 0.0
    exposure: float = 1.0
    jpeg_quality: int | None = None
    missing_lights: tuple[int, ...] = ()
    occluded_lights: tuple[int, ...] = ()
    spurious_spots: int = 0
    light_sigma_px: float = 1.6
    light_peak_dn: float = 600.0
    aircraft_motion_px: float = 0.0


@dataclass(frozen=True)
class RenderResult:
    """A rendered photograph and its truth.

    Attributes
    ----------
    image : ndarray (H, W, 3) uint8, RGB
    light_px : ndarray (N, 2) [px]   projection of every surveyed light (NaN behind camera).
    light_state : tuple of str   per light: ``visible``, ``outside`` (the frame), ``missing``,
        ``occluded`` (half hidden) or ``hidden`` (behind the aircraft).
    spurious_px : ndarray (K, 2) [px]   centres of the spurious spots.
    reference_px, nose_px, tail_px : ndarray (2,) [px] or NaN without aircraft.
    silhouette : ndarray (H, W) bool   aircraft pixels (coverage >= 1/2).
    camera : CameraModel
    """

    image: np.ndarray
    light_px: np.ndarray
    light_state: tuple[str, ...]
    spurious_px: np.ndarray
    reference_px: np.ndarray
    nose_px: np.ndarray
    tail_px: np.ndarray
    silhouette: np.ndarray
    camera: CameraModel = field(repr=False)


def default_lights(half_span_m: float = 300.0, spacing_m: float = 60.0,
                   edge_y_m: float = 22.5):
    """Surveyed lights of the default scene: names and positions (N, 3) [m].

    Edge lights every `spacing_m` along x in [-half_span_m, half_span_m] on both sides at
    ``y = +-edge_y_m``, 0.3 m high; marker lights abeam the tower (near edge at x = +-20,
    +-40 m, far edge at x = +-30 m, centreline at x = +-45 m, flush); two lights on 2 m
    poles beyond the far edge at x = +-50 m, y = 35 m.
    """
    names, pos = [], []
    xs = np.arange(-half_span_m, half_span_m + 1e-9, spacing_m)
    for side, tag in ((-1.0, "S"), (1.0, "N")):
        for x in xs:
            names.append(f"E{tag}{x:+05.0f}")
            pos.append((x, side * edge_y_m, 0.3))
    markers = [(-40, -edge_y_m, 0.3), (-20, -edge_y_m, 0.3), (20, -edge_y_m, 0.3),
               (40, -edge_y_m, 0.3), (-30, edge_y_m, 0.3), (30, edge_y_m, 0.3),
               (-45, 0.0, 0.05), (45, 0.0, 0.05), (-50, 35.0, 2.0), (50, 35.0, 2.0)]
    for k, p in enumerate(markers):
        names.append(f"M{k + 1:02d}")
        pos.append(p)
    return names, np.array(pos, dtype=float)


# --- geometry helpers -------------------------------------------------------------------

def _frustum_planes(cam: CameraModel):
    """Clip planes (n, d), ``n . p_c + d >= 0``, of the image plus a 5 % margin."""
    w, h = cam.image_size_px
    t = np.linspace(0.0, 1.0, 41)
    border = np.concatenate([np.stack([t * w - 0.5, np.full_like(t, -0.5)], 1),
                             np.stack([t * w - 0.5, np.full_like(t, h - 0.5)], 1),
                             np.stack([np.full_like(t, -0.5), t * h - 0.5], 1),
                             np.stack([np.full_like(t, w - 0.5), t * h - 0.5], 1)])
    xy = cam.pixel_to_normalized(border)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    lo, hi = xy.min(0), xy.max(0)
    lo, hi = lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)
    return [((0.0, 0.0, 1.0), -0.5), ((1.0, 0.0, -lo[0]), 0.0), ((-1.0, 0.0, hi[0]), 0.0),
            ((0.0, 1.0, -lo[1]), 0.0), ((0.0, -1.0, hi[1]), 0.0)]


def _clip(poly: np.ndarray, planes) -> np.ndarray:
    """Sutherland-Hodgman clipping of a camera-frame polygon (K, 3)."""
    for n, d in planes:
        if len(poly) == 0:
            break
        s = poly @ np.asarray(n) + d
        out = []
        for i in range(len(poly)):
            j = (i + 1) % len(poly)
            if s[i] >= 0:
                out.append(poly[i])
            if (s[i] >= 0) != (s[j] >= 0):
                out.append(poly[i] + (poly[j] - poly[i]) * (s[i] / (s[i] - s[j])))
        poly = np.array(out).reshape(-1, 3)
    return poly


def _polygon_px(cam: CameraModel, planes, poly_world: np.ndarray) -> np.ndarray | None:
    """Fixed-point (shift 4) image polygon of a runway-frame polygon, or None if unseen."""
    pc = _clip(cam.to_camera(poly_world), planes)
    if len(pc) < 3:
        return None
    if np.any(cam.distortion):                  # densify: distortion bends straight edges
        pts = []
        for i in range(len(pc)):
            a, b = pc[i], pc[(i + 1) % len(pc)]
            ang = np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))
            k = max(1, int(np.ceil(ang / 0.01)))
            pts.append(a + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (b - a))
        pc = np.concatenate(pts)
    uv = cam.normalized_to_pixel(pc[:, :2] / pc[:, 2:3])
    return np.round(uv * 16.0).astype(np.int32)


def _transmission(dist_m, visibility_m: float):
    """Fraction of light that survives the haze over `dist_m` (Koschmieder, 2 % contrast)."""
    return np.exp(-3.912 * np.asarray(dist_m, float) / visibility_m)


def _haze(colour, dist_m, visibility_m):
    t = _transmission(dist_m, visibility_m)[..., None]
    return colour * t + _SKY_HORIZON * (1.0 - t)


# --- layers -------------------------------------------------------------------------------

def _background(cam: CameraModel, nz: Nuisances, phases: np.ndarray) -> np.ndarray:
    w, h = cam.image_size_px
    f, g = 8, 4                                  # colour every 8 px, rays every 32 px
    gw, gh = -(-w // f), -(-h // f)
    rw, rh = -(-gw // g), -(-gh // g)
    uu, vv = np.meshgrid(f * g * np.arange(rw) + (f * g - 1) / 2.0,
                         f * g * np.arange(rh) + (f * g - 1) / 2.0)
    d = cam.unproject(np.stack([uu, vv], -1))
    d = np.where(np.isfinite(d), d, [0.0, 0.0, 0.0]).astype(np.float32)
    d = cv2.resize(d, (rw * g, rh * g), interpolation=cv2.INTER_LINEAR)[:gh, :gw]
    d = d.astype(float) / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
    dz = d[..., 2]
    sky_t = np.exp(-np.arcsin(np.clip(dz, 0.0, 1.0)) / 0.22)[..., None]
    out = _SKY_HORIZON * sky_t + _SKY_ZENITH * (1.0 - sky_t)
    ground = dz < -1e-5
    rng_m = np.where(ground, cam.position_m[2] / np.maximum(-dz, 1e-5), 1e9)
    gx = cam.position_m[0] + rng_m * d[..., 0]
    gy = cam.position_m[1] + rng_m * d[..., 1]
    tex = (1.0 + 0.07 * np.sin(gx / 23.0 + phases[0]) * np.sin(gy / 17.0 + phases[1])
           + 0.05 * np.sin((gx + 0.6 * gy) / 71.0 + phases[2]))
    g = _haze(_GRASS * tex[..., None], rng_m, nz.visibility_m)
    out = np.where(ground[..., None], g, out)
    small = np.clip(out, 0, 255).astype(np.uint8)
    big = cv2.resize(small, (gw * f, gh * f), interpolation=cv2.INTER_LINEAR)
    return np.ascontiguousarray(big[:h, :w])


def _runway(img, cam: CameraModel, rw: RunwayLayout, nz: Nuisances) -> None:
    planes = _frustum_planes(cam)
    hw, hl = rw.half_width_m, rw.half_length_m

    def rect(x0, x1, y0, y1):
        return np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])

    def draw(poly, colour):
        px = _polygon_px(cam, planes, poly)
        if px is not None:
            centre = poly.mean(0)
            c = _haze(colour, np.linalg.norm(centre - cam.position_m), nz.visibility_m)
            cv2.fillPoly(img, [px], tuple(float(v) for v in c), cv2.LINE_AA, 4)

    step = 100.0
    for x0 in np.arange(-hl, hl, step):
        draw(rect(x0, min(x0 + step, hl), -hw, hw), _ASPHALT)
    paint = []
    period = rw.dash_length_m + rw.dash_gap_m
    for x0 in np.arange(-hl + 60.0, hl - 60.0 - rw.dash_length_m, period):
        paint.append(rect(x0, x0 + rw.dash_length_m, -rw.dash_width_m / 2, rw.dash_width_m / 2))
    for end in (-1.0, 1.0):
        xa = end * (hl - 6.0)
        xb = end * (hl - 36.0)
        for k in range(6):
            for side in (-1.0, 1.0):
                y0 = side * (3.0 + 3.0 * k)
                paint.append(rect(min(xa, xb), max(xa, xb), min(y0, y0 + side * 1.8),
                                  max(y0, y0 + side * 1.8)))
        xa, xb = end * (hl - 400.0), end * (hl - 445.0)
        for side in (-1.0, 1.0):
            paint.append(rect(min(xa, xb), max(xa, xb), side * 7.5, side * 13.5))
    if rw.side_stripes:
        for side in (-1.0, 1.0):
            for x0 in np.arange(-hl, hl, step):
                paint.append(rect(x0, x0 + step, side * (hw - 0.9), side * hw))
    for p in paint:
        draw(p, _PAINT)


def _blob(img, u0, v0, sigma, amplitude, colour, halfplane=None) -> None:
    """Add a pixel-integrated Gaussian blob (peak ~ `amplitude` [DN]) at (u0, v0)."""
    h, w = img.shape[:2]
    r = int(np.ceil(4.0 * sigma + 2.0))
    iu, iv = int(round(u0)), int(round(v0))
    u_lo, u_hi, v_lo, v_hi = max(iu - r, 0), min(iu + r + 1, w), max(iv - r, 0), min(iv + r + 1, h)
    if u_lo >= u_hi or v_lo >= v_hi:
        return
    us, vs = np.arange(u_lo, u_hi), np.arange(v_lo, v_hi)
    gu = ndtr((us + 0.5 - u0) / sigma) - ndtr((us - 0.5 - u0) / sigma)
    gv = ndtr((vs + 0.5 - v0) / sigma) - ndtr((vs - 0.5 - v0) / sigma)
    psf = np.outer(gv, gu) * (2.0 * np.pi * sigma ** 2 * amplitude)
    if halfplane is not None:
        c, s = np.cos(halfplane), np.sin(halfplane)
        du, dv = np.meshgrid(us - u0, vs - v0)
        psf *= (du * c + dv * s) < 0.3 * sigma
    win = img[v_lo:v_hi, u_lo:u_hi].astype(np.float32)
    win += psf[..., None].astype(np.float32) * colour.astype(np.float32)
    img[v_lo:v_hi, u_lo:u_hi] = np.clip(win, 0, 255).astype(np.uint8)


def _aircraft(img, cam: CameraModel, mesh: AircraftMesh, position, attitude, nz: Nuisances,
              silhouette) -> None:
    h, w = img.shape[:2]
    verts = body_to_runway(mesh.vertices_m, position, attitude)
    pc = cam.to_camera(verts)
    faces = mesh.faces
    ok = np.all(pc[faces][..., 2] > 0.5, axis=1)
    faces, part = faces[ok], mesh.part[ok]
    if len(faces) == 0:
        return
    z = np.where(pc[:, 2] > 0.5, pc[:, 2], np.nan)
    uv = cam.normalized_to_pixel(pc[:, :2] / z[:, None])
    used = np.unique(faces)
    pad = 4 + int(np.ceil(3 * nz.aircraft_motion_px))
    u0 = max(int(np.floor(np.nanmin(uv[used, 0]))) - pad, 0)
    v0 = max(int(np.floor(np.nanmin(uv[used, 1]))) - pad, 0)
    u1 = min(int(np.ceil(np.nanmax(uv[used, 0]))) + pad, w)
    v1 = min(int(np.ceil(np.nanmax(uv[used, 1]))) + pad, h)
    if u1 <= u0 or v1 <= v0:
        return
    ss = 4 if (u1 - u0) * (v1 - v0) < 3_000_000 else 2
    buf = np.zeros(((v1 - v0) * ss, (u1 - u0) * ss, 4), np.uint8)
    tri = verts[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    towards = cam.position_m - tri.mean(1)
    normal *= np.sign(np.sum(normal * towards, axis=1))[:, None]
    shade = 0.35 + 0.55 * np.clip(normal @ _SUN, 0, None) + 0.12 * (normal[:, 2] + 1.0)
    albedo = np.array([_ALBEDO[int(p)] for p in part])
    rgb = _haze(np.clip(albedo * shade[:, None] * 255.0, 0, 255),
                np.linalg.norm(position - cam.position_m), nz.visibility_m)
    order = np.argsort(-np.mean(pc[faces][..., 2], axis=1))
    pts = np.round(((uv[faces] - [u0, v0] + 0.5) * ss - 0.5) * 16.0).astype(np.int32)
    for k in order:
        c = rgb[k]
        cv2.fillConvexPoly(buf, pts[k], (float(c[0]), float(c[1]), float(c[2]), 255.0),
                           cv2.LINE_8, 4)
    small = cv2.resize(buf, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA).astype(np.float32)
    silhouette[v0:v1, u0:u1] = small[..., 3] >= 127.5
    if nz.aircraft_motion_px > 0:
        fwd = body_to_runway_matrix(attitude)[:, 0]
        a, b = cam.project(np.stack([position, position + fwd]))
        small = _motion_blur(small, (b - a) / np.linalg.norm(b - a), nz.aircraft_motion_px)
    alpha = small[..., 3:4] / 255.0
    bg = img[v0:v1, u0:u1].astype(np.float32)
    img[v0:v1, u0:u1] = np.clip(bg * (1.0 - alpha) + small[..., :3], 0, 255).astype(np.uint8)


def _motion_blur(rgba, direction, length_px):
    n = int(np.ceil(length_px)) * 2 + 1
    k = np.zeros((n, n), np.float32)
    c = n // 2
    for t in np.linspace(-length_px / 2, length_px / 2, 8 * n):
        k[int(round(c + t * direction[1])), int(round(c + t * direction[0]))] += 1.0
    return cv2.filter2D(rgba, -1, k / k.sum(), borderType=cv2.BORDER_CONSTANT)


def _noise(img, std: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise by a 256-quantile table: two saturating uint8 passes, fast."""
    q = ndtri((np.arange(256) + 0.5) / 256.0) * std
    q = np.round(q / q.std() * std)
    pos = np.clip(q, 0, 255).astype(np.uint8)
    neg = np.clip(-q, 0, 255).astype(np.uint8)
    r = rng.integers(0, 256, img.shape, dtype=np.uint8)
    return cv2.subtract(cv2.add(img, cv2.LUT(r, pos)), cv2.LUT(r, neg))


def _check_nuisances(nz: Nuisances, n_lights: int) -> None:
    for name in ("noise_std", "blur_sigma_px", "vignetting", "aircraft_motion_px",
                 "spurious_spots"):
        if not getattr(nz, name) >= 0:
            raise ValueError(f"nuisances.{name} must be >= 0, got {getattr(nz, name)!r}")
    for name in ("visibility_m", "exposure", "light_sigma_px", "light_peak_dn"):
        if not getattr(nz, name) > 0:
            raise ValueError(f"nuisances.{name} must be > 0, got {getattr(nz, name)!r}")
    if nz.vignetting >= 1:
        raise ValueError(f"nuisances.vignetting must be < 1, got {nz.vignetting!r}")
    if nz.jpeg_quality is not None and not 1 <= nz.jpeg_quality <= 100:
        raise ValueError(f"nuisances.jpeg_quality must be 1..100, got {nz.jpeg_quality!r}")
    for name in ("missing_lights", "occluded_lights"):
        bad = [i for i in getattr(nz, name) if not 0 <= i < n_lights]
        if bad:
            raise ValueError(f"nuisances.{name}: no light index {bad[0]} "
                             f"(there are {n_lights})")


def render_photo(camera, lights_m, *, aircraft: AircraftMesh | None = None,
                 aircraft_position_m=None, aircraft_attitude_rad=(0.0, 0.0, 0.0),
                 runway: RunwayLayout = RunwayLayout(), nuisances: Nuisances = Nuisances(),
                 seed: int = 0) -> RenderResult:
    """Render a tower photograph and its truth.

    Parameters
    ----------
    camera : CameraModel or site camera
        Needs ``image_size_px`` and an orientation (the true one).
    lights_m : array_like (N, 3)
        Surveyed light positions, runway frame [m].
    aircraft : AircraftMesh, optional
        From :func:`flyby.aircraft_mesh.twin_jet_mesh`.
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
    _check_nuisances(nz, len(lights))
    if aircraft is not None and aircraft_position_m is None:
        raise ValueError("aircraft_position_m is required with an aircraft")
    rng = np.random.default_rng(seed)
    w, h = cam.image_size_px
    img = _background(cam, nz, rng.uniform(0, 2 * np.pi, 3))
    _runway(img, cam, runway, nz)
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
        amp = nz.light_peak_dn * _transmission(dist, nz.visibility_m) * np.clip(
            (150.0 / dist) ** 2, 0.25, 4.0)
        occl = i in nz.occluded_lights
        _blob(img, uv[0], uv[1], nz.light_sigma_px, amp, _LIGHT,
              halfplane=rng.uniform(0, 2 * np.pi) if occl else None)
        state.append(("occluded" if occl else "visible") if inside else "outside")
    spur = np.column_stack([rng.uniform(0, w - 1, nz.spurious_spots),
                            rng.uniform(0, h - 1, nz.spurious_spots)])
    for u, v in spur:
        _blob(img, u, v, nz.light_sigma_px * rng.uniform(0.8, 2.0),
              nz.light_peak_dn * rng.uniform(0.3, 1.2), _LIGHT)
    silhouette = np.zeros((h, w), bool)
    nan2 = np.full(2, np.nan)
    ref_px, nose_px, tail_px = nan2, nan2.copy(), nan2.copy()
    if aircraft is not None:
        pos = np.asarray(aircraft_position_m, dtype=float)
        att = np.asarray(aircraft_attitude_rad, dtype=float)
        _aircraft(img, cam, aircraft, pos, att, nz, silhouette)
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
    if nz.exposure != 1.0:
        img = cv2.LUT(img, np.clip(np.arange(256) * nz.exposure, 0, 255).astype(np.uint8))
    if nz.blur_sigma_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), nz.blur_sigma_px)
    if nz.noise_std > 0:
        img = _noise(img, nz.noise_std, rng)
    if nz.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, int(nz.jpeg_quality)])
        img = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return RenderResult(image=img, light_px=light_px, light_state=tuple(state),
                        spurious_px=spur, reference_px=ref_px, nose_px=nose_px,
                        tail_px=tail_px, silhouette=silhouette, camera=cam)
