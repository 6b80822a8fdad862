"""Synthetic checkerboard photographs through a camera of known intrinsics and distortion.

:func:`render_checkerboard` maps every pixel exactly back to the board (box-filtered edges);
:func:`random_board_poses` places boards tilted and spread over the frame: the truth against
which :mod:`flyby.photogrammetry.intrinsics` is tested.
"""

from __future__ import annotations

import cv2
import numpy as np

from flyby.photogrammetry.intrinsics import board_points, parse_pattern
from flyby.physics.camera import CameraModel

__all__ = ["random_board_poses", "render_checkerboard"]


def _soft(coord, grad):
    """Box-filtered +-1 of sin(pi coord) across its zero lines [-]."""
    return np.clip(2.0 * np.sin(np.pi * coord) / (np.pi * np.maximum(grad, 1e-9)), -1, 1)


def render_checkerboard(camera: CameraModel, pose, pattern, square_m: float, *,
                        noise_std: float = 1.5, blur_sigma_px: float = 0.5, seed: int = 0,
                        normalized=None) -> np.ndarray:
    """A gray photograph (H, W) uint8 of a checkerboard with a white border.

    Parameters
    ----------
    camera : CameraModel   intrinsics, distortion and ``image_size_px`` (its pose is unused).
    pose : (rotation, translation_m)   as :func:`random_board_poses` gives them: the board to
        camera frame rotation (3, 3) (OpenCV camera axes) and the board origin (first inner
        corner) in the camera frame (3,) [m].
    pattern : str or (int, int)   inner corners.
    square_m : float
    noise_std, blur_sigma_px : float   Gaussian noise [DN] and blur [px].
    seed : int
    normalized : ndarray (H, W, 2), optional   ``camera.pixel_to_normalized`` of every pixel,
        to reuse between views.
    """
    cols, rows = parse_pattern(pattern)
    w, h = camera.image_size_px
    if normalized is None:
        uu, vv = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
        normalized = camera.pixel_to_normalized(np.stack([uu, vv], -1))
    rotation, translation_m = pose
    r = np.asarray(rotation, float)
    t = np.asarray(translation_m, float)
    d = np.concatenate([normalized, np.ones((h, w, 1))], axis=-1)
    n = r[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (n @ t) / (d @ n)
    p = (s[..., None] * d - t) @ r                       # board frame [m]
    bx, by = p[..., 0] / square_m + 1.0, p[..., 1] / square_m + 1.0   # squares, 0 at edge
    gx = np.hypot(*np.gradient(bx))
    gy = np.hypot(*np.gradient(by))
    # clamped half a square inside the border: the outer squares do not flip there
    checker = _soft(np.clip(bx, 0.5, cols + 0.5), gx) * _soft(np.clip(by, 0.5, rows + 0.5), gy)
    inside = np.clip(0.5 + np.minimum.reduce([bx, cols + 1 - bx]) / gx, 0, 1) * \
        np.clip(0.5 + np.minimum.reduce([by, rows + 1 - by]) / gy, 0, 1)
    card = np.clip(0.5 + np.minimum.reduce([bx + 1, cols + 2 - bx]) / gx, 0, 1) * \
        np.clip(0.5 + np.minimum.reduce([by + 1, rows + 2 - by]) / gy, 0, 1)
    white, black, background = 215.0, 35.0, 105.0
    board = white + (inside * (0.5 - 0.5 * checker)) * (black - white)
    img = background + card * (board - background)
    img = np.where(np.isfinite(img) & (s > 0), img, background)
    if blur_sigma_px > 0:
        img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), blur_sigma_px)
    rng = np.random.default_rng(seed)
    img = img + rng.normal(0.0, noise_std, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def random_board_poses(camera: CameraModel, pattern, square_m: float, n: int,
                       rng: np.random.Generator, margin_px: float = 40.0):
    """`n` board poses (rotation, translation) whose corners all lie inside the image,
    tilted up to 40 deg and spread over the frame (corners near the edges, for the
    distortion)."""
    cols, rows = parse_pattern(pattern)
    pts = board_points((cols, rows), square_m)
    centre = pts.mean(axis=0)
    w, h = camera.image_size_px
    out = []
    for _ in range(200 * n):
        if len(out) == n:
            break
        ax, ay, az = np.radians(rng.uniform([-40, -40, -25], [40, 40, 25]))
        r = cv2.Rodrigues(np.array([ax, ay, az]))[0]
        size = np.linalg.norm(pts[-1] - pts[0])
        dist = camera.fx * size / rng.uniform(0.45, 0.8) / w
        target = camera.pixel_to_normalized(rng.uniform([0.2 * w, 0.2 * h], [0.8 * w, 0.8 * h]))
        t = np.append(target, 1.0) * dist - r @ centre
        pc = pts @ r.T + t
        if np.any(pc[:, 2] <= 0):
            continue
        uv = camera.normalized_to_pixel(pc[:, :2] / pc[:, 2:])
        if np.all(np.isfinite(uv)) and np.all((uv > margin_px) & (uv < [w - margin_px,
                                                                           h - margin_px])):
            out.append((r, t))
    if len(out) < n:
        raise ValueError(f"could not place {n} boards inside the image")
    return out
