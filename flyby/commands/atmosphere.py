"""Atmosphere and air-data calculator: test-day pressure of a height (Eq. 1), its inverse,
the standard atmosphere, and airspeed conversions.

Examples::

    flyby atmosphere --height-m 128 --qnh-hpa 1012 --t0-degc 18
    flyby atmosphere --pressure-hpa 996.4 --qnh-hpa 1012 --t0-degc 18
    flyby atmosphere --altitude-ft 16000 --kcas 220
"""

from __future__ import annotations

import argparse

import flyby.physics.airdata as airdata
import flyby.physics.atmosphere as atmosphere

NAME = "atmosphere"
HELP = "pressure <-> height on the test day (Eq. 1), ISA, airspeed conversions"

FT = 0.3048
KT = 1852.0 / 3600.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--height-m", type=float, help="altitude above mean sea level [m]")
    g.add_argument("--altitude-ft", type=float, help="altitude above mean sea level [ft]")
    g.add_argument("--pressure-hpa", type=float, help="static pressure [hPa]")
    p.add_argument("--qnh-hpa", type=float, default=None,
                   help="test-day sea-level pressure [hPa] (default: ISA 1013.25)")
    p.add_argument("--t0-degc", type=float, default=None,
                   help="test-day sea-level temperature [degC] (default: ISA 15)")
    s = p.add_mutually_exclusive_group()
    s.add_argument("--kcas", type=float, help="calibrated airspeed [kt]")
    s.add_argument("--mach", type=float, help="Mach number [-]")


def run(args: argparse.Namespace) -> int:
    for name in ("pressure_hpa", "qnh_hpa"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise ValueError(f"--{name.replace('_', '-')} must be a positive pressure, got {value}")
    p0 = atmosphere.P0 if args.qnh_hpa is None else args.qnh_hpa * 100.0
    t0 = atmosphere.T0 if args.t0_degc is None else args.t0_degc + 273.15
    if args.pressure_hpa is not None:
        p = args.pressure_hpa * 100.0
        h = atmosphere.pressure_to_height(p, p0, t0)
    else:
        h = args.height_m if args.height_m is not None else args.altitude_ft * FT
        p = atmosphere.height_to_pressure(h, p0, t0)
    a, n = atmosphere.eq2_coefficients(t0)
    hp = atmosphere.pressure_altitude(p)
    temp = t0 - 0.0065 * h
    print(f"Eq. 1: p = {p0 / 100:.2f} hPa * (1 - {a:.6g} * h) ** {n:.5f}")
    print(f"height above MSL   {h:10.2f} m   {h / FT:10.1f} ft")
    print(f"static pressure    {p / 100:10.3f} hPa")
    print(f"pressure altitude  {hp:10.2f} m   {hp / FT:10.1f} ft")
    print(f"temperature        {temp - 273.15:10.2f} degC (standard lapse from T0)")
    if args.kcas is not None or args.mach is not None:
        if args.kcas is not None:
            qc = airdata.impact_pressure_from_cas(args.kcas * KT)
            mach = airdata.mach_from_impact_pressure(qc, p)
        else:
            mach = args.mach
            qc = airdata.impact_pressure_from_mach(mach, p)
        vcas = airdata.cas_from_impact_pressure(qc)
        vtas = airdata.tas_from_mach(mach, temp)
        veas = airdata.eas_from_tas(vtas, p / (atmosphere.R_AIR * temp))
        print(f"impact pressure    {qc / 100:10.3f} hPa")
        print(f"Mach               {mach:10.4f}")
        print(f"CAS / EAS / TAS    {vcas / KT:7.1f} / {veas / KT:7.1f} / {vtas / KT:7.1f} kt")
    return 0
