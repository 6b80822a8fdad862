"""Camera intrinsics and lens distortion from photographs of a checkerboard (OpenCV).

The tower camera is calibrated on the ground: a flat checkerboard of known square size is
photographed a dozen times at different tilts and positions covering the whole frame (with
the focus and zoom of the flybys). In each photo the inner corners are found
(``cv2.findChessboardCorners``) and refined to sub-pixel (``cv2.cornerSubPix``); Zhang's
method (``cv2.calibrateCameraExtended``) then gives the focal lengths, the principal point
and the distortion (OpenCV's k1 k2 p1 p2 k3, k3 held at 0 unless asked for) with their
standard deviations and the reprojection error. The result is the ``[[camera]]`` entry of
``site.toml`` (:func:`camera_toml`), to which the surveyed ``position_m`` is added.

:func:`render_checkerboard` renders synthetic checkerboard photographs through a camera of
known intrinsics and distortion (exact inverse mapping of every pixel to the board, box-
filtered edges), to test the calibration against the truth.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from flyby.atomic import atomic_write_text
from flyby.camera import CameraModel
from flyby.image_header import check_image

__all__ = ["IntrinsicsResult", "parse_pattern", "board_points", "find_corners",
           "calibrate_from_corners", "calibrate_folder", "render_checkerboard",
           "random_board_poses", "camera_toml", "write_camera_toml", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")
_STD_NAMES = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


@dataclass(frozen=True)
class IntrinsicsResult:
    """Calibrated intrinsics.

    Attributes
    ----------
    fx, fy, cx, cy : float   focal lengths and principal point [px].
    distortion : ndarray (5,)   OpenCV k1 k2 p1 p2 k3 [-].
    image_size_px : (int, int)   (width, height).
    std : dict   standard deviation of fx fy cx cy [px], k1 k2 p1 p2 k3 [-] (0 if held).
    rms_px : float   RMS reprojection error of all corners [px].
    per_view_rms_px : ndarray   per photograph [px].
    files_used : tuple of str
    files_rejected : tuple of (str, str)   photo and why.
    n_corners : int   corners per photograph.
    success : bool
    message : str
    """

    fx: float
    fy: float
    cx: float
    cy: float
    distortion: np.ndarray
    image_size_px: tuple[int, int]
    std: dict[str, float]
    rms_px: float
    per_view_rms_px: np.ndarray
    files_used: tuple[str, ...]
    files_rejected: tuple[tuple[str, str], ...]
    n_corners: int
    success: bool
    message: str

    @property
    def camera_matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def parse_pattern(text: str | tuple[int, int]) -> tuple[int, int]:
    """Inner corners ``(columns, rows)`` of ``"9x6"`` (or a pair), both >= 3 (OpenCV's
    convention: a 9x6 board has 10 x 7 squares)."""
    if isinstance(text, tuple):
        parts = list(text)
    else:
        parts = str(text).lower().replace("*", "x").split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except (TypeError, ValueError):
        raise ValueError(f"pattern must be inner corners as COLSxROWS, e.g. 9x6, "
                         f"got {text!r}") from None
    if min(cols, rows) < 3:
        raise ValueError(f"pattern must have at least 3 inner corners each way, got {text!r}")
    return cols, rows


def board_points(pattern, square_m: float) -> np.ndarray:
    """Inner corners in the board frame, (cols * rows, 3) [m], in OpenCV's order (row by
    row), z = 0."""
    cols, rows = parse_pattern(pattern)
    if not square_m > 0:
        raise ValueError(f"square size must be > 0, got {square_m!r}")
    jj, ii = np.mgrid[0:rows, 0:cols]
    return np.column_stack([ii.ravel() * square_m, jj.ravel() * square_m,
                            np.zeros(cols * rows)]).astype(np.float64)


def _gray(image) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img, np.uint8), cv2.COLOR_RGB2GRAY)
    if img.ndim != 2:
        raise ValueError(f"image must be (H, W) or (H, W, 3), got shape {img.shape}")
    return np.ascontiguousarray(img, np.uint8)


def find_corners(image, pattern) -> np.ndarray | None:
    """Sub-pixel inner corners (cols * rows, 2) [px] of the checkerboard, or None.

    The refinement window is sized to the squares (40 % of the corner spacing, 3-15 px).
    """
    cols, rows = parse_pattern(pattern)
    gray = _gray(image)
    if min(gray.shape) < 4 * max(cols, rows):            # too small to hold the board
        return None
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
    if not found:
        return None
    c = corners.reshape(rows, cols, 2)
    spacing = min(np.linalg.norm(np.diff(c, axis=1), axis=2).min(),
                  np.linalg.norm(np.diff(c, axis=0), axis=2).min())
    win = int(np.clip(0.4 * spacing, 3, 15))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    corners = cv2.cornerSubPix(gray, corners.astype(np.float32), (win, win), (-1, -1), crit)
    return corners.reshape(-1, 2).astype(float)


def calibrate_from_corners(corner_sets, pattern, square_m: float, image_size_px, *,
                           k3: bool = False, tangential: bool = True,
                           files=None, rejected=()) -> IntrinsicsResult:
    """Zhang's calibration from the corners of several views.

    Parameters
    ----------
    corner_sets : sequence of ndarray (cols * rows, 2) [px]
    pattern : str or (int, int)   inner corners, e.g. ``"9x6"``.
    square_m : float   side of a square [m].
    image_size_px : (int, int)   (width, height).
    k3 : bool   also estimate k3 (else held at 0).
    tangential : bool   estimate p1, p2 (else held at 0).
    files, rejected : for the record in the result.
    """
    cols, rows = parse_pattern(pattern)
    sets = [np.asarray(c, float).reshape(-1, 2) for c in corner_sets]
    if len(sets) < 3:
        raise ValueError(f"corner_sets: need the board in at least 3 photographs, got "
                         f"{len(sets)}")
    for k, c in enumerate(sets):
        if c.shape != (cols * rows, 2) or not np.all(np.isfinite(c)):
            raise ValueError(f"corner_sets[{k}] must be {cols * rows} finite pixels, got "
                             f"shape {c.shape}")
    w, h = (int(v) for v in image_size_px)
    obj = board_points((cols, rows), square_m).astype(np.float32)
    flags = 0 if k3 else cv2.CALIB_FIX_K3
    if not tangential:
        flags |= cv2.CALIB_ZERO_TANGENT_DIST
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 200, 1e-12)
    rms, k, dist, _, _, std_int, _, per_view = cv2.calibrateCameraExtended(
        [obj] * len(sets), [c.astype(np.float32).reshape(-1, 1, 2) for c in sets], (w, h),
        None, None, flags=flags, criteria=crit)
    dist = np.asarray(dist, float).ravel()[:5]
    std = dict(zip(_STD_NAMES, np.asarray(std_int, float).ravel()[:9], strict=True))
    ok = bool(np.isfinite(rms) and rms < 2.0)
    return IntrinsicsResult(float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]),
                            np.pad(dist, (0, 5 - dist.size)), (w, h), std, float(rms),
                            np.asarray(per_view, float).ravel(),
                            tuple(files or (f"view {i}" for i in range(len(sets)))),
                            tuple(rejected), cols * rows, ok,
                            "ok" if ok else f"reprojection error {rms:.2f} px: check the "
                                            f"pattern, the square size and the photos")


def calibrate_folder(folder: str | os.PathLike, pattern, square_mm: float, *,
                     k3: bool = False, tangential: bool = True) -> IntrinsicsResult:
    """Calibrate from every photo (JPEG, PNG, TIFF, BMP) of `folder`.

    Photos where the board is not found are listed in ``files_rejected``; photos of another
    size than the first are an error, as are fewer than 3 photos with the board.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"checkerboard folder {folder} does not exist")
    if not square_mm > 0:
        raise ValueError(f"square size must be > 0 mm, got {square_mm!r}")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ValueError(f"{folder}: no photographs ({', '.join(IMAGE_SUFFIXES)})")
    sets, used, rejected, size = [], [], [], None
    for p in files:
        check_image(p, "checkerboard photograph")     # its size from its header: bounded
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        if img is None:
            rejected.append((p.name, "unreadable image"))
            continue
        wh = (img.shape[1], img.shape[0])
        if size is None:
            size = wh
        elif wh != size:
            raise ValueError(f"{p}: is {wh[0]}x{wh[1]} px, the first photo {size[0]}x{size[1]}:"
                             f" calibrate each image size (and zoom) separately")
        c = find_corners(img, pattern)
        if c is None:
            rejected.append((p.name, f"no {'x'.join(map(str, parse_pattern(pattern)))} "
                                     f"checkerboard found"))
            continue
        sets.append(c)
        used.append(p.name)
    if len(sets) < 3:
        why = "; ".join(f"{f}: {r}" for f, r in rejected)
        raise ValueError(f"{folder}: the checkerboard was found in {len(sets)} photo(s), at "
                         f"least 3 are needed ({why})")
    return calibrate_from_corners(sets, pattern, square_mm / 1000.0, size, k3=k3,
                                  tangential=tangential, files=used, rejected=rejected)


