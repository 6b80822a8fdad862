"""flybys.csv round trip and validation."""

import math

import pytest

from flyby.io.flybys_file import FLYBYS_COLUMNS, FlybyRow, read_flybys_csv, write_flybys_csv


def test_round_trip(tmp_path):
    rows = [FlybyRow("a.png", "east", 101.25, 45.123, 0.21, 3.0, 0.4, "auto", 12, 0.35, "ok"),
            FlybyRow("b.png", "west", 102.5, status="aircraft not found", method="auto")]
    path = write_flybys_csv(tmp_path / "flybys.csv", rows)
    assert path.read_text().splitlines()[0] == ",".join(FLYBYS_COLUMNS)
    back = read_flybys_csv(path)
    assert back[0] == rows[0]
    assert back[1].status == "aircraft not found" and math.isnan(back[1].height_m)
    assert back[0].photo_height().height_m == pytest.approx(45.123)


def test_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="run `flyby process` first"):
        read_flybys_csv(tmp_path / "none.csv")
    p = tmp_path / "bad.csv"
    p.write_text("file,camera,time\na.png,east,1\n")
    with pytest.raises(ValueError, match="missing column"):
        read_flybys_csv(p)
    p.write_text(",".join(FLYBYS_COLUMNS) + "\na.png,east,1,x,0.2,,,auto,3,,ok\n")
    with pytest.raises(ValueError, match="line 2: height_m must be a number"):
        read_flybys_csv(p)
