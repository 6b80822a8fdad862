"""Height of the aircraft reference point above the runway, with its uncertainty.

Three ways, as in the paper's Fig. 3 and beyond:

* one camera and an assumed flight-path plane ``y = y_plane`` (the centreline, ``y = 0``):
  the ray through the reference point's image meets the plane (:func:`height_from_plane`);
* one camera and the plane estimated from the apparent fuselage length: with the nose and tail
  at the same ``y`` (the aircraft flies parallel to the centreline), the rays through the two
  tips are a known length apart only at one ``y`` (closed form, :func:`fuselage_from_endpoints`);
  the reference point is then interpolated in 3D, which is perspective-correct;
* two cameras: the closest point of the two rays (:func:`triangulate`), which needs no
  assumption on the lateral offset; or, for photographs not taken at the same instant, the
  intersection of the rays' traces in the cross-runway (y, z) plane, which does not care
  how far the aircraft moved along the runway between the exposures.

Uncertainties are propagated by linearization (central differences) from the pixel
covariances of the image points and the covariances of the camera orientations.
Runway frame: x along the centreline, y to the left, z up; z is the height above the runway.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flyby.physics.camera import CameraModel, as_camera

__all__ = ["HeightResult", "Fuselage", "ray_plane_point", "height_from_plane",
           "fuselage_from_endpoints", "height_from_length", "triangulate"]


@dataclass(frozen=True)
class HeightResult:
    """A measured position of the reference point.

    Attributes
    ----------
    position_m : ndarray (3,)   runway frame [m].
    covariance_m2 : ndarray (3, 3)   [m^2].
    height_m, height_std_m : float   ``z`` and its standard deviation [m].
    method : str   ``plane``, ``length`` or ``triangulation``.
    y_plane_m, y_plane_std_m : float   lateral position used or found [m].
    pitch_rad : float   fuselage axis elevation, nose up positive (``length``; else NaN).
    miss_distance_m : float   closest distance of the two rays (``triangulation``; else 0).
    """

    position_m: np.ndarray
    covariance_m2: np.ndarray
    height_m: float
    height_std_m: float
    method: str
    y_plane_m: float
    y_plane_std_m: float
    pitch_rad: float = float("nan")
    miss_distance_m: float = 0.0


def _pixel(uv, name):
    uv = np.asarray(uv, float)
    if uv.shape != (2,) or not np.all(np.isfinite(uv)):
        raise ValueError(f"{name} must be a finite pixel (u, v), got {uv!r}")
    return uv


def _cov(c, n, name):
    if c is None:
        return np.zeros((n, n))
    c = np.asarray(c, float)
    if c.shape == () and n == 2:
        c = np.eye(2) * float(c) ** 2             # a scalar is a pixel std [px]
    if c.shape != (n, n) or not np.all(np.isfinite(c)) or np.any(np.linalg.eigvalsh(
            0.5 * (c + c.T)) < -1e-12 * max(1.0, np.abs(c).max())):
        raise ValueError(f"{name} must be a symmetric positive semi-definite "
                         f"{n}x{n} covariance, got {c!r}")
    return c


def _propagate(fun: Callable[[np.ndarray], np.ndarray], x0, cov_x, steps) -> np.ndarray:
    """Covariance of fun(x) for x ~ (x0, cov_x), by central differences."""
    x0 = np.asarray(x0, float)
    active = np.nonzero(np.any(cov_x != 0, axis=0))[0]      # inputs without variance skipped
    n_out = len(np.atleast_1d(fun(x0))) if len(active) == 0 else None
    if n_out is not None:
        return np.zeros((n_out, n_out))
    cols = []
    for k in active:
        dx = np.zeros_like(x0)
        dx[k] = steps[k]
        cols.append((fun(x0 + dx) - fun(x0 - dx)) / (2.0 * steps[k]))
    j = np.stack(cols, axis=-1)
    return j @ cov_x[np.ix_(active, active)] @ j.T


def _block(*blocks):
    n = sum(len(b) for b in blocks)
    out = np.zeros((n, n))
    k = 0
    for b in blocks:
        out[k:k + len(b), k:k + len(b)] = b
        k += len(b)
    return out


def ray_plane_point(camera, uv, y_plane_m: float = 0.0) -> np.ndarray:
    """Point [m] where the ray through pixel `uv` meets the vertical plane ``y = y_plane_m``."""
    cam = as_camera(camera)
    d = cam.unproject(_pixel(uv, "uv"))
    if abs(d[1]) < 1e-9:
        raise ValueError("uv: the ray is parallel to the flight-path plane")
    t = (y_plane_m - cam.position_m[1]) / d[1]
    if t <= 0:
        raise ValueError(f"uv: the ray meets the plane y = {y_plane_m:g} m behind the camera")
    return cam.position_m + t * d


def height_from_plane(camera, uv, *, y_plane_m: float = 0.0, y_plane_std_m: float = 0.0,
                      pixel_cov=None, orientation_cov=None) -> HeightResult:
    """Reference point from one camera and the flight-path plane ``y = y_plane_m``.

    Parameters
    ----------
    camera : CameraModel or site camera
        With the refined orientation.
    uv : array_like (2,)
        Image of the reference point [px].
    y_plane_m, y_plane_std_m : float
        Lateral position of the flight path and its uncertainty [m].
    pixel_cov : array_like (2, 2) [px^2] or float [px], optional
    orientation_cov : array_like (3, 3) [rad^2], optional
        Of the camera's ``[yaw, pitch, roll]``.
    """
    cam = as_camera(camera)
    uv = _pixel(uv, "uv")
    if not y_plane_std_m >= 0:
        raise ValueError(f"y_plane_std_m must be >= 0, got {y_plane_std_m!r}")
    point = ray_plane_point(cam, uv, y_plane_m)
    x0 = np.concatenate([uv, cam.orientation_rad, [y_plane_m]])
    cov_x = _block(_cov(pixel_cov, 2, "pixel_cov"), _cov(orientation_cov, 3, "orientation_cov"),
                   np.array([[y_plane_std_m ** 2]]))

    def fun(x):
        return ray_plane_point(cam.with_orientation(x[2:5]), x[:2], x[5])

    cov = _propagate(fun, x0, cov_x, [1e-3] * 2 + [1e-7] * 3 + [1e-4])
    return HeightResult(position_m=point, covariance_m2=cov, height_m=float(point[2]),
                        height_std_m=float(np.sqrt(cov[2, 2])), method="plane",
                        y_plane_m=float(y_plane_m), y_plane_std_m=float(y_plane_std_m))


def fuselage_from_endpoints(camera, nose_px, tail_px, fuselage_length_m: float):
    """Nose and tail tips [m] from their images and the fuselage length.

    Assumes both tips have the same lateral position ``y`` (flight parallel to the
    centreline); then ``|nose - tail| = |y - y_cam| * |d_n / d_n,y - d_t / d_t,y|`` gives
    ``y`` in closed form.

    Returns
    -------
    nose_m, tail_m : ndarray (3,)
    y_m : float
    """
    cam = as_camera(camera)
    if not fuselage_length_m > 0:
        raise ValueError(f"fuselage_length_m must be > 0, got {fuselage_length_m!r}")
    dn = cam.unproject(_pixel(nose_px, "nose_px"))
    dt = cam.unproject(_pixel(tail_px, "tail_px"))
    if min(abs(dn[1]), abs(dt[1])) < 1e-6:
        raise ValueError("nose_px, tail_px: rays parallel to the runway axis")
    if np.sign(dn[1]) != np.sign(dt[1]):
        raise ValueError("nose_px, tail_px: the rays point to opposite sides of the camera")
    k = np.linalg.norm(dn / dn[1] - dt / dt[1])
    if k < 1e-9:
        raise ValueError("nose_px and tail_px coincide")
    dy = np.sign(dn[1]) * fuselage_length_m / k
    c = cam.position_m
    return c + dy / dn[1] * dn, c + dy / dt[1] * dt, float(c[1] + dy)


@dataclass(frozen=True)
class Fuselage:
    """The fuselage between the tips a camera sees.

    Attributes
    ----------
    length_m : float
        Nose tip to tail-cone tip [m].
    reference_station_m : float
        The reference point on the axis, this far aft of the nose tip [m].
    length_std_m : float
        Uncertainty of the length as seen (e.g. tip shapes) [m].
    """

    length_m: float
    reference_station_m: float
    length_std_m: float = 0.0


def height_from_length(camera, nose_px, tail_px, fuselage: Fuselage, *, nose_cov=None,
                       tail_cov=None, orientation_cov=None) -> HeightResult:
    """Reference point from one camera, the fuselage tips and the fuselage length.

    The lateral offset comes from the apparent length (:func:`fuselage_from_endpoints`) and
    the reference point is ``nose + reference_station_m / length_m * (tail - nose)``.

    Parameters
    ----------
    camera : CameraModel or site camera
    nose_px, tail_px : array_like (2,)
        Images of the nose tip and the tail-cone tip [px].
    fuselage : Fuselage
        Its length, the reference point's station and the length's uncertainty [m].
    nose_cov, tail_cov : (2, 2) [px^2] or float [px], optional
    orientation_cov : (3, 3) [rad^2], optional
    """
    cam = as_camera(camera)
    fuselage_length_m, reference_station_m = fuselage.length_m, fuselage.reference_station_m
    length_std_m = fuselage.length_std_m
    if not 0 <= reference_station_m <= fuselage_length_m:
        raise ValueError(f"reference_station_m must be within [0, fuselage_length_m], "
                         f"got {reference_station_m!r}")
    if not length_std_m >= 0:
        raise ValueError(f"length_std_m must be >= 0, got {length_std_m!r}")
    frac = reference_station_m / fuselage_length_m

    def fun(x):
        n, t, y = fuselage_from_endpoints(cam.with_orientation(x[4:7]), x[:2], x[2:4], x[7])
        return np.append(n + frac * (t - n), y)

    x0 = np.concatenate([_pixel(nose_px, "nose_px"), _pixel(tail_px, "tail_px"),
                         cam.orientation_rad, [fuselage_length_m]])
    cov_x = _block(_cov(nose_cov, 2, "nose_cov"), _cov(tail_cov, 2, "tail_cov"),
                   _cov(orientation_cov, 3, "orientation_cov"), np.array([[length_std_m ** 2]]))
    out = fun(x0)
    cov = _propagate(fun, x0, cov_x, [1e-3] * 4 + [1e-7] * 3 + [1e-4])
    n, t, _ = fuselage_from_endpoints(cam, x0[:2], x0[2:4], fuselage_length_m)
    d = n - t
    return HeightResult(position_m=out[:3], covariance_m2=cov[:3, :3], height_m=float(out[2]),
                        height_std_m=float(np.sqrt(cov[2, 2])), method="length",
                        y_plane_m=float(out[3]), y_plane_std_m=float(np.sqrt(cov[3, 3])),
                        pitch_rad=float(np.arctan2(d[2], np.hypot(d[0], d[1]))))


def _closest_point(c1, d1, c2, d2):
    """Midpoint of the common perpendicular of two rays, and their distance."""
    w = c1 - c2
    a, b, c = d1 @ d1, d1 @ d2, d2 @ d2
    d, e = d1 @ w, d2 @ w
    den = a * c - b * b
    if den < 1e-12:
        raise ValueError("the two rays are parallel: no triangulation")
    s, t = (b * e - c * d) / den, (a * e - b * d) / den
    p1, p2 = c1 + s * d1, c2 + t * d2
    return 0.5 * (p1 + p2), float(np.linalg.norm(p1 - p2)), s, t


def _cross_plane_point(c1, d1, c2, d2):
    """Intersection of the rays' traces in the (y, z) plane; x where ray 1 reaches it."""
    a = np.array([[d1[1], -d2[1]], [d1[2], -d2[2]]])
    if abs(np.linalg.det(a)) < 1e-9 * np.hypot(d1[1], d1[2]) * np.hypot(d2[1], d2[2]):
        raise ValueError("the two rays are parallel in the cross-runway plane: "
                         "no triangulation")
    s, t = np.linalg.solve(a, [c2[1] - c1[1], c2[2] - c1[2]])
    p1, p2 = c1 + s * d1, c2 + t * d2
    return np.array([p1[0], p1[1], p1[2]]), float(abs(p1[0] - p2[0])), s, t


