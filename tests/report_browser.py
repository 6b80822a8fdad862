"""Helpers of the report tests: headless Chromium and poppler's pdftoppm.

When a tool is missing the test FAILS if the environment variable ``CI`` is set (CI installs
them with ``.ci/install-browser``), and is skipped otherwise, with the message
"<tool> not installed: run .ci/install-browser".
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

__all__ = ["CHROMIUM_FLAGS", "dump_dom", "pdf_pages", "require_tool", "screenshot"]

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars",
                  "--virtual-time-budget=15000")
_CANDIDATES = {"chromium": ("/usr/bin/chromium", "chromium"),
               "pdftoppm": ("/usr/bin/pdftoppm", "pdftoppm")}


def require_tool(name: str) -> str:
    """Path of tool `name` (``chromium`` or ``pdftoppm``); fail in CI, skip locally."""
    for cand in _CANDIDATES[name]:
        path = cand if os.path.isabs(cand) and os.access(cand, os.X_OK) else shutil.which(cand)
        if path:
            return path
    msg = f"{name} not installed: run .ci/install-browser"
    if os.environ.get("CI"):
        pytest.fail(msg + " (CI is set, so the browser check must run)")
    pytest.skip(msg)


def _chromium(args: list[str], timeout: float = 90.0) -> subprocess.CompletedProcess:
    exe = require_tool("chromium")
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=timeout, check=False)


def dump_dom(html: Path) -> str:
    """The DOM of `html` after loading (and running its scripts), as Chromium serializes it."""
    r = _chromium(["--dump-dom", Path(html).resolve().as_uri()])
    if r.returncode != 0 or "<body" not in r.stdout:
        raise AssertionError(f"chromium --dump-dom failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


def screenshot(html: Path, png: Path, size: tuple[int, int] = (1000, 1300)) -> Path:
    """Screenshot of the top of `html` into `png`."""
    png = Path(png).resolve()
    r = _chromium([f"--screenshot={png}", f"--window-size={size[0]},{size[1]}",
                   Path(html).resolve().as_uri()])
    if not png.is_file():
        raise AssertionError(f"chromium --screenshot wrote nothing ({r.returncode}): "
                             f"{r.stderr[-2000:]}")
    return png


def pdf_pages(pdf: Path, out_dir: Path, dpi: int = 30) -> list[np.ndarray]:
    """Every page of `pdf` rendered by pdftoppm, as grey-level arrays (0-255)."""
    import matplotlib.image as mpimg

    exe = require_tool("pdftoppm")
    out_dir.mkdir(parents=True, exist_ok=True)
    r = subprocess.run([exe, "-r", str(dpi), "-png", str(pdf), str(out_dir / "page")],
                       capture_output=True, text=True, timeout=120, check=False)
    if r.returncode != 0:
        raise AssertionError(f"pdftoppm failed ({r.returncode}): {r.stderr[-2000:]}")
    pages = []
    for p in sorted(out_dir.glob("page-*.png")):
        img = mpimg.imread(p)
        pages.append(255.0 * (img[..., :3].mean(axis=-1) if img.ndim == 3 else img))
    return pages
