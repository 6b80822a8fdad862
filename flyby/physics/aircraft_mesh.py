"""Triangle mesh of a twin-jet transport, for rendering synthetic tower photographs.

The layout is that of a small jet transport with two engines on the rear fuselage and a
T-tail (Fokker F28 / DC-9 style; the VFW 614 has its engines over the wing, which matters
little for photogrammetry): a fuselage of revolution (rounded nose, cylinder, tail cone
ending on the axis), swept low wings with dihedral, a swept fin with the stabilizer on top,
two nacelles on short pylons. Everything scales with the fuselage length and diameter.

Body axes (as everywhere in the project): x forward, y right, z down. The mesh origin is the
**reference point**: on the fuselage axis, ``reference_station_m`` aft of the nose tip. So
the nose tip is at ``(reference_station_m, 0, 0)`` and the tail tip (the aft end of the tail
cone, also on the axis) at ``(reference_station_m - fuselage_length_m, 0, 0)``. The fuselage
axis is straight (no upswept tail cone), so both tips and the reference point are on it.

Attitude ``(roll, pitch, yaw)`` [rad] is given relative to the runway-aligned NED frame
(north = runway +x, east = runway -y, down = runway -z): yaw 0 flies towards +x, yaw pi
towards -x; the body-to-runway transform is ``T @ R_nb(roll, pitch, yaw)`` with
``T = diag(1, -1, -1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AircraftMesh", "PART_NAMES", "twin_jet_mesh", "business_jet_mesh",
           "turboprop_mesh", "aircraft_mesh", "AIRCRAFT_SHAPES", "body_to_runway",
           "body_to_runway_matrix"]

PART_NAMES = ("fuselage", "wing", "fin", "stabilizer", "nacelle", "pylon")


@dataclass(frozen=True)
class AircraftMesh:
    """Triangles in body axes with the reference point at the origin.

    Attributes
    ----------
    vertices_m : ndarray (V, 3) [m], body axes
    faces : ndarray (F, 3) int, vertex indices
    part : ndarray (F,) int, index into :data:`PART_NAMES`
    fuselage_length_m, fuselage_diameter_m, reference_station_m : float [m]
    """

    vertices_m: np.ndarray
    faces: np.ndarray
    part: np.ndarray
    fuselage_length_m: float
    fuselage_diameter_m: float
    reference_station_m: float

    @property
    def nose_m(self) -> np.ndarray:
        """Nose tip in body axes [m]."""
        return np.array([self.reference_station_m, 0.0, 0.0])

    @property
    def tail_m(self) -> np.ndarray:
        """Aft end of the fuselage (tail-cone tip) in body axes [m]."""
        return np.array([self.reference_station_m - self.fuselage_length_m, 0.0, 0.0])


def body_to_runway_matrix(attitude_rad) -> np.ndarray:
    """Rotation from body axes to the runway frame, shape (3, 3).

    Parameters
    ----------
    attitude_rad : array_like (3,)
        ``(roll, pitch, yaw)`` [rad] relative to the runway-aligned NED frame.
    """
    a = np.asarray(attitude_rad, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"attitude_rad must be 3 finite angles (roll, pitch, yaw), "
                         f"got {attitude_rad!r}")
    cf, sf = np.cos(a[0]), np.sin(a[0])
    ct, st = np.cos(a[1]), np.sin(a[1])
    cp, sp = np.cos(a[2]), np.sin(a[2])
    r_nb = np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])
    return np.diag([1.0, -1.0, -1.0]) @ r_nb


def body_to_runway(points_body_m, position_m, attitude_rad) -> np.ndarray:
    """Body-axis points (..., 3) [m] of an aircraft whose reference point is at
    `position_m` (runway frame) to runway-frame points (..., 3) [m]."""
    pos = np.asarray(position_m, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ValueError(f"position_m must be 3 finite values [m], got {position_m!r}")
    return np.asarray(points_body_m, float) @ body_to_runway_matrix(attitude_rad).T + pos


class _Builder:
    def __init__(self):
        self.v: list[np.ndarray] = []
        self.f: list[np.ndarray] = []
        self.p: list[np.ndarray] = []
        self.n = 0

    def add(self, verts, faces, part: str):
        verts = np.asarray(verts, float).reshape(-1, 3)
        faces = np.asarray(faces, int).reshape(-1, 3)
        self.v.append(verts)
        self.f.append(faces + self.n)
        self.p.append(np.full(len(faces), PART_NAMES.index(part)))
        self.n += len(verts)

    def grid(self, pts, part: str, closed_around: bool = True):
        """Quads of a (n_along, n_around, 3) grid of points, two triangles each."""
        na, nr = pts.shape[:2]
        idx = np.arange(na * nr).reshape(na, nr)
        j1 = np.roll(idx, -1, axis=1) if closed_around else idx[:, 1:]
        j0 = idx if closed_around else idx[:, :-1]
        a, b = j0[:-1].ravel(), j1[:-1].ravel()
        c, d = j1[1:].ravel(), j0[1:].ravel()
        faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
        self.add(pts.reshape(-1, 3), faces, part)


def _revolution(stations, radii, n_around, centre=(0.0, 0.0)):
    """Body of revolution about a body-x-parallel axis; x = stations (decreasing aft)."""
    phi = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    y = centre[0] + radii[:, None] * np.cos(phi)[None, :]
    z = centre[1] + radii[:, None] * np.sin(phi)[None, :]
    x = np.broadcast_to(stations[:, None], y.shape)
    return np.stack([x, y, z], axis=-1)


@dataclass(frozen=True)
class _Section:
    """A section of a lifting surface: its leading-edge point (body axes) [m], chord [m]
    and relative thickness [-]."""

    leading_edge: tuple
    chord: float
    thickness: float


def _surface(b: _Builder, root: _Section, tip: _Section, part: str, n_chord: int = 8,
             vertical: bool = False):
    """A tapered lifting surface from the `root` to the `tip` section (body axes)."""
    s = np.linspace(0.0, 1.0, n_chord)
    prof = 4.0 * s * (1.0 - s) * (1.0 - 0.3 * s)            # thickness shape along chord
    prof /= prof.max()
    secs = []
    for le, c, t in ((sec.leading_edge, sec.chord, sec.thickness) for sec in (root, tip)):
        le = np.asarray(le, float)
        x = le[0] - s * c
        half = 0.5 * t * c * prof
        if vertical:                                          # fin: thickness along y
            upper = np.stack([x, le[1] + half, np.full_like(x, le[2])], 1)
            lower = np.stack([x, le[1] - half, np.full_like(x, le[2])], 1)
        else:                                                 # thickness along z
            upper = np.stack([x, np.full_like(x, le[1]), le[2] - half], 1)
            lower = np.stack([x, np.full_like(x, le[1]), le[2] + half], 1)
        secs.append(np.concatenate([upper, lower[::-1][1:-1]]))
    b.grid(np.stack(secs), part)


def twin_jet_mesh(fuselage_length_m: float = 20.6, fuselage_diameter_m: float = 2.8,
                  reference_station_m: float = 6.0, *, n_around: int = 24,
                  n_along: int = 48) -> AircraftMesh:
    """Mesh of a twin-jet transport (module docstring), reference point at the origin.

    Parameters
    ----------
    fuselage_length_m : float
        Nose tip to tail-cone tip [m].
    fuselage_diameter_m : float
        Diameter of the cylindrical part [m].
    reference_station_m : float
        Distance of the reference point aft of the nose tip, on the axis [m].
    n_around, n_along : int
        Resolution of the fuselage (vertices around, stations along).

    Returns
    -------
    AircraftMesh
    """
    length, diam, ref = float(fuselage_length_m), float(fuselage_diameter_m), \
        float(reference_station_m)
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"fuselage_length_m must be > 0, got {fuselage_length_m!r}")
    if not (np.isfinite(diam) and 0 < diam < 0.5 * length):
        raise ValueError(f"fuselage_diameter_m must be in (0, length/2), "
                         f"got {fuselage_diameter_m!r}")
    if not (np.isfinite(ref) and 0 <= ref <= length):
        raise ValueError(f"reference_station_m must be within [0, {length:g}] m, "
                         f"got {reference_station_m!r}")
    if n_around < 8 or n_along < 12:
        raise ValueError(f"n_around must be >= 8 and n_along >= 12, "
                         f"got {n_around}, {n_along}")
    rad = 0.5 * diam
    L = length

    def x_of(station):              # station aft of the nose -> body x
        return ref - np.asarray(station, float)

    b = _Builder()
    # Fuselage: elliptic nose over 1.6 D, cylinder to 0.66 L, tail cone to a small radius.
    ln, ltc, r_end = 1.6 * diam, 0.66 * L, 0.10 * rad
    u = np.linspace(0.0, 1.0, n_along)
    s = np.concatenate([ln * (1 - np.cos(0.5 * np.pi * u[: n_along // 3])),
                        np.linspace(ln, ltc, n_along // 3, endpoint=False),
                        np.linspace(ltc, L, n_along - 2 * (n_along // 3))])
    r = np.where(s < ln, rad * np.sqrt(np.clip(1 - (1 - s / ln) ** 2, 0, 1)), rad)
    tc = np.clip((s - ltc) / (L - ltc), 0.0, 1.0)
    r = np.where(s > ltc, r_end + (rad - r_end) * (1 - tc ** 1.8), r)
    pts = _revolution(x_of(s), r, n_around)
    b.grid(pts, "fuselage")
    ring = np.arange(n_around * (n_along - 1), n_around * n_along) - n_around * n_along
    cap = np.stack([ring, np.roll(ring, -1), np.zeros(n_around, int)], 1)  # fan to the tip
    b.add(np.array([[x_of(L), 0.0, 0.0]]), cap, "fuselage")
    # Wings: low, swept 18 deg at the leading edge, 4 deg dihedral.
    semi, c_root, c_tip = 0.52 * L, 0.20 * L, 0.08 * L
    x_le = x_of(0.36 * L)
    for side in (1.0, -1.0):
        tip_le = (x_le - semi * np.tan(np.radians(18.0)), side * semi,
                  0.55 * rad - semi * np.tan(np.radians(4.0)))
        _surface(b, _Section((x_le, 0.0, 0.55 * rad), c_root, 0.14),
                 _Section(tip_le, c_tip, 0.11), "wing")
    # Fin: root on the fuselage top at 0.76 L, swept 30 deg, 0.18 L high; T-tail on top.
    h_fin, fc_root, fc_tip = 0.18 * L, 0.18 * L, 0.11 * L
    fin_root = (x_of(0.76 * L), 0.0, -0.6 * rad)
    fin_tip = (fin_root[0] - h_fin * np.tan(np.radians(30.0)), 0.0, fin_root[2] - h_fin)
    _surface(b, _Section(fin_root, fc_root, 0.12),
             _Section(fin_tip, fc_tip, 0.10), "fin", vertical=True)
    hs_semi, hc_root, hc_tip = 0.21 * L, 0.11 * L, 0.05 * L
    for side in (1.0, -1.0):
        tip = (fin_tip[0] - hs_semi * np.tan(np.radians(28.0)), side * hs_semi, fin_tip[2])
        _surface(b, _Section(fin_tip, hc_root, 0.10), _Section(tip, hc_tip, 0.09), "stabilizer")
    # Nacelles beside the rear fuselage, slightly above the axis, on short pylons.
    n_len, n_rad = 0.17 * L, 0.22 * diam
    ns = np.linspace(0.0, 1.0, 10)
    nr = n_rad * (0.72 + 0.28 * np.sin(np.pi * np.minimum(ns / 0.6, 1.0) * 0.5)
                  - 0.2 * np.clip((ns - 0.6) / 0.4, 0.0, 1.0) ** 2)
    yc = rad + n_rad + 0.25
    zc = -0.25 * rad
    for side in (1.0, -1.0):
        stn = 0.64 * L + ns * n_len
        b.grid(_revolution(x_of(stn), nr, 16, centre=(side * yc, zc)), "nacelle")
        x0, x1 = x_of(0.67 * L), x_of(0.77 * L)
        y_in, y_out = side * 0.8 * rad, side * (yc - 0.8 * n_rad)
        quad = np.array([[x0, y_in, zc], [x1, y_in, zc], [x1, y_out, zc], [x0, y_out, zc]])
        top = quad + [0.0, 0.0, -0.08]
        b.grid(np.stack([quad, top]), "pylon")
    return AircraftMesh(vertices_m=np.concatenate(b.v), faces=np.concatenate(b.f),
                        part=np.concatenate(b.p), fuselage_length_m=length,
                        fuselage_diameter_m=diam, reference_station_m=ref)


def _check_dims(length, diam, ref):
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"fuselage_length_m must be > 0, got {length!r}")
    if not (np.isfinite(diam) and 0 < diam < 0.5 * length):
        raise ValueError(f"fuselage_diameter_m must be in (0, length/2), got {diam!r}")
    if not (np.isfinite(ref) and 0 <= ref <= length):
        raise ValueError(f"reference_station_m must be within [0, {length:g}] m, got {ref!r}")


@dataclass(frozen=True)
class _FuselageShape:
    """A fuselage of revolution's shape: elliptic nose over `nose_frac` D, cylinder to
    `cyl_end` L, tail cone to `end_frac` of the radius with the exponent `tail_pow`;
    `tail_up` lifts the cone's axis (a fraction of the radius at the tip, kept small so that
    the tip stays near the axis)."""

    nose_frac: float
    cyl_end: float
    end_frac: float
    tail_pow: float
    tail_up: float = 0.0


def _fuselage(b: _Builder, length, diam, ref, shape: _FuselageShape, n_around=24, n_along=48):
    """The fuselage of revolution of `shape`, `length` [m] long, `diam` [m] in diameter,
    the reference point `ref` [m] aft of the nose tip at the origin."""
    rad, L = 0.5 * diam, length
    nose_frac, cyl_end, end_frac = shape.nose_frac, shape.cyl_end, shape.end_frac
    tail_pow, tail_up = shape.tail_pow, shape.tail_up
    ln, ltc = nose_frac * diam, cyl_end * L
    u = np.linspace(0.0, 1.0, n_along)
    s = np.concatenate([ln * (1 - np.cos(0.5 * np.pi * u[: n_along // 3])),
                        np.linspace(ln, ltc, n_along // 3, endpoint=False),
                        np.linspace(ltc, L, n_along - 2 * (n_along // 3))])
    r = np.where(s < ln, rad * np.sqrt(np.clip(1 - (1 - s / ln) ** 2, 0, 1)), rad)
    tc = np.clip((s - ltc) / (L - ltc), 0.0, 1.0)
    r_end = end_frac * rad
    r = np.where(s > ltc, r_end + (rad - r_end) * (1 - tc ** tail_pow), r)
    phi = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    zc = -tail_up * rad * tc ** 2 * (1 - r_end / rad)
    pts = np.stack([np.broadcast_to((ref - s)[:, None], (n_along, n_around)),
                    r[:, None] * np.cos(phi)[None, :],
                    zc[:, None] + r[:, None] * np.sin(phi)[None, :]], axis=-1)
    b.grid(pts, "fuselage")
    ring = np.arange(n_around * (n_along - 1), n_around * n_along) - n_around * n_along
    cap = np.stack([ring, np.roll(ring, -1), np.zeros(n_around, int)], 1)
    b.add(np.array([[ref - L, 0.0, 0.0]]), cap, "fuselage")


def business_jet_mesh(fuselage_length_m: float = 15.4, fuselage_diameter_m: float = 1.9,
                      reference_station_m: float = 4.5) -> AircraftMesh:
    """A T-tail business jet (Learjet / Citation X style): a slim fuselage with a long
    pointed nose, low wings well aft with little sweep, two engines high on the rear
    fuselage, a tall swept fin with the stabilizer on top. Body axes, reference point at
    the origin (as :func:`twin_jet_mesh`)."""
    length, diam, ref = float(fuselage_length_m), float(fuselage_diameter_m), \
        float(reference_station_m)
    _check_dims(length, diam, ref)
    rad, L = 0.5 * diam, length
    b = _Builder()
    _fuselage(b, L, diam, ref,
              _FuselageShape(nose_frac=2.4, cyl_end=0.62, end_frac=0.12, tail_pow=1.5))
    semi, c_root, c_tip = 0.48 * L, 0.19 * L, 0.07 * L
    x_le = ref - 0.40 * L
    for side in (1.0, -1.0):
        tip_le = (x_le - semi * np.tan(np.radians(24.0)), side * semi,
                  0.6 * rad - semi * np.tan(np.radians(3.0)))
        _surface(b, _Section((x_le, 0.0, 0.6 * rad), c_root, 0.13),
                 _Section(tip_le, c_tip, 0.10), "wing")
    h_fin, fc_root, fc_tip = 0.22 * L, 0.17 * L, 0.10 * L
    fin_root = (ref - 0.78 * L, 0.0, -0.6 * rad)
    fin_tip = (fin_root[0] - h_fin * np.tan(np.radians(38.0)), 0.0, fin_root[2] - h_fin)
    _surface(b, _Section(fin_root, fc_root, 0.12),
             _Section(fin_tip, fc_tip, 0.10), "fin", vertical=True)
    for side in (1.0, -1.0):
        tip = (fin_tip[0] - 0.2 * L * np.tan(np.radians(30.0)), side * 0.2 * L, fin_tip[2])
        _surface(b, _Section(fin_tip, 0.10 * L, 0.10), _Section(tip, 0.05 * L, 0.09), "stabilizer")
    n_len, n_rad = 0.19 * L, 0.24 * diam
    ns = np.linspace(0.0, 1.0, 10)
    nr = n_rad * (0.75 + 0.25 * np.sin(np.pi * np.minimum(ns / 0.6, 1.0) * 0.5)
                  - 0.2 * np.clip((ns - 0.6) / 0.4, 0.0, 1.0) ** 2)
    yc, zc = rad + n_rad + 0.15, -0.45 * rad
    for side in (1.0, -1.0):
        b.grid(_revolution(ref - (0.60 * L + ns * n_len), nr, 16, centre=(side * yc, zc)),
               "nacelle")
        x0, x1 = ref - 0.64 * L, ref - 0.74 * L
        quad = np.array([[x0, side * 0.7 * rad, zc], [x1, side * 0.7 * rad, zc],
                         [x1, side * (yc - 0.8 * n_rad), zc], [x0, side * (yc - 0.8 * n_rad),
                                                               zc]])
        b.grid(np.stack([quad, quad + [0.0, 0.0, -0.06]]), "pylon")
    return AircraftMesh(np.concatenate(b.v), np.concatenate(b.f), np.concatenate(b.p),
                        length, diam, ref)


def turboprop_mesh(fuselage_length_m: float = 22.7, fuselage_diameter_m: float = 2.6,
                   reference_station_m: float = 6.0) -> AircraftMesh:
    """A high-wing twin turboprop (ATR 42 / Dash 8 style): a fuselage with a short nose and
    an upswept tail cone, straight wings on top of the fuselage with the engine nacelles
    under them (propeller discs are not drawn: they are a blur on a photograph), a swept
    fin with the stabilizer low on the fuselage. Body axes, reference point at the
    origin."""
    length, diam, ref = float(fuselage_length_m), float(fuselage_diameter_m), \
        float(reference_station_m)
    _check_dims(length, diam, ref)
    rad, L = 0.5 * diam, length
    b = _Builder()
    _fuselage(b, L, diam, ref,
              _FuselageShape(nose_frac=1.2, cyl_end=0.70, end_frac=0.15, tail_pow=1.3, tail_up=0.0))
    semi, c_root, c_tip = 0.55 * L, 0.10 * L, 0.06 * L
    x_le = ref - 0.38 * L
    for side in (1.0, -1.0):
        tip_le = (x_le - semi * np.tan(np.radians(3.0)), side * semi,
                  -1.05 * rad + semi * np.tan(np.radians(1.5)))
        _surface(b, _Section((x_le, 0.0, -1.05 * rad), c_root, 0.16),
                 _Section(tip_le, c_tip, 0.12), "wing")
    for side in (1.0, -1.0):
        ns = np.linspace(0.0, 1.0, 10)
        n_len, n_rad = 0.24 * L, 0.18 * diam
        nr = n_rad * (0.55 + 0.45 * np.sin(np.pi * np.minimum(ns / 0.3, 1.0) * 0.5)
                      - 0.6 * np.clip((ns - 0.55) / 0.45, 0.0, 1.0) ** 2)
        b.grid(_revolution(x_le + 0.06 * L - ns * n_len, nr, 16,
                           centre=(side * 0.28 * L, -0.95 * rad + 0.4 * n_rad)), "nacelle")
    h_fin, fc_root, fc_tip = 0.20 * L, 0.20 * L, 0.10 * L
    fin_root = (ref - 0.74 * L, 0.0, -0.7 * rad)
    fin_tip = (fin_root[0] - h_fin * np.tan(np.radians(35.0)), 0.0, fin_root[2] - h_fin)
    _surface(b, _Section(fin_root, fc_root, 0.12),
             _Section(fin_tip, fc_tip, 0.10), "fin", vertical=True)
    hs_root = (ref - 0.84 * L, 0.0, -0.3 * rad)
    for side in (1.0, -1.0):
        tip = (hs_root[0] - 0.2 * L * np.tan(np.radians(10.0)), side * 0.2 * L, hs_root[2])
        _surface(b, _Section(hs_root, 0.10 * L, 0.10), _Section(tip, 0.06 * L, 0.09), "stabilizer")
    for side in (1.0, -1.0):                       # a small pylon part: wing-body fairing
        x0, x1 = x_le + 0.02 * L, x_le - 0.12 * L
        quad = np.array([[x0, side * 0.5 * rad, -0.95 * rad], [x1, side * 0.5 * rad,
                                                               -0.95 * rad],
                         [x1, side * 0.9 * rad, -0.8 * rad], [x0, side * 0.9 * rad,
                                                              -0.8 * rad]])
        b.grid(np.stack([quad, quad + [0.0, 0.0, -0.05]]), "pylon")
    return AircraftMesh(np.concatenate(b.v), np.concatenate(b.f), np.concatenate(b.p),
                        length, diam, ref)


#: The aircraft shapes of the renderer, by name.
AIRCRAFT_SHAPES = {"twin_jet": twin_jet_mesh, "business_jet": business_jet_mesh,
                   "turboprop": turboprop_mesh}


def aircraft_mesh(shape: str, fuselage_length_m: float | None = None,
                  fuselage_diameter_m: float | None = None,
                  reference_station_m: float | None = None) -> AircraftMesh:
    """The mesh of one of :data:`AIRCRAFT_SHAPES` (its default dimensions where None)."""
    if shape not in AIRCRAFT_SHAPES:
        raise ValueError(f"shape must be one of {', '.join(AIRCRAFT_SHAPES)}, got {shape!r}")
    kw = {k: v for k, v in (("fuselage_length_m", fuselage_length_m),
                            ("fuselage_diameter_m", fuselage_diameter_m),
                            ("reference_station_m", reference_station_m)) if v is not None}
    return AIRCRAFT_SHAPES[shape](**kw)
