"""The tower-flyby site: ``site.toml`` (runway, atmosphere, aircraft, cameras, lights) and
``photos.csv`` (which photograph, which camera, when).

``site.toml`` (runway frame: x along the centreline, y to the left, z up, origin abeam the
tower on the runway surface)::

    [runway]
    elevation_m = 83.0
    [atmosphere]
    qnh_hpa = 1012.0
    t0_degc = 18.0
    # optional: a barometer at the tower, tower_pressure_hpa at tower_elevation_m above MSL
    [aircraft]
    fuselage_length_m = 20.6
    fuselage_diameter_m = 2.8
    reference_station_m = 6.0
    radio_antenna_m = [-4.0, 0.0, 1.2]  # optional: radio altimeter antenna from the
                                        # reference point, body axes (x fwd, y right, z down)
    static_port_m = [2.4, 0.0, 0.1]     # optional: basic static ports (pst) and the
    noseboom_static_m = [8.0, 0.0, 0.0] # noseboom static (pst_nb), from the reference point
    [[camera]]
    name = "east"
    position_m = [0.0, -152.0, 31.0]
    focal_px = 6200.0                 # or [fx, fy]
    principal_px = [2736.0, 1824.0]   # optional with image_size_px: the image centre
    distortion = [0, 0, 0, 0, 0]      # optional, OpenCV k1 k2 p1 p2 k3 (4 values: k3 = 0)
    orientation_deg = [90, 2, 0]      # optional first guess (yaw, pitch, roll)
    image_size_px = [5472, 3648]      # optional [width, height]
    [[light]]
    name = "L01"
    position_m = [-150.0, 22.5, 0.3]

At least one camera and two lights (the fewest that fix a camera's orientation when its
projection centre is known); names of cameras and of lights are unique.

``photos.csv`` has the columns ``file,camera,time`` (more columns are ignored); ``time`` is
in seconds on the flight-data clock. A photo listed but absent is not an error here: the
processing reports it with a status.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flyby.io.atomic import atomic_write_text
from flyby.io.file_names import inside_folder
from flyby.io.image_header import MAX_IMAGE_PIXELS
from flyby.io.input_limits import brief, csv_rows, read_text_file
from flyby.io.tomlfile import (
    POSITIVE,
    NumberRange,
    check_file,
    check_keys,
    dumps_toml,
    get_float,
    get_list,
    get_str,
    get_table,
    get_tables,
    get_vec,
    get_vec3,
    load_toml,
)

__all__ = [
    "Camera",
    "Light",
    "PhotoRecord",
    "Site",
    "PHOTOS_FILE",
    "SITE_FILE",
    "read_photos",
    "read_site",
    "site_from_dict",
    "site_to_dict",
    "write_photos",
    "write_site",
]

SITE_FILE = "site.toml"
PHOTOS_FILE = "photos.csv"


@dataclass(frozen=True, eq=False)
class Camera:
    """A tower camera: projection centre, OpenCV intrinsics and distortion.

    Attributes
    ----------
    name : str
    position_m : ndarray, shape (3,)
        Projection centre in the runway frame [m].
    fx, fy, cx, cy : float
        Focal lengths and principal point [px]; pixel (0, 0) is the centre of the top-left
        pixel, u to the right, v down.
    distortion : ndarray, shape (5,)
        OpenCV k1, k2, p1, p2, k3 [-].
    orientation_deg : ndarray, shape (3,), or None
        First guess of yaw, pitch, roll of the optical axis [deg].
    image_size_px : tuple of int (width, height), or None
    """

    name: str
    position_m: NDArray[np.float64]
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: NDArray[np.float64] = field(default_factory=lambda: np.zeros(5))
    orientation_deg: NDArray[np.float64] | None = None
    image_size_px: tuple[int, int] | None = None

    @property
    def camera_matrix(self) -> NDArray[np.float64]:
        """The 3 x 3 intrinsic matrix K [px]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class Light:
    """A runway light: `name` and `position_m`, shape (3,), in the runway frame [m]."""

    name: str
    position_m: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Site:
    """The validated content of ``site.toml``.

    Attributes
    ----------
    path : Path or None
    runway_elevation_m : float
        Runway surface above mean sea level [m].
    qnh_hpa, t0_degc : float
        Sea-level pressure [hPa] and temperature [degC] at the time of the flybys (Eq. 1).
    fuselage_length_m, fuselage_diameter_m, reference_station_m : float
        Aircraft size [m]; the reported point is on the fuselage axis this far aft of the nose.
    cameras : tuple of Camera
    lights : tuple of Light
    tower_pressure_hpa, tower_elevation_m : float or None
        A tower barometer's reading [hPa] and its height above mean sea level [m], if given.
    radio_antenna_m : ndarray, shape (3,), or None
        Radio altimeter antenna relative to the reference point, body axes [m], if given.
    static_port_m, noseboom_static_m : ndarray, shape (3,), or None
        The basic system's static ports and the noseboom's static orifices relative to the
        reference point, body axes [m], if given: the static analysis then compares each
        source with the free-stream pressure at its own height (pitch and roll from the log).
    """

    path: Path | None
    runway_elevation_m: float
    qnh_hpa: float
    t0_degc: float
    fuselage_length_m: float
    fuselage_diameter_m: float
    reference_station_m: float
    cameras: tuple[Camera, ...]
    lights: tuple[Light, ...]
    tower_pressure_hpa: float | None = None
    tower_elevation_m: float | None = None
    radio_antenna_m: NDArray[np.float64] | None = None
    static_port_m: NDArray[np.float64] | None = None
    noseboom_static_m: NDArray[np.float64] | None = None

    @property
    def qnh_pa(self) -> float:
        """QNH [Pa]."""
        return self.qnh_hpa * 100.0

    @property
    def t0_k(self) -> float:
        """Sea-level temperature [K]."""
        return self.t0_degc + 273.15

    @property
    def camera_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.cameras)

    @property
    def light_names(self) -> tuple[str, ...]:
        return tuple(lt.name for lt in self.lights)

    @property
    def light_positions(self) -> NDArray[np.float64]:
        """Light positions, shape (n, 3), runway frame [m]."""
        return np.array([lt.position_m for lt in self.lights], dtype=np.float64).reshape(-1, 3)

    def camera(self, name: str) -> Camera:
        """The camera called `name` (ValueError listing the cameras if there is none)."""
        for c in self.cameras:
            if c.name == name:
                return c
        raise ValueError(f"{self.path or 'site'}: no camera {name!r}; cameras: "
                         f"{', '.join(self.camera_names)}")


