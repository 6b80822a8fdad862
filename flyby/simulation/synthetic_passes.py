"""Synthetic flyby passes with a hidden position error: a fixture for the static calibration.

Lighter than the full simulator of ``flowangles`` (no photographs, no aircraft dynamics):
photo heights with their noise and a flight log whose static sources carry known errors.
Deterministic for a generator `rng`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flyby.physics.airdata import impact_pressure_from_cas
from flyby.physics.atmosphere import height_to_pressure
from flyby.physics.reference_pressure import RunwayAtmosphere
from flyby.static.flyby_passes import PhotoHeight

__all__ = ["TABLE1", "TEST_DAY", "PhotoBursts", "synthetic_flyby_passes", "quadratic"]

#: The test day of the fixture: runway elevation [m], QNH [Pa], sea-level temperature [K].
TEST_DAY = RunwayAtmosphere(83.0, 101200.0, 291.15)


@dataclass(frozen=True)
class PhotoBursts:
    """The photographs of each pass: `per_camera` photos from each of `cameras`, 0.25 s
    apart (a burst), their heights the truth plus Gaussian noise of `height_std` [m]."""

    height_std: float = 0.3
    cameras: tuple = ("east", "west")
    per_camera: int = 3

KT = 1852.0 / 3600.0
# The paper's Table 1: flap setting [deg] and KIAS of the 16 tower flybys.
TABLE1 = [(14, 120), (14, 140), (14, 160), (14, 190), (5, 130), (5, 150), (5, 180), (5, 210),
          (1, 140), (1, 170), (1, 200), (1, 240), (-6, 145), (-6, 170), (-6, 200), (-6, 240)]


def quadratic(c, v):
    """``c[0] + c[1] v + c[2] v^2``."""
    v = np.asarray(v, dtype=float)
    return c[0] + c[1] * v + c[2] * v**2


def synthetic_flyby_passes(rng: np.random.Generator, *, noseboom=(15.0, -0.6, 0.011),
                           basic=(1.0, 0.0, 1e-4), atmosphere: RunwayAtmosphere = TEST_DAY,
                           noise_pa=2.0, rate=20.0, photos: PhotoBursts = PhotoBursts()):
    """Photo heights and a flight log of the 16 passes of Table 1.

    Returns ``(photos, log)``: a list of :class:`PhotoHeight` (as `photos` describes: per
    camera and pass a burst of heights with their noise) and a dict of flight-log channels
    ``t, pst, pst_nb, ptot, oat, flaps`` at `rate` [Hz] over the test day's `atmosphere`,
    in which ``pst_nb`` and ``pst`` carry the errors ``quadratic(noseboom, V)`` and
    ``quadratic(basic, V)`` [Pa] (V the CAS [m/s]) and white noise of `noise_pa`.
    """
    runway_elevation, qnh, t0 = atmosphere.runway_elevation, atmosphere.qnh, atmosphere.t0
    height_std, cameras, photos_per_camera = photos.height_std, photos.cameras, photos.per_camera
    heights, chunks = [], []
    t = 100.0
    for k, (flaps, kias) in enumerate(TABLE1):
        v = kias * KT
        h_true = 45.0 + rng.normal(0, 2.0)
        tt = np.arange(t - 10, t + 10, 1 / rate)
        p = height_to_pressure(runway_elevation + h_true, qnh, t0)
        n = tt.size
        chunks.append(dict(
            t=tt, pst=p + quadratic(basic, v) + rng.normal(0, noise_pa, n),
            pst_nb=p + quadratic(noseboom, v) + rng.normal(0, noise_pa, n),
            ptot=p + impact_pressure_from_cas(v) + rng.normal(0, 1.0, n),
            oat=np.full(n, t0 - 0.0065 * (runway_elevation + h_true)),
            flaps=np.full(n, float(flaps))))
        for j, cam in enumerate(cameras):
            for i in range(photos_per_camera):
                dt = 0.1 * j + 0.25 * (i - (photos_per_camera - 1) / 2)
                heights.append(PhotoHeight(f"pass{k + 1:02d}_{cam}_{i + 1}.png", cam, t + dt,
                                          h_true + rng.normal(0, height_std), height_std))
        t += 120.0
    log = {name: np.concatenate([c[name] for c in chunks]) for name in chunks[0]}
    return heights, log
