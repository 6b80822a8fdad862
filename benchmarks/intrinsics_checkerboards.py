"""`flyby intrinsics` on many sets of rendered checkerboards of a camera with known truth.

Each set is ``--boards`` photographs of a 9x6 board of 40 mm squares in random poses
(``flyby.simulation.checkerboard.random_board_poses`` with seed ``first_seed + k``), rendered
at 960 x 720 px through the camera of ``tests/test_intrinsics.py`` (fx 1120, fy 1122.5,
cx 483.4, cy 357.9 px, k1 -0.12, k2 0.05) and calibrated as the command does
(``photogrammetry.intrinsics_io.calibrate_folder``). Prints the largest error of fx, fy, cx,
cy and k1 over the sets, and the RMS and largest |z| of z = (estimate - truth) / std (the
stated std honest: RMS z near 1). Times are CPU (time.process_time, this process).

Run: ``.venv/bin/python benchmarks/intrinsics_checkerboards.py --sets 12 --boards 12``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from flyby.photogrammetry.intrinsics_io import calibrate_folder
from flyby.physics.camera import CameraModel
from flyby.simulation.checkerboard import random_board_poses, render_checkerboard

TRUE = CameraModel([0, 0, 0], [0, 0, 0], 1120.0, 1122.5, 483.4, 357.9,
                   [-0.12, 0.05, 4e-4, -3e-4, 0.0], (960, 720), "checker")
PATTERN, SQUARE = "9x6", 0.04
NAMES = ("fx", "fy", "cx", "cy", "k1")


def one_set(seed: int, boards: int, normalized: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Errors and z of fx, fy, cx, cy, k1 of one set of `boards` rendered photographs."""
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        poses = random_board_poses(TRUE, PATTERN, SQUARE, boards, np.random.default_rng(seed))
        for k, (r, t) in enumerate(poses):
            img = render_checkerboard(TRUE, (r, t), PATTERN, SQUARE, seed=k, normalized=normalized)
            cv2.imwrite(str(d / f"board_{k:02d}.png"), img)
        res = calibrate_folder(d, PATTERN, SQUARE * 1000)
    true = dict(fx=TRUE.fx, fy=TRUE.fy, cx=TRUE.cx, cy=TRUE.cy, k1=TRUE.distortion[0])
    est = dict(fx=res.fx, fy=res.fy, cx=res.cx, cy=res.cy, k1=res.distortion[0])
    err = np.array([est[n] - true[n] for n in NAMES])
    return err, err / np.array([res.std[n] for n in NAMES])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=12)
    ap.add_argument("--boards", type=int, default=12, help="photographs per set")
    ap.add_argument("--first-seed", type=int, default=0)
    a = ap.parse_args(argv)
    uu, vv = np.meshgrid(np.arange(960.0), np.arange(720.0))
    normalized = TRUE.pixel_to_normalized(np.stack([uu, vv], -1))
    t0 = time.process_time()
    runs = [one_set(a.first_seed + k, a.boards, normalized) for k in range(a.sets)]
    err = np.array([r[0] for r in runs])
    z = np.array([r[1] for r in runs])
    print(f"{a.sets} sets of {a.boards} boards (seeds {a.first_seed}-"
          f"{a.first_seed + a.sets - 1}), {time.process_time() - t0:.1f} s CPU\n")
    print("| | " + " | ".join(NAMES) + " |")
    print("|---" * (len(NAMES) + 1) + "|")
    print("| largest error | " + " | ".join(
        f"{e:.4f}" if n == "k1" else f"{e:.2f} px" for n, e in
        zip(NAMES, np.max(np.abs(err), axis=0), strict=True)) + " |")
    print("| RMS z (max \\|z\\|) | " + " | ".join(
        f"{r:.2f} ({m:.1f})" for r, m in zip(np.sqrt(np.mean(z ** 2, axis=0)),
                                            np.max(np.abs(z), axis=0), strict=True)) + " |")


if __name__ == "__main__":
    main()