_TOP = ("runway", "atmosphere", "aircraft", "camera", "light")
_CAMERA_KEYS = ("name", "position_m", "focal_px", "principal_px", "distortion",
                "orientation_deg", "image_size_px")


def _in_folder(path: str | os.PathLike, name: str) -> Path:
    """`path` itself, or `path`/`name` if it is a folder (or has no suffix: a folder to be)."""
    p = Path(path)
    return p / name if p.is_dir() or not p.suffix else p


#: Bounds of what a site file can hold: a camera or light within 100 km of the runway
#: origin [m], a point of the aircraft within 100 m of its reference point [m], a focal
#: length of 1 to 1e6 px, a distortion coefficient up to 1000 in magnitude.
MAX_SITE_M, MAX_AIRCRAFT_M, FOCAL_PX, MAX_DISTORTION = 1e5, 100.0, (1.0, 1e6), 1e3


def _within(v, lim: float, what: str, label: str, path) -> Any:
    if v is not None and np.any(np.abs(v) > lim):
        raise ValueError(f"{path}: {label}: {what} {brief(np.asarray(v).tolist())} is beyond "
                         f"{lim:g} in magnitude: not a value of a tower flyby site")
    return v


def _camera(c: dict[str, Any], i: int, path: Path) -> Camera:
    label = f"[[camera]] {i}" + (f" ({c['name']!r})" if isinstance(c.get("name"), str) else "")
    check_keys(c, _CAMERA_KEYS, label, path)
    name = get_str(c, "name", label, path)
    pos = _within(get_vec3(c, "position_m", label, path), MAX_SITE_M, "position_m", label, path)
    f = c.get("focal_px")
    if (isinstance(f, (int, float)) and not isinstance(f, bool)) and math.isfinite(f) and f > 0:
        fx = fy = float(f)
    else:
        fxy = get_vec(c, "focal_px", label, path, length=(1, 2),
                      expected="a positive number or [fx, fy]")
        if (fxy <= 0).any():
            raise ValueError(f"{path}: {label}: focal_px must be a positive number or [fx, fy], "
                             f"got {f!r}")
        fx, fy = float(fxy[0]), float(fxy[-1])
    if not (FOCAL_PX[0] <= fx <= FOCAL_PX[1] and FOCAL_PX[0] <= fy <= FOCAL_PX[1]):
        raise ValueError(f"{path}: {label}: focal_px must be {FOCAL_PX[0]:g} to "
                         f"{FOCAL_PX[1]:g} px (the focal length over the pixel pitch), got "
                         f"{brief(f)}")
    size = None
    if "image_size_px" in c:
        wh = get_list(c, "image_size_px", label, path, of=int, length=2)
        if min(wh) < 1 or wh[0] * wh[1] > MAX_IMAGE_PIXELS:
            raise ValueError(f"{path}: {label}: image_size_px must be [width, height] in "
                             f"pixels, at most {MAX_IMAGE_PIXELS / 1e6:g} Mpx, got {wh!r}")
        size = (int(wh[0]), int(wh[1]))
    if "principal_px" in c or size is None:
        cx, cy = get_vec(c, "principal_px", label, path, length=2, expected="[cx, cy]")
    else:
        cx, cy = (size[0] - 1) / 2.0, (size[1] - 1) / 2.0
    if size is not None and not (0 <= cx <= size[0] - 1 and 0 <= cy <= size[1] - 1):
        raise ValueError(f"{path}: {label}: principal_px [{cx:g}, {cy:g}] lies outside the "
                         f"image of {size[0]} x {size[1]} px")
    dist = get_vec(c, "distortion", label, path, np.zeros(5), length=(4, 5),
                   expected="[k1, k2, p1, p2, k3] (4 or 5 numbers)")
    dist = np.concatenate([_within(dist, MAX_DISTORTION, "distortion", label, path),
                           np.zeros(5 - dist.size)])
    orient = get_vec(c, "orientation_deg", label, path, None, length=3,
                     expected="[yaw, pitch, roll] in degrees")
    return Camera(name, pos, fx, fy, float(cx), float(cy), dist, orient, size)


