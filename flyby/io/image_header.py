"""The size of a photograph read from its header, before anything decodes it.

OpenCV decodes whatever a file declares: a PNG of 30000 x 30000 px (876 KB on disk) takes
5 GB of memory. :func:`image_size` reads the width and height from the PNG ``IHDR`` chunk
or the JPEG start-of-frame segment (a few hundred bytes, whatever the file's name), from the
text headers of Radiance HDR, PFM and PAM, and from other formats (TIFF, BMP, WebP, PNM,
Sun raster, JPEG 2000) through Pillow's lazy :func:`PIL.Image.open` when it is installed;
:func:`check_image` refuses more than :data:`MAX_IMAGE_PIXELS`.
"""

from __future__ import annotations

import os
import re
import struct
import warnings
from pathlib import Path

__all__ = ["MAX_IMAGE_PIXELS", "check_image", "image_size"]

MAX_IMAGE_PIXELS = 110_000_000
"""Largest photograph decoded [px]: the 100-Mpx sensors of the largest cameras pass, the
0.9 Gpx of a hostile PNG does not (a decoded RGB photo takes 3 bytes per pixel, and the
detection several times that)."""

_PNG = b"\x89PNG\r\n\x1a\n"
# JPEG start-of-frame markers (baseline, progressive, lossless, arithmetic): not C4 (DHT),
# C8 (JPG), CC (DAC)
_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
_STANDALONE = {0x01, *range(0xD0, 0xD9)}


def _png_size(fh) -> tuple[int, int] | None:
    head = fh.read(24)
    if len(head) < 24 or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def _jpeg_size(fh) -> tuple[int, int] | None:
    fh.seek(2)
    while True:
        if fh.read(1) != b"\xff":
            return None
        b = fh.read(1)
        while b == b"\xff":        # fill bytes before a marker
            b = fh.read(1)
        if not b:
            return None
        marker = b[0]
        if marker in _STANDALONE:
            continue
        if marker == 0xD9 or marker == 0xDA:  # end of image, or scan data without a frame
            return None
        seg = fh.read(2)
        if len(seg) < 2:
            return None
        length = struct.unpack(">H", seg)[0]
        if length < 2:
            return None
        if marker in _SOF:
            body = fh.read(5)
            if len(body) < 5:
                return None
            h, w = struct.unpack(">HH", body[1:5])
            return w, h
        fh.seek(length - 2, os.SEEK_CUR)


def _text_size(head: bytes) -> tuple[int, int] | None:
    """The size in the text headers of the formats OpenCV decodes and Pillow does not:
    Radiance HDR (``#?RADIANCE``, then ``-Y h +X w``), PFM (``PF``/``Pf``, ``w h``) and
    PAM (``P7``, ``WIDTH``, ``HEIGHT``)."""
    if head.startswith(b"#?"):
        m = re.search(rb"\n\s*\n\s*([-+])([XY])\s+(\d+)\s+([-+])([XY])\s+(\d+)", head)
        if m is None:
            return None
        a, b = int(m.group(3)), int(m.group(6))
        return (b, a) if m.group(2) == b"Y" else (a, b)
    if head[:3] in (b"PF\n", b"Pf\n", b"PF\r", b"Pf\r"):
        m = re.match(rb"P[Ff]\s+(\d+)\s+(\d+)", head)
        return None if m is None else (int(m.group(1)), int(m.group(2)))
    if head.startswith(b"P7"):
        w, h = re.search(rb"\bWIDTH\s+(\d+)", head), re.search(rb"\bHEIGHT\s+(\d+)", head)
        return None if w is None or h is None else (int(w.group(1)), int(h.group(1)))
    return None


def _pillow_size(path: Path) -> tuple[int, int] | None:
    try:
        from PIL import Image
    except ImportError:
        return None
    old = Image.MAX_IMAGE_PIXELS
    try:
        Image.MAX_IMAGE_PIXELS = None        # only the header is read here: no bomb yet
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with Image.open(path) as im:
                return tuple(int(v) for v in im.size)
    except Exception:                        # noqa: BLE001 - any unreadable header: unknown
        return None
    finally:
        Image.MAX_IMAGE_PIXELS = old


def image_size(path: str | os.PathLike) -> tuple[int, int] | None:
    """``(width, height)`` [px] of the photograph `path` from its header, or None when the
    header cannot be read (not an image, truncated, a format nothing here knows).

    Raises
    ------
    OSError
        When the file cannot be opened.
    """
    p = Path(path)
    with open(p, "rb") as fh:
        sig = fh.read(8)
        if sig == _PNG:
            fh.seek(0)
            return _png_size(fh)
        if sig[:2] == b"\xff\xd8":
            return _jpeg_size(fh)
        fh.seek(0)
        text = _text_size(fh.read(65536))
    return text if text is not None else _pillow_size(p)


def check_image(path: str | os.PathLike, what: str = "photograph",
                max_pixels: int | None = None) -> tuple[int, int] | None:
    """:func:`image_size` of `path`, refused when over `max_pixels` (default
    :data:`MAX_IMAGE_PIXELS`) or zero.

    Raises
    ------
    ValueError
        Naming the file, its size and the limit.
    """
    limit = MAX_IMAGE_PIXELS if max_pixels is None else max_pixels
    size = image_size(path)
    if size is None:
        return None
    w, h = size
    if w < 1 or h < 1:
        raise ValueError(f"{path}: {what} of {w} x {h} px (its header): no pixels")
    if w * h > limit:
        raise ValueError(f"{path}: {what} of {w} x {h} px ({w * h / 1e6:.0f} Mpx, read from "
                         f"its header) is larger than the {limit / 1e6:.0f} Mpx accepted; "
                         "it was not decoded")
    return w, h
