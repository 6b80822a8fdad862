"""The scene of a synthetic tower photograph: runway layout, lights, haze, nuisances.

What is in the world and how the picture is spoiled, as plain data: the runway geometry
(:class:`RunwayLayout`, :func:`runway_polygons`), the surveyed lights of the default scene
(:func:`default_lights`), the colours and the sun, the haze (Koschmieder's law,
:func:`transmission`), the nuisances asked of a photograph (:class:`Nuisances`) and what a
rendering returns (:class:`RenderResult`). The drawing is :mod:`flyby.simulation.raster`; the
composition :func:`flyby.simulation.render.render_photo`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flyby.physics.camera import CameraModel

__all__ = ["RunwayLayout", "Nuisances", "RenderResult", "default_lights", "runway_polygons",
           "transmission", "haze", "check_nuisances", "SKY_ZENITH", "SKY_HORIZON", "GRASS",
           "ASPHALT", "PAINT", "LIGHT_COLOUR", "ALBEDO", "SUN", "TREES", "CLUTTER",
           "cloud_field", "treeline_top"]

#: Colours (RGB [DN]) of the sky at the zenith and the horizon, grass, asphalt, paint; the
#: colour of a light [-]; the albedo of each aircraft part; the direction to the sun.
SKY_ZENITH = np.array([62.0, 112.0, 192.0])
SKY_HORIZON = np.array([186.0, 201.0, 216.0])
GRASS = np.array([92.0, 118.0, 66.0])
ASPHALT = np.array([84.0, 85.0, 88.0])
PAINT = np.array([228.0, 228.0, 222.0])
LIGHT_COLOUR = np.array([1.0, 0.94, 0.78])
TREES = np.array([38.0, 58.0, 36.0])
ALBEDO = {0: (0.93, 0.93, 0.94), 1: (0.78, 0.79, 0.81), 2: (0.90, 0.90, 0.92),
          3: (0.86, 0.86, 0.88), 4: (0.62, 0.62, 0.64), 5: (0.70, 0.70, 0.72)}
SUN = np.array([-0.35, -0.55, 0.76]) / np.linalg.norm([-0.35, -0.55, 0.76])


@dataclass(frozen=True)
class RunwayLayout:
    """Runway geometry in the runway frame [m]: surface, centreline dashes, thresholds."""

    half_length_m: float = 1200.0
    half_width_m: float = 21.0
    dash_length_m: float = 30.0
    dash_gap_m: float = 20.0
    dash_width_m: float = 0.9
    side_stripes: bool = False


@dataclass(frozen=True)
class Nuisances:
    """What makes a photograph hard. Defaults: a clean photo with 1.5 DN of noise.

    Attributes
    ----------
    noise_std : float   Gaussian noise per channel [DN].
    blur_sigma_px : float   Gaussian blur of the whole image [px].
    visibility_m : float   meteorological visibility (haze) [m].
    vignetting : float   relative brightness lost in the image corners [-].
    exposure : float   brightness gain [-].
    jpeg_quality : int or None   JPEG round trip at this quality.
    missing_lights : tuple of int   lights not shown at all.
    occluded_lights : tuple of int   lights half hidden (centroid biased).
    spurious_spots : int   random bright blobs anywhere in the image.
    light_sigma_px : float   PSF standard deviation of the lights [px].
    light_peak_dn : float   peak of a light at 150 m before saturation [DN].
    aircraft_motion_px : float   motion blur of the aircraft along its path [px].
    clouds : int   cloud streaks in the sky (fixed in the world: every camera of a scene
        sees the same clouds for the same `cloud_seed`).
    cloud_seed : int   seed of the clouds and of the treeline's crowns.
    cloud_opacity : float   largest opacity of a streak [-].
    treeline_height_m : float   height of a band of trees beyond the far edge of the
        runway [m] (0: none); a low pass is seen against it.
    treeline_y_m : float   lateral position of the treeline (runway frame) [m].
    sky_gradient : float   relative brightness change of the sky across azimuth [-].
    glare : float   strength of a glow about the sun's direction (or `glare_dir`) [-].
    glare_dir : tuple of 3 floats or None   runway-frame direction of the glare.
    exposure_gradient : float   extra brightness at the top of the image, falling to the
        bottom (a graduated sky, or the lens' falloff) [-].
    """

    noise_std: float = 1.5
    blur_sigma_px: float = 0.0
    visibility_m: float = 20000.0
    vignetting: float = 0.0
    exposure: float = 1.0
    jpeg_quality: int | None = None
    missing_lights: tuple[int, ...] = ()
    occluded_lights: tuple[int, ...] = ()
    spurious_spots: int = 0
    light_sigma_px: float = 1.6
    light_peak_dn: float = 600.0
    aircraft_motion_px: float = 0.0
    clouds: int = 0
    cloud_seed: int = 0
    cloud_opacity: float = 0.7
    treeline_height_m: float = 0.0
    treeline_y_m: float = 650.0
    sky_gradient: float = 0.0
    glare: float = 0.0
    glare_dir: tuple[float, float, float] | None = None
    exposure_gradient: float = 0.0


#: The nuisances of photographs we did not write the detector against (issue 13): thin
#: cloud streaks, a sky gradient and haze, a treeline on the horizon, a little glare.
CLUTTER = dict(clouds=14, cloud_opacity=0.75, treeline_height_m=22.0, treeline_y_m=620.0,
               sky_gradient=0.12, glare=0.25, visibility_m=9000.0)


@dataclass(frozen=True)
class RenderResult:
    """A rendered photograph and its truth.

    Attributes
    ----------
    image : ndarray (H, W, 3) uint8, RGB
    light_px : ndarray (N, 2) [px]   projection of every surveyed light (NaN behind camera).
    light_state : tuple of str   per light: ``visible``, ``outside`` (the frame), ``missing``,
        ``occluded`` (half hidden) or ``hidden`` (behind the aircraft).
    spurious_px : ndarray (K, 2) [px]   centres of the spurious spots.
    reference_px, nose_px, tail_px : ndarray (2,) [px] or NaN without aircraft.
    silhouette : ndarray (H, W) bool   aircraft pixels (coverage >= 1/2).
    camera : CameraModel
    """

    image: np.ndarray
    light_px: np.ndarray
    light_state: tuple[str, ...]
    spurious_px: np.ndarray
    reference_px: np.ndarray
    nose_px: np.ndarray
    tail_px: np.ndarray
    silhouette: np.ndarray
    camera: CameraModel = field(repr=False)


def default_lights(half_span_m: float = 300.0, spacing_m: float = 60.0,
                   edge_y_m: float = 22.5):
    """Surveyed lights of the default scene: names and positions (N, 3) [m].

    Edge lights every `spacing_m` along x in [-half_span_m, half_span_m] on both sides at
    ``y = +-edge_y_m``, 0.3 m high; marker lights abeam the tower (near edge at x = +-20,
    +-40 m, far edge at x = +-30 m, centreline at x = +-45 m, flush); two lights on 2 m
    poles beyond the far edge at x = +-50 m, y = 35 m.
    """
    names, pos = [], []
    xs = np.arange(-half_span_m, half_span_m + 1e-9, spacing_m)
    for side, tag in ((-1.0, "S"), (1.0, "N")):
        for x in xs:
            names.append(f"E{tag}{x:+05.0f}")
            pos.append((x, side * edge_y_m, 0.3))
    markers = [(-40, -edge_y_m, 0.3), (-20, -edge_y_m, 0.3), (20, -edge_y_m, 0.3),
               (40, -edge_y_m, 0.3), (-30, edge_y_m, 0.3), (30, edge_y_m, 0.3),
               (-45, 0.0, 0.05), (45, 0.0, 0.05), (-50, 35.0, 2.0), (50, 35.0, 2.0)]
    for k, p in enumerate(markers):
        names.append(f"M{k + 1:02d}")
        pos.append(p)
    return names, np.array(pos, dtype=float)


def runway_polygons(rw: RunwayLayout) -> list[tuple[np.ndarray, np.ndarray]]:
    """The runway surface and its markings as flat runway-frame polygons (K, 3) [m], each
    with its colour (RGB [DN]), in drawing order: asphalt in 100 m pieces, then paint
    (centreline dashes, threshold bars, aiming points, optional side stripes)."""
    hw, hl = rw.half_width_m, rw.half_length_m

    def rect(x0, x1, y0, y1):
        return np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])

    step = 100.0
    out = [(rect(x0, min(x0 + step, hl), -hw, hw), ASPHALT) for x0 in np.arange(-hl, hl, step)]
    paint = []
    period = rw.dash_length_m + rw.dash_gap_m
    for x0 in np.arange(-hl + 60.0, hl - 60.0 - rw.dash_length_m, period):
        paint.append(rect(x0, x0 + rw.dash_length_m, -rw.dash_width_m / 2, rw.dash_width_m / 2))
    for end in (-1.0, 1.0):
        xa = end * (hl - 6.0)
        xb = end * (hl - 36.0)
        for k in range(6):
            for side in (-1.0, 1.0):
                y0 = side * (3.0 + 3.0 * k)
                paint.append(rect(min(xa, xb), max(xa, xb), min(y0, y0 + side * 1.8),
                                  max(y0, y0 + side * 1.8)))
        xa, xb = end * (hl - 400.0), end * (hl - 445.0)
        for side in (-1.0, 1.0):
            paint.append(rect(min(xa, xb), max(xa, xb), side * 7.5, side * 13.5))
    if rw.side_stripes:
        for side in (-1.0, 1.0):
            for x0 in np.arange(-hl, hl, step):
                paint.append(rect(x0, x0 + step, side * (hw - 0.9), side * hw))
    return out + [(p, PAINT) for p in paint]


def transmission(dist_m, visibility_m: float):
    """Fraction of light that survives the haze over `dist_m` (Koschmieder, 2 % contrast)."""
    return np.exp(-3.912 * np.asarray(dist_m, float) / visibility_m)


def haze(colour, dist_m, visibility_m):
    """`colour` (RGB [DN]) seen through the haze over `dist_m` [m]: towards the horizon sky."""
    t = transmission(dist_m, visibility_m)[..., None]
    return colour * t + SKY_HORIZON * (1.0 - t)


def check_nuisances(nz: Nuisances, n_lights: int) -> None:
    """ValueError naming the first nuisance out of its range (light indices < `n_lights`)."""
    for name in ("noise_std", "blur_sigma_px", "vignetting", "aircraft_motion_px",
                 "spurious_spots", "clouds", "treeline_height_m", "glare", "cloud_opacity"):
        if not getattr(nz, name) >= 0:
            raise ValueError(f"nuisances.{name} must be >= 0, got {getattr(nz, name)!r}")
    for name in ("visibility_m", "exposure", "light_sigma_px", "light_peak_dn"):
        if not getattr(nz, name) > 0:
            raise ValueError(f"nuisances.{name} must be > 0, got {getattr(nz, name)!r}")
    if nz.cloud_opacity > 1:
        raise ValueError(f"nuisances.cloud_opacity must be <= 1, got {nz.cloud_opacity!r}")
    if nz.treeline_height_m > 0 and not nz.treeline_y_m > 30:
        raise ValueError(f"nuisances.treeline_y_m must be > 30 m (beyond the runway), "
                         f"got {nz.treeline_y_m!r}")
    if nz.vignetting >= 1:
        raise ValueError(f"nuisances.vignetting must be < 1, got {nz.vignetting!r}")
    if nz.jpeg_quality is not None and not 1 <= nz.jpeg_quality <= 100:
        raise ValueError(f"nuisances.jpeg_quality must be 1..100, got {nz.jpeg_quality!r}")
    for name in ("missing_lights", "occluded_lights"):
        bad = [i for i in getattr(nz, name) if not 0 <= i < n_lights]
        if bad:
            raise ValueError(f"nuisances.{name}: no light index {bad[0]} "
                             f"(there are {n_lights})")



def _cloud_params(nz: Nuisances):
    """Streaks on the sky sphere: azimuth, elevation, half-length, half-thickness [rad],
    tilt [rad], opacity, grey level [DN], texture phase."""
    rng = np.random.default_rng([nz.cloud_seed, 7])
    n = nz.clouds
    return dict(az=rng.uniform(np.radians(25.0), np.radians(155.0), n),
                el=np.radians(rng.gamma(1.6, 3.2, n) + 0.6),
                a=np.radians(rng.uniform(3.0, 22.0, n)),
                b=np.radians(rng.uniform(0.12, 0.9, n)),
                tilt=np.radians(rng.normal(0.0, 4.0, n)),
                op=nz.cloud_opacity * rng.uniform(0.35, 1.0, n),
                grey=rng.choice([236.0, 224.0, 200.0, 172.0], n),
                phase=rng.uniform(0, 2 * np.pi, n))


def cloud_field(directions, nz: Nuisances):
    """Opacity (...,) [-] and colour (..., 3) [DN] of the clouds along unit runway-frame
    `directions` (..., 3); zero opacity without clouds or below the horizon."""
    d = np.asarray(directions, float)
    alpha = np.zeros(d.shape[:-1])
    colour = np.zeros(d.shape)
    if nz.clouds == 0:
        return alpha, colour
    az = np.arctan2(d[..., 1], d[..., 0])
    el = np.arcsin(np.clip(d[..., 2], -1.0, 1.0))
    c = _cloud_params(nz)
    for k in range(nz.clouds):
        dz = np.angle(np.exp(1j * (az - c["az"][k]))) * np.cos(el)
        de = el - c["el"][k]
        ct, st = np.cos(c["tilt"][k]), np.sin(c["tilt"][k])
        along, across = ct * dz + st * de, -st * dz + ct * de
        tex = 0.75 + 0.25 * np.sin(along / c["a"][k] * 9.0 + c["phase"][k]) \
            * np.sin(along / c["a"][k] * 3.1 + 2 * c["phase"][k])
        width = c["b"][k] * (0.6 + 0.4 * np.cos(along / c["a"][k] * 4.0 + c["phase"][k]))
        op = c["op"][k] * tex * np.exp(-(along / c["a"][k]) ** 4 - (across / width) ** 2)
        op = np.where(el > 0, op, 0.0)
        colour = colour * (1 - op[..., None]) + c["grey"][k] * op[..., None] * np.array(
            [1.0, 1.0, 1.02])
        alpha = alpha + op * (1 - alpha)
    return alpha, colour / np.maximum(alpha, 1e-9)[..., None]


def treeline_top(x_m, nz: Nuisances):
    """Height of the treeline's crowns [m] at runway-frame `x_m` [m]."""
    x = np.asarray(x_m, float)
    ph = np.random.default_rng([nz.cloud_seed, 11]).uniform(0, 2 * np.pi, 4)
    return nz.treeline_height_m * (0.82 + 0.10 * np.sin(x / 41.0 + ph[0])
                                   + 0.06 * np.sin(x / 9.0 + ph[1])
                                   + 0.05 * np.abs(np.sin(x / 3.1 + ph[2]))
                                   + 0.03 * np.sin(x / 1.3 + ph[3]))