# --- synthetic checkerboards --------------------------------------------------------------

def _soft(coord, grad):
    """Box-filtered +-1 of sin(pi coord) across its zero lines [-]."""
    return np.clip(2.0 * np.sin(np.pi * coord) / (np.pi * np.maximum(grad, 1e-9)), -1, 1)


def render_checkerboard(camera: CameraModel, rotation, translation_m, pattern,
                        square_m: float, *, noise_std: float = 1.5, blur_sigma_px: float = 0.5,
                        seed: int = 0, normalized=None) -> np.ndarray:
    """A gray photograph (H, W) uint8 of a checkerboard with a white border.

    Parameters
    ----------
    camera : CameraModel   intrinsics, distortion and ``image_size_px`` (its pose is unused).
    rotation : array_like (3, 3)   board to camera frame (OpenCV camera axes).
    translation_m : array_like (3,)   board origin (first inner corner) in the camera frame.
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


# --- the site.toml entry ------------------------------------------------------------------

def camera_toml(result: IntrinsicsResult, name: str = "camera", source: str = "") -> str:
    """The ``[[camera]]`` entry of ``site.toml`` for `result` (without ``position_m``, which
    comes from the survey), with the accuracy in comments."""
    s = result.std
    k = result.distortion
    lines = [f"# Intrinsics of camera {name!r} from {len(result.files_used)} checkerboard "
             f"photographs{' in ' + source if source else ''}",
             f"# RMS reprojection error {result.rms_px:.3f} px; standard deviations: "
             f"fx {s['fx']:.2f} px, fy {s['fy']:.2f} px, cx {s['cx']:.2f} px, cy {s['cy']:.2f} px, "
             f"k1 {s['k1']:.2g}, k2 {s['k2']:.2g}",
             "# Paste into site.toml and add the surveyed position_m = [x, y, z] (runway frame)",
             "# and a first guess orientation_deg = [yaw, pitch, roll].",
             "[[camera]]",
             f"name = \"{name}\"",
             f"focal_px = [{result.fx:.3f}, {result.fy:.3f}]",
             f"principal_px = [{result.cx:.3f}, {result.cy:.3f}]",
             "distortion = [" + ", ".join(f"{v:.6g}" for v in k) + "]",
             f"image_size_px = [{result.image_size_px[0]}, {result.image_size_px[1]}]"]
    return "\n".join(lines) + "\n"


def write_camera_toml(path: str | os.PathLike, result: IntrinsicsResult, name: str = "camera",
                      source: str = "") -> Path:
    """Write :func:`camera_toml` to `path` (a file, or ``site_camera.toml`` in a folder)."""
    p = Path(path)
    if p.is_dir():
        p = p / "site_camera.toml"
    if '"' in name or "\n" in name or not name:
        raise ValueError(f"camera name must be a non-empty plain string, got {name!r}")
    return atomic_write_text(p, camera_toml(result, name, source))
