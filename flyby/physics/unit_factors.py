"""The conversion factors of the non-SI units of flight test, in SI.

Plain numbers (no unit names, no files): the feet, knots, psi and inches of mercury that
:mod:`flyby.io.units` builds its unit table from (with the standard gravity of
:mod:`flyby.physics.atmosphere`), and that the checks of a log's units
(:mod:`flowangles.calibration.data_compatibility`: "is this channel in knots?") use as the
hypotheses to test.

Examples
--------
>>> round(250 * KT, 3)          # 250 kt [m/s]
128.611
"""

from __future__ import annotations

__all__ = ["FT", "KT", "PSI", "INHG"]

FT = 0.3048                     # international foot [m], exact
KT = 1852.0 / 3600.0            # knot [m/s], exact
PSI = 6894.757293168            # pound-force per square inch [Pa]
INHG = 3386.389                 # inch of mercury (conventional, 0 degC) [Pa]
