"""Pinhole camera with OpenCV intrinsics and lens distortion, in the runway frame.

Frames (contract): the runway frame has x along the centreline, y horizontal to the left of
x, z up. The camera frame is OpenCV's: X to the right of the image, Y down, Z along the
optical axis. Pixel (0, 0) is the centre of the top-left pixel; ``u`` runs to the right
(column) and ``v`` down (row), so a pixel array is ``(u, v)``, not scikit-image's (row, col).

Orientation ``[yaw, pitch, roll]`` [rad] of the optical axis: yaw is its azimuth from +x
towards +y, pitch its elevation above the horizontal (up positive), roll the rotation about
the axis, positive when the right side of the image goes down. With these, the columns of
the camera-to-runway rotation are (right, down, forward)::

    R_wc = Rz(yaw) @ Ry(-pitch) @ B @ Rz(roll),   B = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]

and a runway point P projects through ``p_c = R_wc.T @ (P - C)``, ``x = X/Z, y = Y/Z``,
OpenCV's distortion (k1 k2 p1 p2 k3), then ``u = fx x' + cx, v = fy y' + cy``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = [
    "CameraModel", "rotation_from_orientation", "orientation_from_rotation",
    "rotation_derivatives", "look_at_orientation", "distort", "distort_jacobian",
    "undistort", "as_camera",
]

_B = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
_KZ = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # dRz(a)/da = Rz(a) Kz
_KY = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # dRy(a)/da = Ry(a) Ky


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _angles(orientation) -> np.ndarray:
    a = np.asarray(orientation, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"orientation must be 3 finite angles [yaw, pitch, roll] in rad, "
                         f"got {orientation!r}")
    return a


def rotation_from_orientation(orientation) -> np.ndarray:
    """Camera-to-runway rotation ``R_wc`` (columns: image right, image down, optical axis).

    Parameters
    ----------
    orientation : array_like, shape (3,)
        ``[yaw, pitch, roll]`` of the optical axis [rad], contract convention.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R_wc``; a runway vector is ``R_wc @ v_camera``.
    """
    yaw, pitch, roll = _angles(orientation)
    return _rz(yaw) @ _ry(-pitch) @ _B @ _rz(roll)


def rotation_derivatives(orientation) -> np.ndarray:
    """Derivatives of ``R_wc`` with respect to yaw, pitch and roll, shape (3, 3, 3) [1/rad]."""
    yaw, pitch, roll = _angles(orientation)
    a, b, c = _rz(yaw), _ry(-pitch), _B @ _rz(roll)
    return np.stack([a @ _KZ @ b @ c, -(a @ b @ _KY @ c), a @ b @ c @ _KZ])


def orientation_from_rotation(rotation) -> np.ndarray:
    """Inverse of :func:`rotation_from_orientation`: ``[yaw, pitch, roll]`` [rad].

    Yaw and roll are returned in (-pi, pi], pitch in [-pi/2, pi/2].
    """
    r = np.asarray(rotation, dtype=float)
    if r.shape != (3, 3) or not np.all(np.isfinite(r)):
        raise ValueError(f"rotation must be a finite 3x3 matrix, got shape {r.shape}")
    if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise ValueError("rotation must be a proper orthonormal matrix")
    f = r[:, 2]
    yaw = float(np.arctan2(f[1], f[0]))
    pitch = float(np.arcsin(np.clip(f[2], -1.0, 1.0)))
    m = (_rz(yaw) @ _ry(-pitch) @ _B).T @ r
    roll = float(np.arctan2(m[1, 0], m[0, 0]))
    return np.array([yaw, pitch, roll])


def look_at_orientation(position_m, target_m, roll: float = 0.0) -> np.ndarray:
    """Orientation [rad] whose optical axis points from `position_m` at `target_m`."""
    d = np.asarray(target_m, float) - np.asarray(position_m, float)
    if d.shape != (3,) or np.linalg.norm(d) == 0:
        raise ValueError(f"target_m must differ from position_m, got {target_m!r}")
    return np.array([np.arctan2(d[1], d[0]), np.arctan2(d[2], np.hypot(d[0], d[1])), roll])


def _dist(distortion) -> np.ndarray:
    k = np.asarray(distortion, dtype=float).ravel()
    if k.size == 4:
        k = np.append(k, 0.0)
    if k.shape != (5,) or not np.all(np.isfinite(k)):
        raise ValueError(f"distortion must be 4 or 5 finite values (k1 k2 p1 p2 [k3]), "
                         f"got {distortion!r}")
    return k


def _distort(x, y, k):
    k1, k2, p1, p2, k3 = k
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return (x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y)


def _distort_jac(x, y, k):
    k1, k2, p1, p2, k3 = k
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    drad = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
    j00 = radial + 2.0 * x * x * drad + 2.0 * p1 * y + 6.0 * p2 * x
    j01 = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y
    j11 = radial + 2.0 * y * y * drad + 6.0 * p1 * y + 2.0 * p2 * x
    return j00, j01, j11


def distort(xy, distortion) -> np.ndarray:
    """Apply OpenCV's lens distortion to normalized image coordinates, shape (..., 2)."""
    k = _dist(distortion)
    xy = np.asarray(xy, dtype=float)
    return np.stack(_distort(xy[..., 0], xy[..., 1], k), axis=-1)


