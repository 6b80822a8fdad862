"""Resources a hostile input costs (issue 15): peak memory, time, exit status, message length.

Each case runs the command line in a fresh process (its own peak RSS from ``os.wait4``) on
a file generated here:

* a PNG of 30000 x 30000 px named ``.jpg`` (2.6 MB on disk) in a flyby folder;
* a flight-data CSV with a cell of 200 KB; with 5000 columns;
* a campaign whose maneuver file has ``pda = 1e308``;
* a picks file with a million-element pixel; a 100 000-deep nested picks file.

Run: ``.venv/bin/python benchmarks/hostile_resources.py`` (about 20 s wall). Prints one line per
case: exit status, peak RSS [MB], wall and CPU time [s] of the child, length of the error
message [characters].
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

SITE = """[runway]
elevation_m = 83.0
[atmosphere]
qnh_hpa = 1012.0
t0_degc = 18.0
[aircraft]
fuselage_length_m = 20.6
fuselage_diameter_m = 2.8
reference_station_m = 6.0
[[camera]]
name = "east"
position_m = [0.0, -152.0, 31.0]
focal_px = 6200.0
principal_px = [2736.0, 1824.0]
[[light]]
name = "L01"
position_m = [-150.0, 22.5, 0.3]
[[light]]
name = "L02"
position_m = [150.0, 22.5, 0.3]
"""
CAMPAIGN = """[aircraft]
probe_position_m = [8.6, 0.0, 0.5]
[[maneuver]]
file = "dyn_01.csv"
kind = "dynamic"
"""


def _png(path: Path, w: int, h: int) -> None:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data))

    z = zlib.compressobj(9)
    row = b"\0" * (3 * w + 1)
    idat = b"".join(z.compress(row) for _ in range(h)) + z.flush()
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2,
                                                                        0, 0, 0))
                     + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


def _cases(d: Path) -> dict[str, list[str]]:
    fly = d / "flyby"
    fly.mkdir()
    (fly / "site.toml").write_text(SITE)
    _png(fly / "pass01_east.jpg", 30000, 30000)
    (fly / "photos.csv").write_text("file,camera,time\npass01_east.jpg,east,100\n")
    camp = d / "campaign"
    camp.mkdir()
    (camp / "campaign.toml").write_text(CAMPAIGN)
    (camp / "dyn_01.csv").write_text("t,pda\n0,1\n0.1,1e308\n")
    (d / "cell.csv").write_text("t,pda\n0,1\n0.1," + "1" * 200_000 + "\n")
    (d / "wide.csv").write_text("t," + ",".join(f"c{i}" for i in range(5000)) + "\n")
    picks = d / "picks"
    picks.mkdir()
    (picks / "site.toml").write_text(SITE)
    (picks / "photos.csv").write_text("file,camera,time\na.jpg,east,100\n")
    (picks / "picks.json").write_text(json.dumps({"format": "flyby picks", "version": 1,
                                                  "photos": {"a.jpg": {
                                                      "nose_px": list(range(10**6))}}}))
    deep = d / "deep"
    deep.mkdir()
    (deep / "site.toml").write_text(SITE)
    (deep / "photos.csv").write_text("file,camera,time\na.jpg,east,100\n")
    (deep / "picks.json").write_text("[" * 100_000 + "]" * 100_000)
    py = [sys.executable, "-m"]
    return {
        "30000x30000 PNG named .jpg": py + ["flyby", "process", str(fly), "--out",
                                            str(d / "o1"), "--workers", "2"],
        "flight CSV, a 200 KB cell": py + ["flyby", "static", str(fly), "--flight",
                                           str(d / "cell.csv"), "--out", str(d / "o2")],
        "flight CSV, 5000 columns": py + ["flyby", "static", str(fly), "--flight",
                                          str(d / "wide.csv"), "--out", str(d / "o3")],
        "maneuver with pda = 1e308": py + ["flowangles", "calibrate", str(camp), "--out",
                                           str(d / "o4")],
        "picks, a 1e6-element pixel": py + ["flyby", "pick", str(picks), "--list"],
        "picks nested 100000 deep": py + ["flyby", "pick", str(deep), "--list"],
    }


def _run(argv: list[str], log: Path) -> tuple[int, float, float, float, str]:
    """Exit status, peak RSS [MB], wall and CPU time [s] of the child alone (CPU: user +
    system from ``os.wait4``), and its stderr."""
    t0 = time.perf_counter()
    with open(log, "w") as err:
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return (proc.returncode, usage.ru_maxrss / 1024, time.perf_counter() - t0,
            usage.ru_utime + usage.ru_stime, log.read_text().strip())


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv in _cases(Path(tmp)).items():
            code, peak, wall, cpu, err = _run(argv, Path(tmp) / "stderr.txt")
            print(f"{name:28s} exit {code}  peak RSS {peak:5.0f} MB  {wall:4.1f} s wall  "
                  f"{cpu:4.1f} s CPU  "
                  f"message {len(err):4d} chars: {err[:100]}")
            assert "Traceback" not in err, err


if __name__ == "__main__":
    main()
