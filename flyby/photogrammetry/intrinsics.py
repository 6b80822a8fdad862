"""Camera intrinsics and lens distortion from photographs of a checkerboard (OpenCV).

The tower camera is calibrated on the ground: a flat checkerboard of known square size is
photographed a dozen times at different tilts and positions covering the whole frame (with
the focus and zoom of the flybys). In each photo the inner corners are found
(``cv2.findChessboardCorners``) and refined to sub-pixel (``cv2.cornerSubPix``); Zhang's
method (``cv2.calibrateCameraExtended``) then gives the focal lengths, the principal point
and the distortion (OpenCV's k1 k2 p1 p2 k3, k3 held at 0 unless asked for) with their
standard deviations and the reprojection error. The result is the ``[[camera]]`` entry of
``site.toml`` (:func:`camera_toml`), to which the surveyed ``position_m`` is added.

Here the estimator on arrays (corners found, Zhang's method); the photographs read and the
``site.toml`` entry written in :mod:`flyby.photogrammetry.intrinsics_io`; synthetic checkerboard
photographs of known truth in :mod:`flyby.simulation.checkerboard`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["IntrinsicsResult", "parse_pattern", "board_points", "find_corners",
           "calibrate_from_corners"]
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