def _unique(names: Iterable[str], what: str, path: Path) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ValueError(f"{path}: {what} name {n!r} is used twice; names must be unique")
        seen.add(n)


def read_site(path_or_dir: str | os.PathLike) -> Site:
    """Read and validate ``site.toml`` (a file, or a folder holding it).

    Raises
    ------
    MissingFileError
        If the file is not there.
    ValueError
        Naming the file, the table and the key of any wrong or missing value.
    """
    path = _in_folder(path_or_dir, SITE_FILE)
    return site_from_dict(load_toml(path), path)


def site_from_dict(doc: dict[str, Any], path: str | os.PathLike | None = None) -> Site:
    """Validate a ``site.toml`` document already parsed into a dict (as :func:`read_site`).

    `path` names the document in messages (and becomes ``Site.path``); without it the
    messages say "site document". Used by the simulator, which builds the site in memory.
    """
    where = path if path is not None else "site document"
    check_keys(doc, _TOP, "top level", where)
    for key in ("runway", "atmosphere", "aircraft"):
        if key not in doc:
            raise ValueError(f"{where}: the [{key}] table is required")
    rw = get_table(doc, "runway", "", where)
    check_keys(rw, ("elevation_m",), "[runway]", where)
    elev = get_float(rw, "elevation_m", "[runway]", where, within=NumberRange(-500.0, 6000.0))
    atm = get_table(doc, "atmosphere", "", where)
    check_keys(atm, ("qnh_hpa", "t0_degc", "tower_pressure_hpa", "tower_elevation_m"),
               "[atmosphere]", where)
    hpa = "a pressure in hPa in [850, 1100] (not Pa, not inHg)"
    qnh = get_float(atm, "qnh_hpa", "[atmosphere]", where,
                    within=NumberRange(850.0, 1100.0, expected=hpa))
    t0 = get_float(atm, "t0_degc", "[atmosphere]", where, within=NumberRange(
        -60.0, 60.0, expected="a temperature in degC in [-60, 60]"))
    p_tower = get_float(atm, "tower_pressure_hpa", "[atmosphere]", where, None,
                        within=NumberRange(500.0, 1100.0,
                                           expected="a pressure in hPa in [500, 1100]"))
    h_tower = get_float(atm, "tower_elevation_m", "[atmosphere]", where, None,
                        within=NumberRange(-500.0, 6000.0))
    if (p_tower is None) != (h_tower is None):
        raise ValueError(f"{where}: [atmosphere]: tower_pressure_hpa and tower_elevation_m go "
                         f"together; give both or neither")
    ac = get_table(doc, "aircraft", "", where)
    check_keys(ac, ("fuselage_length_m", "fuselage_diameter_m", "reference_station_m",
                    "radio_antenna_m", "static_port_m", "noseboom_static_m"), "[aircraft]", where)
    length = get_float(ac, "fuselage_length_m", "[aircraft]", where, within=POSITIVE)
    diam = get_float(ac, "fuselage_diameter_m", "[aircraft]", where, within=POSITIVE)
    if length > 150.0 or diam > length / 2:
        raise ValueError(f"{where}: [aircraft]: a fuselage {length:g} m long and {diam:g} m in "
                         "diameter is not an aircraft's (at most 150 m, and at most half as "
                         "thick as long)")
    station = get_float(ac, "reference_station_m", "[aircraft]", where, within=NumberRange(
        0.0, length, expected=f"a distance aft of the nose within the fuselage [0, {length:g}]"))
    antenna, port, nb_port = (_within(get_vec3(ac, k, "[aircraft]", where, None),
                                      MAX_AIRCRAFT_M, k, "[aircraft]", where)
                              for k in ("radio_antenna_m", "static_port_m",
                                        "noseboom_static_m"))
    cams = tuple(_camera(c, i + 1, where) for i, c in enumerate(get_tables(doc, "camera", where)))
    lights = []
    for i, lt in enumerate(get_tables(doc, "light", where)):
        label = f"[[light]] {i + 1}"
        check_keys(lt, ("name", "position_m"), label, where)
        lights.append(Light(get_str(lt, "name", label, where),
                            _within(get_vec3(lt, "position_m", label, where), MAX_SITE_M,
                                    "position_m", label, where)))
    if not cams:
        raise ValueError(f"{where}: no [[camera]] defined; at least one is needed")
    if len(lights) < 2:
        raise ValueError(f"{where}: {len(lights)} [[light]] defined; at least 2 are needed "
                         f"to orient a camera")
    _unique((c.name for c in cams), "camera", where)
    _unique((lt.name for lt in lights), "light", where)
    return Site(None if path is None else Path(path), elev, qnh, t0, length, diam, station,
                cams, tuple(lights), p_tower, h_tower, antenna, port, nb_port)


