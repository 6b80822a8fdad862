"""Rasterization of a tower photograph's layers onto a uint8 RGB image.

Sky and hazy textured ground (computed on a coarse grid of rays, then resized: both are
smooth), polygons clipped to the view frustum with their edges densified so that lens
distortion bends them (anti-aliased fixed-point fills), pixel-integrated Gaussian blobs
(lights), the aircraft mesh by the painter's algorithm in a 4x supersampled crop with flat
Lambert shading (area-averaged: anti-aliased edges, and the coverage mask), motion blur,
and fast Gaussian noise. Pixel coordinates are ``(u, v)`` = (column, row).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.special import ndtr, ndtri

from flyby.physics.aircraft_mesh import AircraftMesh, body_to_runway, body_to_runway_matrix
from flyby.physics.camera import CameraModel
from flyby.simulation.scene import (
    ALBEDO,
    GRASS,
    SKY_HORIZON,
    SKY_ZENITH,
    SUN,
    TREES,
    Nuisances,
    RunwayLayout,
    cloud_field,
    haze,
    runway_polygons,
    treeline_top,
)

__all__ = ["frustum_planes", "clip_polygon", "polygon_px", "draw_background", "draw_runway",
           "add_blob", "draw_aircraft", "motion_blur", "add_noise"]


def frustum_planes(cam: CameraModel):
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


def clip_polygon(poly: np.ndarray, planes) -> np.ndarray:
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


def polygon_px(cam: CameraModel, planes, poly_world: np.ndarray) -> np.ndarray | None:
    """Fixed-point (shift 4) image polygon of a runway-frame polygon, or None if unseen."""
    pc = clip_polygon(cam.to_camera(poly_world), planes)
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


def draw_background(cam: CameraModel, nz: Nuisances, phases: np.ndarray) -> np.ndarray:
    """Sky (zenith to horizon) and hazed, textured ground of the whole image (H, W, 3);
    `phases` [rad] shift the ground texture."""
    w, h = cam.image_size_px
    clutter = nz.clouds > 0 or nz.treeline_height_m > 0 or nz.glare > 0 \
        or nz.sky_gradient != 0
    f, g = (8, 4) if not clutter else (4 if w > 2000 else 2, 8)   # colour every f px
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
    out = SKY_HORIZON * sky_t + SKY_ZENITH * (1.0 - sky_t)
    ground = dz < -1e-5
    rng_m = np.where(ground, cam.position_m[2] / np.maximum(-dz, 1e-5), 1e9)
    gx = cam.position_m[0] + rng_m * d[..., 0]
    gy = cam.position_m[1] + rng_m * d[..., 1]
    tex = (1.0 + 0.07 * np.sin(gx / 23.0 + phases[0]) * np.sin(gy / 17.0 + phases[1])
           + 0.05 * np.sin((gx + 0.6 * gy) / 71.0 + phases[2]))
    g = haze(GRASS * tex[..., None], rng_m, nz.visibility_m)
    out = np.where(ground[..., None], g, out)
    if clutter:
        out = _clutter(out, d, dz, ground, cam, nz)
    small = np.clip(out, 0, 255).astype(np.uint8)
    big = cv2.resize(small, (gw * f, gh * f), interpolation=cv2.INTER_LINEAR)
    return np.ascontiguousarray(big[:h, :w])


def _clutter(out, d, dz, ground, cam: CameraModel, nz: Nuisances):
    """Sky gradient, glare, clouds and the treeline on the coarse background `out`."""
    sky = ~ground
    if nz.sky_gradient != 0:
        az = np.arctan2(d[..., 1], d[..., 0])
        gain = 1.0 + nz.sky_gradient * np.tanh((az - np.pi / 2) / 0.6)
        out = np.where(sky[..., None], out * gain[..., None], out)
    if nz.glare > 0:
        gd = np.asarray(SUN if nz.glare_dir is None else nz.glare_dir, float)
        gd = gd / np.linalg.norm(gd)
        ang = np.arccos(np.clip(d @ gd, -1.0, 1.0))
        glow = nz.glare * (np.exp(-ang / 0.12) + 0.35 * np.exp(-ang / 0.5))
        out = out + (255.0 - out) * np.clip(glow, 0.0, 1.0)[..., None]
    if nz.clouds > 0:
        alpha, colour = cloud_field(d, nz)
        alpha = np.where(sky, alpha, 0.0)[..., None]
        out = out * (1.0 - alpha) + haze(colour, 4000.0, nz.visibility_m) * alpha
    if nz.treeline_height_m > 0:
        c = cam.position_m
        dy = np.where(d[..., 1] > 1e-6, d[..., 1], np.nan)
        t = (nz.treeline_y_m - c[1]) / dy
        x, z = c[0] + t * d[..., 0], c[2] + t * d[..., 2]
        trees = np.isfinite(t) & (t > 0) & (z >= 0.0) & (z <= treeline_top(x, nz))
        tex = 1.0 + 0.18 * np.sin(x / 2.3) * np.sin(z / 1.7 + x / 5.0) + 0.08 * np.sin(x / 0.7)
        colour = haze(TREES * tex[..., None], np.where(trees, t, 1e3), nz.visibility_m)
        out = np.where(trees[..., None], colour, out)
    return out


def draw_runway(img, cam: CameraModel, rw: RunwayLayout, nz: Nuisances) -> None:
    """Fill the runway polygons into `img` (anti-aliased, hazed by distance)."""
    planes = frustum_planes(cam)
    for poly, colour in runway_polygons(rw):
        px = polygon_px(cam, planes, poly)
        if px is not None:
            c = haze(colour, np.linalg.norm(poly.mean(0) - cam.position_m), nz.visibility_m)
            cv2.fillPoly(img, [px], tuple(float(v) for v in c), cv2.LINE_AA, 4)


def add_blob(img, u0, v0, sigma, amplitude, colour, halfplane=None) -> None:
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


def draw_aircraft(img, cam: CameraModel, mesh: AircraftMesh, position, attitude, nz: Nuisances,
                  silhouette) -> None:
    """Composite the aircraft (reference point at `position` [m], `attitude` [rad]) into
    `img` and mark its pixels (coverage >= 1/2) in the boolean `silhouette`."""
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
    shade = 0.35 + 0.55 * np.clip(normal @ SUN, 0, None) + 0.12 * (normal[:, 2] + 1.0)
    albedo = np.array([ALBEDO[int(p)] for p in part])
    rgb = haze(np.clip(albedo * shade[:, None] * 255.0, 0, 255),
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
        small = motion_blur(small, (b - a) / np.linalg.norm(b - a), nz.aircraft_motion_px)
    alpha = small[..., 3:4] / 255.0
    bg = img[v0:v1, u0:u1].astype(np.float32)
    img[v0:v1, u0:u1] = np.clip(bg * (1.0 - alpha) + small[..., :3], 0, 255).astype(np.uint8)


def motion_blur(rgba, direction, length_px):
    """Blur `rgba` along the unit image `direction` over `length_px` [px]."""
    n = int(np.ceil(length_px)) * 2 + 1
    k = np.zeros((n, n), np.float32)
    c = n // 2
    for t in np.linspace(-length_px / 2, length_px / 2, 8 * n):
        k[int(round(c + t * direction[1])), int(round(c + t * direction[0]))] += 1.0
    return cv2.filter2D(rgba, -1, k / k.sum(), borderType=cv2.BORDER_CONSTANT)


def add_noise(img, std: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise by a 256-quantile table: two saturating uint8 passes, fast."""
    q = ndtri((np.arange(256) + 0.5) / 256.0) * std
    q = np.round(q / q.std() * std)
    pos = np.clip(q, 0, 255).astype(np.uint8)
    neg = np.clip(-q, 0, 255).astype(np.uint8)
    r = rng.integers(0, 256, img.shape, dtype=np.uint8)
    return cv2.subtract(cv2.add(img, cv2.LUT(r, pos)), cv2.LUT(r, neg))