def distort_jacobian(xy, distortion) -> np.ndarray:
    """Jacobian of :func:`distort`, shape (..., 2, 2): ``d(xd, yd) / d(x, y)``."""
    k = _dist(distortion)
    xy = np.asarray(xy, dtype=float)
    j00, j01, j11 = _distort_jac(xy[..., 0], xy[..., 1], k)
    return np.stack([np.stack([j00, j01], -1), np.stack([j01, j11], -1)], -2)


def undistort(xyd, distortion, iterations: int = 30, tol: float = 1e-13) -> np.ndarray:
    """Invert :func:`distort` by Newton's method, shape (..., 2) normalized coordinates.

    Converges to 1e-13 within a few iterations inside the image of any lens whose
    distortion is monotonic there; points where it does not converge are returned as NaN.
    """
    k = _dist(distortion)
    xyd = np.asarray(xyd, dtype=float)
    if not np.any(k):
        return xyd.copy()
    xd, yd = xyd[..., 0], xyd[..., 1]
    r2 = xd * xd + yd * yd                            # start: one fixed-point step
    rad = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x, y = xd / rad, yd / rad
        for _ in range(iterations):
            fx, fy = _distort(x, y, k)
            rx, ry = fx - xd, fy - yd
            j00, j01, j11 = _distort_jac(x, y, k)
            det = j00 * j11 - j01 * j01
            dx = (j11 * rx - j01 * ry) / det
            dy = (j00 * ry - j01 * rx) / det
            x, y = x - dx, y - dy
            if not np.nanmax(np.abs(dx) + np.abs(dy), initial=0.0) >= tol:
                break
        fx, fy = _distort(x, y, k)
        bad = ~((np.abs(fx - xd) < 1e-9) & (np.abs(fy - yd) < 1e-9))
    out = np.stack([x, y], axis=-1)
    out[bad] = np.nan
    return out