def site_to_dict(site: Site) -> dict[str, Any]:
    """The ``site.toml`` document of `site` (inverse of :func:`read_site`)."""
    atm: dict[str, Any] = {"qnh_hpa": site.qnh_hpa, "t0_degc": site.t0_degc,
                           "tower_pressure_hpa": site.tower_pressure_hpa,
                           "tower_elevation_m": site.tower_elevation_m}
    cams = []
    for c in site.cameras:
        cams.append({"name": c.name, "position_m": c.position_m,
                     "focal_px": c.fx if c.fx == c.fy else [c.fx, c.fy],
                     "principal_px": [c.cx, c.cy], "distortion": c.distortion,
                     "orientation_deg": c.orientation_deg,
                     "image_size_px": None if c.image_size_px is None else list(c.image_size_px)})
    return {"runway": {"elevation_m": site.runway_elevation_m}, "atmosphere": atm,
            "aircraft": {"fuselage_length_m": site.fuselage_length_m,
                         "fuselage_diameter_m": site.fuselage_diameter_m,
                         "reference_station_m": site.reference_station_m,
                         "radio_antenna_m": site.radio_antenna_m,
                         "static_port_m": site.static_port_m,
                         "noseboom_static_m": site.noseboom_static_m},
            "camera": cams,
            "light": [{"name": lt.name, "position_m": lt.position_m} for lt in site.lights]}


