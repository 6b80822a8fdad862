"""The picks file: manual image points of the tower photographs, ``picks.json`` beside them.

Written by the point picker (``flyby pick``), read by ``flyby process``, where a photo's
picks take precedence over what the automatic detection found in it: a picked nose, tail or
reference point replaces the detected one, picked lights replace (or add to) the matched
ones. A photo without picks is measured automatically. The file is JSON, written
atomically (a crash while saving leaves the previous file)::

    {
      "format": "flyby picks",
      "version": 1,
      "photos": {
        "pass01_east.jpg": {
          "nose_px": [812.4, 431.0],
          "tail_px": [655.1, 447.9],
          "reference_px": [765.0, 436.2],
          "lights": {"N05": [402.7, 701.3], "S07": [1190.2, 655.8]},
          "pick_std_px": 0.5,
          "picked_by": "jdoe",
          "picked_at": "2024-05-03T09:41:12+00:00"
        }
      }
    }

Keys of a photo (all optional; the photo name is its ``file`` in ``photos.csv``):

* ``nose_px``, ``tail_px`` -- the fuselage tips (nose tip, tail-cone tip) [px];
* ``reference_px`` -- the reference point (``reference_station_m`` aft of the nose on the
  fuselage axis) [px];
* ``lights`` -- surveyed light name (``[[light]]`` of ``site.toml``) to its image [px];
* ``pick_std_px`` -- standard deviation of a pick per image axis [px] (default
  :data:`PICK_STD_PX`), used for the height uncertainty;
* ``picked_by``, ``picked_at`` -- who picked, and when (ISO 8601), for the record.

Pixels are ``[u, v]``: u to the right (column), v down (row), (0, 0) the centre of the
top-left pixel, as everywhere in ``flyby``. The type of a photo's picks,
:class:`~flyby.photogrammetry.pick_points.PhotoPicks`, is
:mod:`flyby.photogrammetry.pick_points`' (the measurement uses it; no files there) and
importable from here too.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from flyby.io.atomic import read_json, write_json
from flyby.io.file_names import inside_folder
from flyby.io.image_header import image_size
from flyby.io.input_limits import brief
from flyby.io.tomlfile import did_you_mean
from flyby.photogrammetry.pick_points import PICK_STD_PX, POINT_KINDS, PhotoPicks, pixel_point

__all__ = ["EDGE_PX", "MAX_PICK_PX", "PICKS_FILE", "check_picks", "PICK_STD_PX", "POINT_KINDS",
           "PhotoPicks", "picks_path", "read_picks", "write_picks", "picks_document", "now_iso"]

PICKS_FILE = "picks.json"
_FORMAT, _VERSION = "flyby picks", 1
_PHOTO_KEYS = ("nose_px", "tail_px", "reference_px", "lights", "pick_std_px", "picked_by",
               "picked_at")


def now_iso() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def picks_path(photo_dir: str | os.PathLike) -> Path:
    """``picks.json`` in `photo_dir` (or `photo_dir` itself if it names a ``.json`` file)."""
    p = Path(photo_dir)
    return p if p.suffix.lower() == ".json" else p / PICKS_FILE


def _photo(name: str, entry: Any, path: Path, light_names: set[str] | None) -> PhotoPicks:
    where = f"{path}: photo {brief(name)}"
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: must be an object of picks, got {brief(entry)}")
    for key in entry:
        if key not in _PHOTO_KEYS:
            raise ValueError(f"{where}: unknown key {key!r}{did_you_mean(key, _PHOTO_KEYS)} "
                             f"(allowed: {', '.join(_PHOTO_KEYS)})")
    pts = {k: pixel_point(entry[f"{k}_px"], f"{where}: {k}_px") for k in POINT_KINDS
           if f"{k}_px" in entry}
    lights = entry.get("lights", {})
    if not isinstance(lights, dict):
        raise ValueError(f"{where}: lights must be an object {{name: [u, v]}}, got {brief(lights)}")
    for lname in lights:
        if light_names is not None and lname not in light_names:
            raise ValueError(f"{where}: light {lname!r} is not a [[light]] of the site"
                             f"{did_you_mean(lname, light_names)}")
    uvs = {k: pixel_point(v, f"{where}: light {k!r}") for k, v in lights.items()}
    std = entry.get("pick_std_px", PICK_STD_PX)
    if isinstance(std, bool) or not isinstance(std, (int, float)) or not 0 < std <= 100:
        raise ValueError(f"{where}: pick_std_px must be a pixel standard deviation in "
                         f"(0, 100], got {brief(std)}")
    for key in ("picked_by", "picked_at"):
        if not isinstance(entry.get(key, ""), str):
            raise ValueError(f"{where}: {key} must be a string, got {brief(entry[key])}")
    return PhotoPicks(name, **{f"{k}_px": v for k, v in pts.items()}, lights=uvs,
                      pick_std_px=std, picked_by=entry.get("picked_by", ""),
                      picked_at=entry.get("picked_at", ""))


#: No photograph is this wide or high [px]: a pick beyond is refused even without the photo.
MAX_PICK_PX = 100_000.0
#: A pick may lie this far outside the photo's pixel centres [px] (a click on the border).
EDGE_PX = 1.0


def _points(p: PhotoPicks) -> list[tuple[str, np.ndarray]]:
    pts = [(f"{k}_px", p.point(k)) for k in POINT_KINDS if p.point(k) is not None]
    return pts + [(f"light {k!r}", uv) for k, uv in sorted(p.lights.items())]


def check_picks(p: PhotoPicks, where: str, image_size: tuple[int, int] | None = None) -> None:
    """Refuse picks that cannot be points of the photograph, naming `where` and the point.

    * every point within :data:`MAX_PICK_PX`, and inside the photo (within
      :data:`EDGE_PX` of its pixel centres) when its `image_size` (width, height) is known;
    * nose and tail apart (2 px at least);
    * the reference point, on the fuselage axis between nose and tail, near the segment
      joining their images (a 3D segment's image is the segment of its ends' images): off
      it by at most 5 px + 3 pick_std + 5 % of its length, and within 15 % beyond its ends.

    Raises
    ------
    ValueError
    """
    for name, uv in _points(p):
        if np.any(np.abs(uv) > MAX_PICK_PX):
            raise ValueError(f"{where}: {name} [{uv[0]:g}, {uv[1]:g}] is not a pixel of any "
                             f"photograph (beyond {MAX_PICK_PX:g} px)")
        if image_size is not None:
            w, h = image_size
            if not (-0.5 - EDGE_PX <= uv[0] <= w - 0.5 + EDGE_PX
                    and -0.5 - EDGE_PX <= uv[1] <= h - 0.5 + EDGE_PX):
                raise ValueError(f"{where}: {name} [{uv[0]:g}, {uv[1]:g}] lies outside the "
                                 f"photograph ({w} x {h} px); pick it again")
    nose, tail, ref = p.nose_px, p.tail_px, p.reference_px
    if nose is not None and tail is not None:
        axis = tail - nose
        length = float(np.hypot(*axis))
        if length < 2.0:
            raise ValueError(f"{where}: nose_px and tail_px are {length:.2g} px apart, the same "
                             "point; pick the two tips of the fuselage")
        if ref is not None:
            d = ref - nose
            along = float(d @ axis) / length**2
            off = abs(float(d[0] * axis[1] - d[1] * axis[0])) / length
            tol = 5.0 + 3.0 * p.pick_std_px + 0.05 * length
            if off > tol or not -0.15 <= along <= 1.15:
                raise ValueError(
                    f"{where}: reference_px [{ref[0]:g}, {ref[1]:g}] is not on the fuselage "
                    f"between nose_px and tail_px ({off:.0f} px off their line, at "
                    f"{along:.2f} of the way from nose to tail); pick it again")


def _photo_size(folder: Path, name: str) -> tuple[int, int] | None:
    photo = inside_folder(folder, name, f"{folder / PICKS_FILE}: photo")
    if not photo.is_file():
        return None
    try:
        return image_size(photo)
    except OSError:
        return None


def read_picks(photo_dir: str | os.PathLike, *, light_names: Iterable[str] | None = None,
               photo_files: Iterable[str] | None = None) -> dict[str, PhotoPicks]:
    """Read and validate the picks file of `photo_dir` (none there: no picks, ``{}``).

    Parameters
    ----------
    photo_dir : path-like
        The photo folder, or the picks file itself.
    light_names : iterable of str, optional
        The site's lights; a pick of another light is an error.
    photo_files : iterable of str, optional
        The photos of ``photos.csv``; picks of another photo are an error.

    Returns
    -------
    dict of str to PhotoPicks
        By photo file name; photos whose entry holds no point are left out.

    Raises
    ------
    ValueError
        Naming the file, the photo and the key: malformed JSON (with line and column), a
        wrong format or version, unknown keys, pixels that are not two finite numbers, an
        unknown light or photo, a bad ``pick_std_px``; points that cannot be the photo's
        (outside it, read from its header; nose on the tail; the reference point off the
        fuselage: :func:`check_picks`).
    """
    path = picks_path(photo_dir)
    if not path.exists():
        return {}
    if path.is_dir():
        raise IsADirectoryError(f"picks file {path} is a folder, not a file")
    doc = read_json(path, "picks file")
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: must be a JSON object with \"format\", \"version\" and "
                         f"\"photos\", got {type(doc).__name__}")
    if doc.get("format") != _FORMAT:
        raise ValueError(f"{path}: format must be {_FORMAT!r}, got {brief(doc.get('format'))}")
    if doc.get("version") != _VERSION:
        raise ValueError(f"{path}: version {brief(doc.get('version'))} is not supported "
                         f"(this flyby reads version {_VERSION})")
    extra = set(doc) - {"format", "version", "photos"}
    if extra:
        raise ValueError(f"{path}: unknown key {sorted(extra)[0]!r} (allowed: format, "
                         f"version, photos)")
    photos = doc.get("photos", {})
    if not isinstance(photos, dict):
        raise ValueError(f"{path}: photos must be an object {{file: picks}}, got {brief(photos)}")
    names = None if light_names is None else set(light_names)
    files = None if photo_files is None else set(photo_files)
    out = {}
    for name, entry in photos.items():
        if files is not None and name not in files:
            raise ValueError(f"{path}: photo {brief(name)} is not listed in photos.csv"
                             f"{did_you_mean(name, files)}; list it there or remove its "
                             f"picks")
        p = _photo(name, entry, path, names)
        if not p.empty:
            check_picks(p, f"{path}: photo {brief(name)}", _photo_size(path.parent, name))
            out[name] = p
    return out


def picks_document(picks: Mapping[str, PhotoPicks]) -> dict[str, Any]:
    """The JSON document of `picks` (photos without points left out, sorted by name)."""
    for name, p in picks.items():
        if not isinstance(p, PhotoPicks) or p.file != name:
            raise ValueError(f"picks[{name!r}] must be the PhotoPicks of {name!r}, got {p!r}")
    return {"format": _FORMAT, "version": _VERSION,
            "photos": {n: picks[n].to_dict() for n in sorted(picks) if not picks[n].empty}}


def write_picks(photo_dir: str | os.PathLike, picks: Mapping[str, PhotoPicks]) -> Path:
    """Write `picks` as the picks file of `photo_dir`, atomically; returns its path."""
    return write_json(picks_path(photo_dir), picks_document(picks))