@dataclass(frozen=True)
class CameraModel:
    """A calibrated camera placed in the runway frame.

    Parameters
    ----------
    position_m : ndarray, shape (3,)
        Projection centre in the runway frame [m].
    orientation_rad : ndarray, shape (3,)
        ``[yaw, pitch, roll]`` [rad] (module docstring).
    fx, fy : float
        Focal lengths [px].
    cx, cy : float
        Principal point [px].
    distortion : ndarray, shape (5,)
        OpenCV k1 k2 p1 p2 k3 [-].
    image_size_px : tuple of int or None
        ``(width, height)`` [px].
    name : str
    """

    position_m: np.ndarray
    orientation_rad: np.ndarray
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: np.ndarray = field(default_factory=lambda: np.zeros(5))
    image_size_px: tuple[int, int] | None = None
    name: str = "camera"

    def __post_init__(self):
        pos = np.asarray(self.position_m, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"position_m must be 3 finite values [m], got {self.position_m!r}")
        object.__setattr__(self, "position_m", pos)
        object.__setattr__(self, "orientation_rad", _angles(self.orientation_rad).copy())
        for name in ("fx", "fy"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be a positive focal length [px], got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("cx", "cy"):
            v = float(getattr(self, name))
            if not np.isfinite(v):
                raise ValueError(f"{name} must be finite [px], got {v!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "distortion", _dist(self.distortion))
        if self.image_size_px is not None:
            size = tuple(int(s) for s in self.image_size_px)
            if len(size) != 2 or min(size) <= 0:
                raise ValueError(f"image_size_px must be (width, height) > 0, "
                                 f"got {self.image_size_px!r}")
            object.__setattr__(self, "image_size_px", size)

    # --- construction -------------------------------------------------------------------
    @classmethod
    def from_site(cls, camera, orientation_rad=None) -> CameraModel:
        """Build from a site camera (duck-typed: ``position_m, fx, fy, cx, cy, distortion,
        orientation_deg, image_size_px, name``). `orientation_rad` overrides the site's."""
        if orientation_rad is None:
            deg = getattr(camera, "orientation_deg", None)
            if deg is None:
                raise ValueError(f"camera {getattr(camera, 'name', '?')!r} has no "
                                 "orientation_deg; give orientation_rad")
            orientation_rad = np.radians(np.asarray(deg, dtype=float))
        dist = getattr(camera, "distortion", None)
        return cls(position_m=camera.position_m, orientation_rad=orientation_rad,
                   fx=camera.fx, fy=camera.fy, cx=camera.cx, cy=camera.cy,
                   distortion=np.zeros(5) if dist is None else dist,
                   image_size_px=getattr(camera, "image_size_px", None),
                   name=str(getattr(camera, "name", "camera")))

    def with_orientation(self, orientation_rad) -> CameraModel:
        """Copy with another orientation [rad]."""
        return replace(self, orientation_rad=np.asarray(orientation_rad, dtype=float))

    def with_position(self, position_m) -> CameraModel:
        """Copy with another projection centre [m]."""
        return replace(self, position_m=np.asarray(position_m, dtype=float))

    def scaled(self, factor: float) -> CameraModel:
        """The same camera with an image `factor` times as large (focal, centre, size)."""
        if not factor > 0:
            raise ValueError(f"factor must be > 0, got {factor!r}")
        size = None if self.image_size_px is None else (
            int(round(self.image_size_px[0] * factor)), int(round(self.image_size_px[1] * factor)))
        return replace(self, fx=self.fx * factor, fy=self.fy * factor,
                       cx=(self.cx + 0.5) * factor - 0.5, cy=(self.cy + 0.5) * factor - 0.5,
                       image_size_px=size)

    # --- geometry -----------------------------------------------------------------------
    @property
    def rotation_wc(self) -> np.ndarray:
        """Camera-to-runway rotation, shape (3, 3)."""
        return rotation_from_orientation(self.orientation_rad)

    @property
    def orientation_deg(self) -> np.ndarray:
        """``[yaw, pitch, roll]`` [deg]."""
        return np.degrees(self.orientation_rad)

    @property
    def camera_matrix(self) -> np.ndarray:
        """OpenCV's K, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_camera(self, points_m) -> np.ndarray:
        """Runway points (..., 3) [m] to camera-frame coordinates (..., 3) [m]."""
        p = np.asarray(points_m, dtype=float)
        if p.shape[-1:] != (3,):
            raise ValueError(f"points_m must have shape (..., 3), got {p.shape}")
        return (p - self.position_m) @ self.rotation_wc

    def normalized_to_pixel(self, xy) -> np.ndarray:
        """Undistorted normalized coordinates (..., 2) to pixels (..., 2)."""
        d = distort(xy, self.distortion)
        return np.stack([self.fx * d[..., 0] + self.cx, self.fy * d[..., 1] + self.cy], -1)

    def pixel_to_normalized(self, uv) -> np.ndarray:
        """Pixels (..., 2) to undistorted normalized coordinates (..., 2)."""
        uv = np.asarray(uv, dtype=float)
        if uv.shape[-1:] != (2,):
            raise ValueError(f"pixels must have shape (..., 2), got {uv.shape}")
        xyd = np.stack([(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy], -1)
        return undistort(xyd, self.distortion)

    def project(self, points_m) -> np.ndarray:
        """Pixels (..., 2) of runway points (..., 3) [m]; NaN for points behind the camera."""
        pc = self.to_camera(points_m)
        z = pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = pc[..., :2] / np.where(z > 0, z, np.nan)[..., None]
        return self.normalized_to_pixel(xy)

    def unproject(self, uv) -> np.ndarray:
        """Unit ray directions (..., 3) in the runway frame through pixels (..., 2)."""
        xy = self.pixel_to_normalized(uv)
        d = np.concatenate([xy, np.ones(xy.shape[:-1] + (1,))], axis=-1) @ self.rotation_wc.T
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project_jacobians(self, points_m):
        """Pixels and their derivatives, for N points (N, 3).

        Returns
        -------
        uv : ndarray (N, 2) [px]
        d_orientation : ndarray (N, 2, 3) [px/rad], w.r.t. yaw, pitch, roll
        d_point : ndarray (N, 2, 3) [px/m], w.r.t. the runway point
        d_position : ndarray (N, 2, 3) [px/m], w.r.t. the projection centre
        """
        p = np.atleast_2d(np.asarray(points_m, dtype=float))
        r = self.rotation_wc
        dr = rotation_derivatives(self.orientation_rad)
        rel = p - self.position_m
        pc = rel @ r
        z = pc[:, 2]
        if np.any(z <= 0):
            raise ValueError("points_m: a point lies behind the camera")
        xy = pc[:, :2] / z[:, None]
        dn = np.zeros((len(p), 2, 3))                    # d(x, y)/d p_c
        dn[:, 0, 0] = 1.0 / z
        dn[:, 1, 1] = 1.0 / z
        dn[:, :, 2] = -xy / z[:, None]
        dd = distort_jacobian(xy, self.distortion)       # d(xd, yd)/d(x, y)
        scale = np.array([self.fx, self.fy])[None, :, None]
        dpc = scale * (dd @ dn)                          # d uv / d p_c, (N, 2, 3)
        d_point = dpc @ r.T                              # p_c = R^T (P - C)
        d_orient = np.stack([dpc @ (rel @ dr[k])[:, :, None] for k in range(3)], -1)[:, :, 0, :]
        uv = self.normalized_to_pixel(xy)
        return uv, d_orient, d_point, -d_point

    def in_image(self, uv, margin: float = 0.0) -> np.ndarray:
        """True where pixels (..., 2) lie at least `margin` px inside the image."""
        if self.image_size_px is None:
            raise ValueError(f"camera {self.name!r}: image_size_px is unknown")
        uv = np.asarray(uv, dtype=float)
        w, h = self.image_size_px
        with np.errstate(invalid="ignore"):
            return ((uv[..., 0] >= -0.5 + margin) & (uv[..., 0] <= w - 0.5 - margin)
                    & (uv[..., 1] >= -0.5 + margin) & (uv[..., 1] <= h - 0.5 - margin))


def as_camera(camera, orientation_rad=None) -> CameraModel:
    """A :class:`CameraModel` from itself or from a duck-typed site camera."""
    if isinstance(camera, CameraModel):
        return camera if orientation_rad is None else camera.with_orientation(orientation_rad)
    return CameraModel.from_site(camera, orientation_rad)
