"""Shared by the autopilot-log tests (test_ulog, test_dataflash): the geodetic position of
our simulator's local NED GPS channels, about a fixed origin."""

from __future__ import annotations

import math

import numpy as np

from flyby.io.ulog import local_ned

ORIGIN = (52.3191, 10.5527, 80.0)   # latitude, longitude [deg], altitude [m] of gps n, e, d = 0


def geodetic(n, e, d, lat0, lon0, alt0):
    """Latitude, longitude [deg], altitude [m] whose local_ned about the origin is (n, e, d):
    Newton steps with the meridian and normal radii of WGS-84."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    s2 = math.sin(math.radians(lat0)) ** 2
    m_rad = a * (1 - e2) / (1 - e2 * s2) ** 1.5 + alt0
    n_rad = (a / math.sqrt(1 - e2 * s2) + alt0) * math.cos(math.radians(lat0))
    lat = lat0 + np.degrees(n / m_rad)
    lon = lon0 + np.degrees(e / n_rad)
    for _ in range(6):
        nn, ee, _ = local_ned(lat, lon, alt0 - d, lat0, lon0, alt0)
        lat = lat + np.degrees((n - nn) / m_rad)
        lon = lon + np.degrees((e - ee) / n_rad)
    return lat, lon, alt0 - d


def damaged_read_outcomes(whole: bytes, folder, suffix: str, keep: int, seed: int = 18,
                          copies: int = 12) -> set[str]:
    """Read `copies` copies of the log bytes `whole` with bytes overwritten at random (seeded;
    the first `keep` bytes, the file's magic, left alone) and return the outcomes, ``read`` or
    ``refused``; a refusal must name its file, and anything else (a traceback) propagates."""
    from flyby.io.flightdata import read_flight_data

    rng = np.random.default_rng(seed)
    outcomes = set()
    for k in range(copies):
        raw = bytearray(whole)
        for i in rng.integers(keep, len(raw), int(rng.integers(1, 200))):
            raw[i] = int(rng.integers(0, 256))
        path = folder / f"damaged{k}{suffix}"
        path.write_bytes(bytes(raw))
        try:
            read_flight_data(path, max_gap_factor=None)
            outcomes.add("read")
        except ValueError as exc:
            assert path.name in str(exc), str(exc)
            outcomes.add("refused")
    return outcomes
