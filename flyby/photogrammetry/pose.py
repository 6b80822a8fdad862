"""Camera orientation from matched lights, with the projection centre known from the survey.

The lights lie nearly in the runway plane, so the general 6-degree-of-freedom resection is
poorly conditioned; the tower camera's projection centre is surveyed, which leaves three
angles. Starting values come from the rays (Wahba's problem, closed form by SVD, exact for
any point layout) or from OpenCV's planar IPPE solution; then a Levenberg-Marquardt
(Gauss-Newton) refinement minimizes the reprojection error in pixels, optionally with the
centre free under a prior of its survey accuracy. The covariance of the angles is
``sigma_px^2 (J^T J)^-1`` with ``sigma_px`` estimated from the residuals (or given).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from flyby.physics.camera import CameraModel, as_camera, orientation_from_rotation

__all__ = ["PoseResult", "orientation_from_rays", "initial_orientation", "planar_pose",
           "refine_pose", "estimate_pose"]


@dataclass(frozen=True)
class PoseResult:
    """Refined camera pose.

    Attributes
    ----------
    orientation_rad : ndarray (3,)   ``[yaw, pitch, roll]`` [rad].
    position_m : ndarray (3,)   projection centre [m] (the survey's unless estimated).
    covariance : ndarray (p, p)   of ``[yaw, pitch, roll]`` [rad^2] and, when the centre is
        estimated, of ``[x, y, z]`` [m^2] after them.
    std_rad : ndarray (3,)   standard deviations of the angles [rad].
    residuals_px : ndarray (N, 2)   projected minus measured [px].
    reprojection_rms_px : float   ``sqrt(mean(du^2 + dv^2))`` [px].
    sigma_px : float   pixel standard deviation per axis behind the covariance [px].
    n_points, iterations : int
    success : bool
    message : str
    """

    orientation_rad: np.ndarray
    position_m: np.ndarray
    covariance: np.ndarray
    std_rad: np.ndarray
    residuals_px: np.ndarray
    reprojection_rms_px: float
    sigma_px: float
    n_points: int
    iterations: int
    success: bool
    message: str

    @property
    def orientation_deg(self) -> np.ndarray:
        """``[yaw, pitch, roll]`` [deg]."""
        return np.degrees(self.orientation_rad)

    def camera(self, camera) -> CameraModel:
        """`camera` (intrinsics) with this pose."""
        return as_camera(camera, self.orientation_rad).with_position(self.position_m)


def _check(points_m, pixels):
    p = np.asarray(points_m, dtype=float)
    q = np.asarray(pixels, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points_m must have shape (N, 3), got {p.shape}")
    if q.shape != (len(p), 2):
        raise ValueError(f"pixels must have shape ({len(p)}, 2), got {q.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("points_m and pixels must be finite")
    return p, q


def _intrinsic_camera(camera) -> CameraModel:
    """A CameraModel of `camera` even if it has no orientation (only intrinsics matter)."""
    if isinstance(camera, CameraModel) or getattr(camera, "orientation_deg", None) is not None:
        return as_camera(camera)
    return as_camera(camera, np.zeros(3))


def orientation_from_rays(world_dirs, camera_dirs, weights=None) -> np.ndarray:
    """Rotation ``R_wc`` that best maps camera-frame directions onto runway directions.

    Wahba's problem solved by SVD: minimizes ``sum w_i |d_w,i - R_wc d_c,i|^2``.

    Parameters
    ----------
    world_dirs, camera_dirs : array_like (N, 3)
        Directions (need not be unit) of N >= 2 non-parallel rays.
    weights : array_like (N,), optional

    Returns
    -------
    ndarray (3, 3)
    """
    a = np.asarray(world_dirs, float)
    b = np.asarray(camera_dirs, float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3 or len(a) < 2:
        raise ValueError(f"world_dirs and camera_dirs must both be (N >= 2, 3), "
                         f"got {a.shape} and {b.shape}")
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    w = np.ones(len(a)) if weights is None else np.asarray(weights, float)
    u, _, vt = np.linalg.svd((a * w[:, None]).T @ b)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def initial_orientation(camera, points_m, pixels) -> np.ndarray:
    """Orientation [rad] from the rays of the known projection centre (closed form)."""
    cam = _intrinsic_camera(camera)
    p, q = _check(points_m, pixels)
    xy = cam.pixel_to_normalized(q)
    rc = np.column_stack([xy, np.ones(len(xy))])
    return orientation_from_rotation(orientation_from_rays(p - cam.position_m, rc))


def planar_pose(camera, points_m, pixels) -> tuple[np.ndarray, np.ndarray]:
    """Orientation [rad] and centre [m] by OpenCV's IPPE on the near-coplanar lights.

    The points are expressed in their best-fit plane (out-of-plane offsets dropped), so this
    is a starting value; it does not use the surveyed centre. Needs >= 4 points.
    """
    cam = _intrinsic_camera(camera)
    p, q = _check(points_m, pixels)
    if len(p) < 4:
        raise ValueError(f"planar_pose needs at least 4 points, got {len(p)}")
    c = p.mean(0)
    _, _, vt = np.linalg.svd(p - c)
    e = vt.T                                            # columns: plane axes, normal
    if np.linalg.det(e) < 0:
        e[:, 2] *= -1
    obj = (p - c) @ e
    obj[:, 2] = 0.0
    ok, rvec, tvec = cv2.solvePnP(obj, q.reshape(-1, 1, 2), cam.camera_matrix,
                                  cam.distortion, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise ValueError("planar_pose: IPPE found no solution")
    r_co = cv2.Rodrigues(rvec)[0]                       # object (plane) -> camera
    r_cw = r_co @ e.T
    centre = c - r_cw.T @ tvec.ravel()
    return orientation_from_rotation(r_cw.T), centre


def refine_pose(camera, points_m, pixels, *, orientation0=None, estimate_position=False,
                position_sigma_m: float = 0.05, pixel_sigma: float | None = None,
                pixel_sigma_floor: float = 0.0, max_iter: int = 50,
                tol: float = 1e-12) -> PoseResult:
    """Levenberg-Marquardt refinement of the orientation (and optionally the centre).

    Parameters
    ----------
    camera : CameraModel or site camera
        Intrinsics, surveyed centre and (unless `orientation0`) the start orientation.
    points_m : array_like (N, 3)
        Runway positions of the matched lights [m].
    pixels : array_like (N, 2)
        Their measured image positions [px].
    orientation0 : array_like (3,), optional
        Start ``[yaw, pitch, roll]`` [rad].
    estimate_position : bool
        Also estimate the centre, with a prior of `position_sigma_m` [m] about the survey.
    pixel_sigma : float, optional
        Pixel standard deviation [px]; by default estimated from the residuals.
    pixel_sigma_floor : float
        The estimated pixel standard deviation is at least this [px] (model errors that
        the residuals do not show).
    max_iter : int
    tol : float
        Convergence threshold on the step [rad, m].

    Returns
    -------
    PoseResult
    """
    base = as_camera(camera, orientation0) if orientation0 is not None else as_camera(camera)
    p, q = _check(points_m, pixels)
    if len(p) < 2:
        raise ValueError(f"refine_pose needs at least 2 points, got {len(p)}")
    if pixel_sigma is not None and not pixel_sigma > 0:
        raise ValueError(f"pixel_sigma must be > 0 [px], got {pixel_sigma!r}")
    if not pixel_sigma_floor >= 0:
        raise ValueError(f"pixel_sigma_floor must be >= 0 [px], got {pixel_sigma_floor!r}")
    if estimate_position and not position_sigma_m > 0:
        raise ValueError(f"position_sigma_m must be > 0 [m], got {position_sigma_m!r}")
    x0 = np.concatenate([base.orientation_rad, base.position_m]) if estimate_position \
        else base.orientation_rad.copy()
    if pixel_sigma is None and estimate_position:     # weight of the prior needs sigma_px
        x1, _, _, _, res = _lm(base, p, q, x0, 1.0, position_sigma_m, max_iter, tol)
        sig = max(float(np.sqrt(np.sum(res ** 2) / max(2 * len(p) - 3, 1))), 1e-3)
        x, j, it, (success, message), res = _lm(base, p, q, x1, sig, position_sigma_m,
                                                 max_iter, tol)
    else:
        sig = 1.0 if pixel_sigma is None else float(pixel_sigma)
        x, j, it, (success, message), res = _lm(base, p, q, x0, sig, position_sigma_m,
                                                 max_iter, tol)
    dof = 2 * len(p) - 3
    if pixel_sigma is None:
        sig_hat = float(np.sqrt(np.sum(res ** 2) / dof)) if dof > 0 else np.nan
        sig_hat = max(sig_hat, float(pixel_sigma_floor))
    else:
        sig_hat = float(pixel_sigma)
    n2 = 2 * len(p)
    jp = j[:n2] * sig                                  # Jacobian in px per parameter unit
    h = jp.T @ jp / sig_hat ** 2
    if estimate_position:
        h = h + j[n2:].T @ j[n2:]
    cov = np.linalg.inv(h)
    return PoseResult(orientation_rad=np.array(x[:3]), position_m=np.array(
        x[3:] if estimate_position else base.position_m), covariance=cov,
        std_rad=np.sqrt(np.diag(cov)[:3]), residuals_px=res,
        reprojection_rms_px=float(np.sqrt(np.mean(np.sum(res ** 2, 1)))), sigma_px=sig_hat,
        n_points=len(p), iterations=it, success=bool(success), message=message)


def _lm(base: CameraModel, p, q, x, sig, position_sigma_m, max_iter, tol):
    """Levenberg-Marquardt on [angles] or [angles, centre]; pixel rows weighted 1/sig."""
    estimate_position = len(x) == 6
    c0 = base.position_m

    def system(x):
        cam = base.with_orientation(x[:3]).with_position(x[3:] if estimate_position else c0)
        uv, d_or, _, d_pos = cam.project_jacobians(p)
        r = (uv - q).ravel() / sig
        j = d_or.reshape(-1, 3) / sig
        if estimate_position:
            j = np.hstack([j, d_pos.reshape(-1, 3) / sig])
            r = np.concatenate([r, (x[3:] - c0) / position_sigma_m])
            j = np.vstack([j, np.hstack([np.zeros((3, 3)), np.eye(3) / position_sigma_m])])
        return r, j

    try:
        r, j = system(x)
    except ValueError as exc:
        raise ValueError(f"refine_pose: {exc}") from None
    cost, lam, n_iter = float(r @ r), 1e-6, 0
    status = (False, "maximum number of iterations reached")
    for it in range(1, max_iter + 1):
        n_iter = it
        g, h = j.T @ r, j.T @ j
        step = np.linalg.solve(h + lam * np.diag(np.diag(h)), -g)
        try:
            r_new, j_new = system(x + step)
            cost_new = float(r_new @ r_new)
        except ValueError:                              # a point went behind the camera
            cost_new = np.inf
        if cost_new <= cost:
            x, r, j, cost = x + step, r_new, j_new, cost_new
            lam = max(lam / 10.0, 1e-12)
            if np.max(np.abs(step)) < tol:
                status = (True, "converged")
                break
        else:
            lam *= 10.0
            if lam > 1e8:
                status = (bool(np.max(np.abs(step)) < 1e-9), "no further decrease")
                break
    return x, j, n_iter, status, (r[: 2 * len(p)] * sig).reshape(-1, 2)


def estimate_pose(camera, points_m, pixels, *, start: str = "rays", **kwargs) -> PoseResult:
    """Start (``"rays"``: closed form with the known centre, ``"ippe"``: planar) + refine.

    Keyword arguments go to :func:`refine_pose`.
    """
    if start == "rays":
        a0 = initial_orientation(camera, points_m, pixels)
    elif start == "ippe":
        a0 = planar_pose(camera, points_m, pixels)[0]
    else:
        raise ValueError(f"start must be 'rays' or 'ippe', got {start!r}")
    return refine_pose(camera, points_m, pixels, orientation0=a0, **kwargs)