def write_site(path: str | os.PathLike, site: Site) -> Path:
    """Write `site` as ``site.toml`` (to `path`, or into it if it is a folder), atomically."""
    return atomic_write_text(_in_folder(path, SITE_FILE), dumps_toml(site_to_dict(site)))


# ------------------------------------------------------------------------------ photos

@dataclass(frozen=True)
class PhotoRecord:
    """One row of ``photos.csv``: the photo `file` (relative to the folder), the `camera`
    that took it and its `time` on the flight-data clock [s]."""

    file: str
    camera: str
    time: float

    def resolve(self, folder: str | os.PathLike) -> Path:
        """The photo's path inside `folder` (refused if absolute or outside it)."""
        return inside_folder(folder, self.file, f"{PHOTOS_FILE}: file")


def read_photos(path_or_dir: str | os.PathLike, site: Site | None = None) -> list[PhotoRecord]:
    """Read ``photos.csv`` (a file, or a folder holding it).

    Parameters
    ----------
    path_or_dir : path-like
    site : Site, optional
        If given, every camera named must be one of its cameras.

    Raises
    ------
    MissingFileError, ValueError
        Naming the file and line: missing columns, empty cells, non-numeric times,
        a file listed twice, an unknown camera, no rows.
    """
    path = _in_folder(path_or_dir, PHOTOS_FILE)
    check_file(path, "photo list")
    text = read_text_file(path, "photo list")
    rows = [(i, r) for i, r in csv_rows(text, path)
            if any(r) and not r[0].startswith("#")]
    if not rows:
        raise ValueError(f"{path}: is empty; expected the header file,camera,time")
    header = [c.strip() for c in rows[0][1]]
    missing = [k for k in ("file", "camera", "time") if k not in header]
    if missing:
        raise ValueError(f"{path}: line {rows[0][0]}: the header lacks column(s) "
                         f"{', '.join(missing)}; expected file,camera,time (got "
                         f"{brief(','.join(header))})")
    idx = {k: header.index(k) for k in ("file", "camera", "time")}
    out: list[PhotoRecord] = []
    first_line: dict[str, int] = {}
    for line, r in rows[1:]:
        cells = [c.strip() for c in r]
        if len(cells) != len(header):
            raise ValueError(f"{path}: line {line}: has {len(cells)} fields, the header "
                             f"{len(header)}")
        file, cam, tstr = (cells[idx[k]] for k in ("file", "camera", "time"))
        for k, v in (("file", file), ("camera", cam), ("time", tstr)):
            if not v:
                raise ValueError(f"{path}: line {line}: empty {k}")
        try:
            t = float(tstr)
        except ValueError:
            raise ValueError(f"{path}: line {line}: time must be a number of seconds, got "
                             f"{tstr!r}") from None
        if not math.isfinite(t):
            raise ValueError(f"{path}: line {line}: time must be finite, got {tstr!r}")
        inside_folder(path.parent, file, f"{path}: line {line}: file")
        if file in first_line:
            raise ValueError(f"{path}: line {line}: photo {file!r} is listed twice (first at "
                             f"line {first_line[file]})")
        if site is not None and cam not in site.camera_names:
            raise ValueError(f"{path}: line {line}: camera {cam!r} is not in the site's cameras "
                             f"({', '.join(site.camera_names)})")
        first_line[file] = line
        out.append(PhotoRecord(file, cam, t))
    if not out:
        raise ValueError(f"{path}: lists no photographs")
    return out


def write_photos(path: str | os.PathLike, records: Iterable[PhotoRecord]) -> Path:
    """Write ``photos.csv`` (to `path`, or into it if it is a folder), atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["file", "camera", "time"])
    for rec in records:
        w.writerow([rec.file, rec.camera, repr(float(rec.time))])
    return atomic_write_text(_in_folder(path, PHOTOS_FILE), buf.getvalue())

