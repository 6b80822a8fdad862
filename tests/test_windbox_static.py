"""The wind box with the basic static system's corrections (issue 14): the Mach number of
Eq. 11 comes from ``pst``, which the basic ports sense at their own height, changing with the
attitude, and with their position error. Given ``WindboxConfig.static_port_position_m`` (and
``pst_position_error``), the recorded ``pst`` is corrected to the c.g.'s free stream first
(:func:`flowangles.model.maneuver_channels.correct_static`)."""

import numpy as np
from windbox_fixture import synthetic_windbox

from flowangles.windbox.calibration import WindboxConfig, calibrate_windbox
from flyby.physics.atmosphere import G0, R_AIR

PORT = (-10.0, 0.0, 6.0)     # far behind and below the c.g.: pitch and bank move its height


def _at_port(ch):
    """The fixture's pst (the c.g.'s) as the ports at PORT would sense it."""
    phi, theta = ch["phi"], ch["theta"]
    down = (-np.sin(theta) * PORT[0] + np.sin(phi) * np.cos(theta) * PORT[1]
            + np.cos(phi) * np.cos(theta) * PORT[2])
    out = dict(ch)
    out["pst"] = ch["pst"] / (1.0 - G0 * down / (R_AIR * ch["oat"]))
    return out


def test_static_ports_corrected_before_eq_11():
    ch, tr, geo = synthetic_windbox(240.0, 10.0, 5.0, seed=6)
    clean = calibrate_windbox([ch], WindboxConfig(**geo)).maneuvers[0]
    port = _at_port(ch)
    raw = calibrate_windbox([port], WindboxConfig(**geo)).maneuvers[0]
    fixed = calibrate_windbox([port], WindboxConfig(**geo, static_port_position_m=PORT))
    fixed = fixed.maneuvers[0]
    z_raw = {n: (raw.estimates[n].value - clean.estimates[n].value) / clean.estimates[n].std
             for n in ("C_p0", "C_p1")}
    # the uncorrected ports move C_p1 by several std (2.3 std at 3 m below); corrected, the
    # clean box's estimates come back (the correction is the exact inverse here)
    assert abs(z_raw["C_p1"]) > 3.0, z_raw
    for n in ("C_p0", "C_p1", "C_A1", "C_B1", "wind_n"):
        e = fixed.estimates[n]
        assert abs(e.value - clean.estimates[n].value) < 0.01 * clean.estimates[n].std, n
    assert fixed.success, fixed.message


def test_bad_static_corrections_named():
    import pytest

    ch, _, geo = synthetic_windbox(240.0, 10.0, 5.0, seed=6)
    with pytest.raises(ValueError, match="static_port_position_m"):
        calibrate_windbox([ch], WindboxConfig(**geo, static_port_position_m=(1.0, 2.0)))
    with pytest.raises(ValueError, match="pst_position_error"):
        calibrate_windbox([ch], WindboxConfig(**geo, pst_position_error=(1.0, np.nan, 0.0)))
