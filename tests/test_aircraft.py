"""The aircraft model: trim, modes, the two evaluation paths, kinematic identities, validation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flowangles.simulation.aircraft import (
    SCALAR_MATH,
    AircraftParams,
    AirMass,
    Atmosphere,
    SteadyFlight,
    dcm_body_from_ned,
    derivatives,
    evaluate,
    linearize,
    modes,
    rigid_body,
    trim,
)
from flyby.physics.airdata import impact_pressure_from_cas, mach_from_impact_pressure, tas_from_mach
from flyby.physics.atmosphere import G0, height_to_pressure, isa_pressure

ATM = Atmosphere(101200.0, 291.15)
KT, FT = 1852.0 / 3600.0, 0.3048


def condition(fl, kias):
    """Altitude [m] and true airspeed [m/s] of a flight level and KIAS on the test day."""
    p = isa_pressure(fl * 100 * FT)
    h = float(ATM.height(p))
    mach = mach_from_impact_pressure(impact_pressure_from_cas(kias * KT), p)
    return h, float(tas_from_mach(mach, ATM.temperature(h)))


# The envelope of the default campaign (FL, KIAS, flaps): its corners and middle.
ENVELOPE = [(90, 140, 14), (90, 260, -6), (160, 140, 14), (160, 200, -6), (240, 150, 14),
            (240, 170, -6), (240, 255, -6), (90, 180, -6)]


@pytest.fixture(scope="module")
def trims():
    h, v = np.array([condition(fl, k) for fl, k, _ in ENVELOPE]).T
    flaps = np.array([f for _, _, f in ENVELOPE], dtype=float)
    return h, v, flaps, trim(SteadyFlight(v, h, flaps), atm=ATM)


def test_trim_is_a_trim(trims):
    h, v, flaps, tr = trims
    assert tr.success, tr.message
    xd = derivatives(tr.state, tr.controls, flaps, atm=ATM)
    assert np.max(np.abs(xd[:, 0:9])) < 1e-8        # accelerations and Euler rates vanish
    assert np.max(np.abs(xd[:, 11])) < 1e-8         # level
    assert np.allclose(np.linalg.norm(tr.state[:, 0:3], axis=1), v, atol=1e-9)
    assert np.all((tr.controls[:, 3] > 0) & (tr.controls[:, 3] < 66000.0))


def test_trim_with_sideslip_climb_and_wind():
    wind = np.array([5.0, -7.0, 0.0])
    tr = trim(SteadyFlight(130.0, 3000.0, -6.0, gamma=0.05, beta=np.radians(6.0), psi=1.0),
              wind_ned=wind, atm=ATM)
    assert tr.success
    xd = derivatives(tr.state, tr.controls, -6.0, wind, ATM)
    assert np.max(np.abs(xd[0:6])) < 1e-8
    assert xd[11] == pytest.approx(130.0 * np.sin(0.05), abs=1e-8)
    _, aux = evaluate(tr.state[None], tr.controls[None], np.array([-6.0]), wind[None], None,
                      ATM, AircraftParams())
    assert aux.beta[0] == pytest.approx(np.radians(6.0), abs=1e-10)
    assert aux.vtas[0] == pytest.approx(130.0, abs=1e-9)
    # wind from the right: rudder yaws the nose left, the right wing goes down into the wind
    assert tr.controls[2] > 0 and tr.state[6] > 0


def test_level_flight_specific_force_and_pressure(trims):
    h, v, flaps, tr = trims
    _, aux = evaluate(tr.state, tr.controls, flaps, None, None, ATM, AircraftParams())
    theta = tr.state[:, 7]
    assert np.allclose(aux.specific_force[:, 2], -G0 * np.cos(theta), atol=1e-8)
    assert np.allclose(aux.specific_force[:, 0], G0 * np.sin(theta), atol=1e-8)
    assert np.allclose(aux.pressure, height_to_pressure(h, ATM.qnh, ATM.t0), rtol=1e-12)


def test_modes_have_the_intended_frequencies_and_damping(trims):
    h, v, flaps, tr = trims
    for i in range(len(v)):
        a, _ = linearize(tr.state[i], tr.controls[i], flaps[i], atm=ATM)
        md = modes(a)
        sp, ph, dr, roll = md["short_period"], md["phugoid"], md["dutch_roll"], md["roll"]
        where = f"{ENVELOPE[i]}"
        assert 0.28 <= sp.frequency_hz <= 0.6 and 0.4 <= sp.damping <= 0.7, (where, sp)
        assert 0.19 <= dr.frequency_hz <= 0.36 and 0.1 <= dr.damping <= 0.2, (where, dr)
        assert 0.45 <= roll.time_constant <= 1.5, (where, roll)
        assert 0.0 < ph.damping < 0.1, (where, ph)
        # the phugoid period follows pi sqrt(2) V / g; 60-100 s at cruise speeds
        assert 1.0 / ph.frequency_hz == pytest.approx(np.pi * np.sqrt(2) * v[i] / G0, rel=0.15)
        if v[i] > 125.0:
            assert 60.0 <= 1.0 / ph.frequency_hz <= 100.0, (where, ph)
        assert abs(md["spiral"].eigenvalue.real) < 0.02


def test_linearization_kinematic_rows_and_symmetry(trims):
    h, v, flaps, tr = trims
    a, b = linearize(tr.state[3], tr.controls[3], flaps[3], atm=ATM)
    theta = tr.state[3, 7]
    assert a[6, 3] == pytest.approx(1.0, abs=1e-6)                 # d(phi')/dp
    assert a[7, 4] == pytest.approx(1.0, abs=1e-6)                 # d(theta')/dq
    assert a[11, 7] == pytest.approx(v[3] * np.cos(theta - tr.alpha[3]), rel=1e-5)
    assert a[0, 7] == pytest.approx(-G0 * np.cos(theta), rel=1e-5)  # du'/dtheta
    lon, lat = [0, 2, 4, 7], [1, 3, 5, 6]
    assert np.max(np.abs(a[np.ix_(lon, lat)])) < 1e-6              # symmetric flight decouples
    assert np.max(np.abs(a[np.ix_(lat, lon)])) < 1e-6
    assert b[4, 0] < 0 and b[3, 1] > 0 and b[5, 2] < 0             # control signs


def test_scalar_and_numpy_paths_are_the_same_model():
    rng = np.random.default_rng(1)
    n = 5
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(80, 180, n)
    x[:, 1:3] = rng.normal(0, 5, (n, 2))
    x[:, 3:6] = rng.normal(0, 0.1, (n, 3))
    x[:, 6:9] = rng.uniform(-0.5, 0.5, (n, 3))
    x[:, 9:11] = rng.normal(0, 1000, (n, 2))
    x[:, 11] = rng.uniform(0, 7000, n)
    c = np.column_stack([rng.normal(0, 0.05, (n, 3)), rng.uniform(5e3, 3e4, n)])
    flaps = rng.choice([-6.0, 14.0], n)
    wind = rng.normal(0, 6, (n, 3))
    gust = rng.normal(0, 2, (n, 3))
    xd, _ = evaluate(x, c, flaps, wind, gust, ATM, AircraftParams())
    for i in range(n):
        def ctrl(m, xx, vt, beta, hdot, i=i):
            return tuple(c[i].tolist())
        cols, _ = rigid_body(SCALAR_MATH, x[i].tolist(), ctrl, float(flaps[i]),
                             AirMass(ATM, tuple(wind[i]), tuple(gust[i])), AircraftParams())
        assert np.allclose(cols, xd[i], rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-6.3, 6.3))
def test_dcm_is_a_rotation(phi, theta, psi):
    d = dcm_body_from_ned(phi, theta, psi)
    assert np.allclose(d @ d.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(d) == pytest.approx(1.0, abs=1e-12)
    # gravity seen in body axes
    assert np.allclose(d @ [0, 0, 1.0], [-np.sin(theta), np.sin(phi) * np.cos(theta),
                                         np.cos(phi) * np.cos(theta)], atol=1e-12)


def test_mach_correction_switch_changes_lift_slope_only_with_mach():
    tr = trim(SteadyFlight(190.0, 7000.0, -6.0), atm=ATM)
    a1, _ = linearize(tr.state, tr.controls, -6.0, atm=ATM)
    p2 = AircraftParams(mach_correction=False)
    tr2 = trim(SteadyFlight(190.0, 7000.0, -6.0), atm=ATM, params=p2)
    a2, _ = linearize(tr2.state, tr2.controls, -6.0, atm=ATM, params=p2)
    assert abs(a1[2, 2]) > 1.1 * abs(a2[2, 2])     # Z_w larger with Prandtl-Glauert at M 0.6


def test_validation_errors():
    with pytest.raises(ValueError, match="mass must be positive"):
        AircraftParams(mass=-1.0)
    with pytest.raises(ValueError, match="ixx\\*izz - ixz"):
        AircraftParams(ixz=1e6)
    with pytest.raises(ValueError, match="qnh must be within"):
        Atmosphere(qnh=5.0)
    with pytest.raises(ValueError, match="t0 must be within"):
        Atmosphere(t0=5.0)
    with pytest.raises(ValueError, match="vtas must be within"):
        trim(SteadyFlight(500.0, 3000.0))
    with pytest.raises(ValueError, match="beta must be within"):
        trim(SteadyFlight(120.0, 3000.0, beta=1.0))
    with pytest.raises(ValueError, match="x must have 12 states"):
        derivatives(np.zeros(5), np.zeros(4))
    with pytest.raises(ValueError, match="x0 must be \\(12,\\)"):
        linearize(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="a must be \\(12, 12\\)"):
        modes(np.zeros((4, 4)))
    bad = trim(SteadyFlight(60.0, 9000.0, -6.0), atm=ATM)   # too slow for a clean wing at altitude
    assert not bad.success and "trim failed" in bad.message
