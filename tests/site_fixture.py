"""The site.toml the tests share: the runway, test day and aircraft of the simulated
campaign, cameras east and/or west of the runway abeam the tower, and the lights given."""

from __future__ import annotations

CAMERAS = {"east": (0.0, -152.0, 31.0), "west": (0.0, 152.0, 31.0)}
TWO_LIGHTS = (("L01", -120.0, 22.5), ("L02", 120.0, -22.5))


def site_toml(cameras=("east", "west"), lights=TWO_LIGHTS) -> str:
    """site.toml text with `cameras` (names of :data:`CAMERAS`) and `lights` ((name, x, y))."""
    text = ("[runway]\nelevation_m = 83.0\n[atmosphere]\nqnh_hpa = 1012.0\nt0_degc = 18.0\n"
            "[aircraft]\nfuselage_length_m = 20.6\nfuselage_diameter_m = 2.8\n"
            "reference_station_m = 6.0\n")
    for name in cameras:
        x, y, z = CAMERAS[name]
        text += (f'[[camera]]\nname = "{name}"\nposition_m = [{x}, {y}, {z}]\n'
                 "focal_px = 6200.0\nprincipal_px = [2736.0, 1824.0]\n")
    for name, x, y in lights:
        text += f'[[light]]\nname = "{name}"\nposition_m = [{x}, {y}, 0.3]\n'
    return text
