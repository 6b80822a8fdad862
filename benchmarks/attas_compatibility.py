"""Real flight data: the data-compatibility checks on every file of FVSysID's flt_data.

The recordings are those of Jategaonkar's book software (Flight Vehicle System Identification,
2nd ed.), public in the GitHub repository josemiguelbento/UAV-OAT-controlo, folder
RVJategaonkar_codes_2ed/flt_data. They are not ours and are not in this repository::

    git clone --depth 1 https://github.com/josemiguelbento/UAV-OAT-controlo
    .venv/bin/python benchmarks/attas_compatibility.py \
        UAV-OAT-controlo/RVJategaonkar_codes_2ed/flt_data

Each file is read as a user reads it (:func:`flyby.io.flightdata.read_flight_data` with the
channel map of ``benchmarks/attas/tc33.toml``, the 45 columns of README.txt) and checked
with :func:`flowangles.calibration.data_compatibility.check_compatibility`; one line per file: the
file, the verdict (``ok``, ``ok, leaves out <channels>``, ``REFUSED``, or the reader's refusal) and
the findings. Layouts other than README.txt's:

* ``fAttas_qst0*.asc`` (quasi-steady stalls) hold PSTAT in Pa and HQNH in m (the header of
  ``fAttas_qst01_withHeader.asc`` says so, and the values agree with the static pressure);
* ``*_withHeader.asc`` have three lines before a row of names and a row of units, which the
  reader does not parse: read here column by column in the units they state (the angles and
  rates of ``fAttas_qst01_withHeader.asc`` are labelled DEG and DEG/S but hold radians);
* ``hfb320_1_10*.asc`` are another aircraft (HFB-320, 20 columns of their own, SI units;
  column 11, labelled AZCG "lateral" in README.txt, is the vertical one by its values);
* ``unStabAC_sim*.asc`` and ``y13aus_da1.asc`` are simulated perturbations of linear models
  (no attitude, air data or total specific force): nothing to check.

Then the mapping mistakes a user makes with the good files: p, q, r without a unit (read as
rad/s), h declared in m.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

from flowangles.calibration.data_compatibility import check_compatibility
from flyby.io.flightdata import read_flight_data
from flyby.io.units import to_si

HERE = Path(__file__).resolve().parent
GET_DATA = ("git clone --depth 1 https://github.com/josemiguelbento/UAV-OAT-controlo\n"
            "then pass UAV-OAT-controlo/RVJategaonkar_codes_2ed/flt_data as DATA_DIR")
IMU = (-1.010, 0.886, 0.103)            # ATTAS accelerometers from the c.g. [m] (TC33)
STALL = {"h": {"column": 16, "unit": "m"}, "pst": {"column": 33, "unit": "Pa"}}
HFB320 = {"t": 1, "pdyn": {"column": 3, "unit": "Pa"}, "vtas": 5,
          "alpha": {"column": 6, "unit": "rad"}, "theta": {"column": 7, "unit": "rad"},
          "q": {"column": 8, "unit": "rad/s"}, "ax": 10, "az": 11, "ay": 12,
          "p": {"column": 13, "unit": "rad/s"}, "r": {"column": 14, "unit": "rad/s"},
          "beta": {"column": 17, "unit": "rad"}, "phi": {"column": 18, "unit": "rad"}}
LABELLED = {   # header name of the *_withHeader.asc files -> channel
    "T": "t", "AXCG": "ax", "AYCG": "ay", "AZCG": "az", "PRGX": "p", "QRGY": "q", "RRGZ": "r",
    "PHI": "phi", "THE": "theta", "PSI": "psi", "ALCG": "alpha", "BECG": "beta",
    "VTASCG": "vtas", "HQNH": "h", "HRADIO": "h_rad", "MACH": "mach", "SAT": "oat",
    "PSTAT": "pst",
    "PDYN": "pdyn", "TASCG": "vtas", "ALFCG": "alpha", "Q": "q", "P": "p", "R": "r",
    "BETCG": "beta"}   # the HFB-320's
UNITS = {"M/S**2": "m/s^2", "M/S2": "m/s^2", "DEG/S": "deg/s", "DEG": "deg", "M/S": "m/s",
         "M": "m", "--": "-", "PA": "Pa", "s": "s", "S": "s", "RAD": "rad", "RAD/S": "rad/s"}


def attas_map() -> dict:
    """The [channels] table of benchmarks/attas/tc33.toml (the README.txt layout)."""
    with open(HERE / "attas" / "tc33.toml", "rb") as fh:
        return tomllib.load(fh)["channels"]


def layout(name: str) -> dict | None:
    """The channel map of a file of flt_data, or None for a layout with nothing to check."""
    if name.startswith(("unStabAC", "y13aus")):
        return None
    if name.startswith("hfb320"):
        return HFB320
    return {**attas_map(), **(STALL if name.startswith("fAttas_qst") else {})}


def read_labelled(path: Path) -> tuple[dict, np.ndarray]:
    """Channels [SI] and line numbers of a file with a header of names and units, each
    column converted with the unit its header states (SAT in K)."""
    lines = path.read_text(encoding="latin-1").splitlines()
    at = next(i for i, s in enumerate(lines) if s.split()[:1] == ["T"])
    names, units = lines[at].split(), lines[at + 1].split()
    rows = [(i + 1, s) for i, s in enumerate(lines[at + 2:], start=at + 2) if s.strip()]
    data = np.array([[float(x) for x in s.split()] for _, s in rows])
    ch = {}
    for j, (n, u) in enumerate(zip(names, units, strict=True)):
        if n in LABELLED:
            ch[LABELLED[n]] = to_si(data[:, j], "K" if n == "SAT" else UNITS[u])
    return ch, np.array([i for i, _ in rows])


def verdict(res) -> str:
    if res.errors:
        return "REFUSED"
    return "ok" + (f", leaves out {', '.join(res.stuck)}" if res.stuck else "")


def check_file(path: Path, cmap: dict | None = None, label: str | None = None) -> str:
    """One line: file, verdict, findings."""
    name = label or path.name
    if path.name.endswith("withHeader.asc") and cmap is None:
        ch, rows = read_labelled(path)
        res = check_compatibility(ch, source=name, imu_position_m=IMU, rows=rows)
        return _line(name + " (as labelled)", res)
    cmap = cmap if cmap is not None else layout(path.name)
    if cmap is None:
        return f"{name:34s} another aircraft's layout: a simulated linear model (perturbations, " \
               f"no attitude or air data), nothing to check"
    try:
        fd = read_flight_data(path, cmap)
    except ValueError as exc:
        try:   # a record of two maneuvers with a gap: check them anyway
            fd = read_flight_data(path, cmap, max_gap_factor=None)
        except ValueError:
            return f"{name:34s} refused by the reader: {exc}"
        res = check_compatibility(fd.channels, source=name, imu_position_m=IMU, rows=fd.lines)
        return _line(name, res, f"refused by the reader ({exc}); checked across the gap: ")
    res = check_compatibility(fd.channels, source=name, imu_position_m=IMU, rows=fd.lines)
    return _line(name, res)


def _line(name: str, res, head: str = "") -> str:
    found = " | ".join(f"{f.kind}: {f.message.split(': ', 1)[1]}" for f in res.findings)
    return f"{name:34s} {head}{verdict(res)}" + (f" -- {found}" if found else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data_dir", type=Path, nargs="?", help="the flt_data folder")
    args = ap.parse_args(argv)
    if args.data_dir is None or not args.data_dir.is_dir():
        print(f"attas_compatibility: no flt_data folder {args.data_dir or ''}; get the data "
              f"with:\n{GET_DATA}", file=sys.stderr)
        return 2
    files = sorted(p for p in args.data_dir.iterdir() if p.suffix in (".asc", ".mat"))
    print("every file with its layout:")
    for p in files:
        print(check_file(p))
    print("\nmapping mistakes on the good files:")
    good = [p for p in files if p.name.endswith("_pqrDot.asc") or p.name in
            ("fAttasElv1.mat", "fAttasAil1.mat", "fAttasRud1.mat")]
    for p in good:
        no_unit = {**attas_map(), **{c: {"column": attas_map()[c]["column"]} for c in "pqr"}}
        print(check_file(p, no_unit, f"{p.name} (p, q, r no unit)"))
        print(check_file(p, {**attas_map(), "h": {"column": 16, "unit": "m"}},
                         f"{p.name} (h in m)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