def triangulate(cameras: Sequence, pixels: Sequence, *, pixel_covs=None,
                orientation_covs=None, cross_plane: bool = False) -> HeightResult:
    """Reference point from two cameras: the closest point of their two rays.

    Parameters
    ----------
    cameras : sequence of 2 CameraModel or site cameras (refined orientations)
    pixels : sequence of 2 array_like (2,)
        Images of the reference point [px].
    pixel_covs : sequence of 2 (2, 2) [px^2] or float [px], optional
    orientation_covs : sequence of 2 (3, 3) [rad^2], optional
    cross_plane : bool
        Intersect the rays' traces in the cross-runway (y, z) plane instead. For flight
        parallel to the centreline this does not care when each photograph was taken (the
        aircraft moves along x between exposures); it needs cameras at different (y, z),
        e.g. on both sides of the runway. ``x`` is then where the first ray reaches the
        point and ``miss_distance_m`` the x difference of the two rays.
    """
    if len(cameras) != 2 or len(pixels) != 2:
        raise ValueError(f"triangulate needs 2 cameras and 2 pixels, got {len(cameras)} "
                         f"and {len(pixels)}")
    cams: list[CameraModel] = [as_camera(c) for c in cameras]
    uvs = [_pixel(p, f"pixels[{k}]") for k, p in enumerate(pixels)]
    pcs = [None, None] if pixel_covs is None else list(pixel_covs)
    ocs = [None, None] if orientation_covs is None else list(orientation_covs)

    def rays(x):
        out = []
        for k in range(2):
            cam = cams[k].with_orientation(x[5 * k + 2:5 * k + 5])
            out.append((cam.position_m, cam.unproject(x[5 * k:5 * k + 2])))
        return out

    solve = _cross_plane_point if cross_plane else _closest_point

    def fun(x):
        (c1, d1), (c2, d2) = rays(x)
        return solve(c1, d1, c2, d2)[0]

    x0 = np.concatenate([uvs[0], cams[0].orientation_rad, uvs[1], cams[1].orientation_rad])
    (c1, d1), (c2, d2) = rays(x0)
    point, miss, s, t = solve(c1, d1, c2, d2)
    if s <= 0 or t <= 0:
        raise ValueError("the rays meet behind a camera: no triangulation")
    cov_x = _block(_cov(pcs[0], 2, "pixel_covs[0]"), _cov(ocs[0], 3, "orientation_covs[0]"),
                   _cov(pcs[1], 2, "pixel_covs[1]"), _cov(ocs[1], 3, "orientation_covs[1]"))
    cov = _propagate(fun, x0, cov_x, ([1e-3] * 2 + [1e-7] * 3) * 2)
    return HeightResult(position_m=point, covariance_m2=cov, height_m=float(point[2]),
                        height_std_m=float(np.sqrt(cov[2, 2])), method="triangulation",
                        y_plane_m=float(point[1]), y_plane_std_m=float(np.sqrt(cov[1, 1])),
                        miss_distance_m=miss)
