"""Flight-data reader/writer: formats, channel maps, unit conversion and every validation."""

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import given, settings
from hypothesis import strategies as st

from flyby.io.flightdata import (
    CANONICAL_CHANNELS,
    ChannelMap,
    ChannelSpec,
    FlightData,
    read_flight_data,
    validate_flight_data,
    write_flight_csv,
)
from flyby.io.tomlfile import MissingFileError

DATA = Path(__file__).parent / "data" / "io"


def csv_file(tmp_path, text, name="m.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def good_channels(n=50, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.02
    return {"t": t, "ax": rng.normal(0, 1, n), "az": -9.81 + rng.normal(0, 0.1, n),
            "q": rng.normal(0, 0.1, n), "theta": rng.normal(0.05, 0.02, n),
            "pst": 9e4 + rng.normal(0, 10, n), "pda": rng.normal(0, 500, n),
            "oat": 280 + rng.normal(0, 1, n)}


# ---------------------------------------------------------------------- canonical CSV

def test_canonical_table_matches_contract():
    assert list(CANONICAL_CHANNELS)[:1] == ["t"]
    assert len(CANONICAL_CHANNELS) == 29
    assert CANONICAL_CHANNELS["pst_nb"][:2] == ("pressure", "Pa")
    assert CANONICAL_CHANNELS["mach"][:2] == ("dimensionless", "-")


def test_write_then_read_canonical(tmp_path):
    ch = good_channels()
    ch["flap"] = np.full(50, 2.0)
    p = write_flight_csv(tmp_path / "a.csv", ch)
    header = p.read_text().splitlines()[0]
    assert header == "t,ax,az,q,theta,pst,pda,oat,flap"
    fd = read_flight_data(p)
    assert fd.path == p and fd.n == 50
    assert fd.duration == pytest.approx(0.98, abs=1e-12)
    assert fd.rate == pytest.approx(50.0, rel=1e-9)
    for k in ch:
        np.testing.assert_allclose(fd[k], ch[k], rtol=1e-9)
    assert "flap" in fd.extra and "flap" not in fd.channels and "flap" in fd
    assert fd.units["pst"] == "Pa" and fd.units["theta"] == "rad"
    assert fd.has("t", "pst") and not fd.has("pst", "pdb")
    assert fd.lines[0] == 2
    with pytest.raises(ValueError, match="read-only"):
        fd["pst"][0] = 1.0


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 25), seed=st.integers(0, 2**31 - 1), precision=st.sampled_from([10, 17]))
def test_csv_round_trip(tmp_path_factory, n, seed, precision):
    rng = np.random.default_rng(seed)
    t = 100.0 + np.cumsum(rng.uniform(0.5, 1.0, n)) * 0.01      # irregular, no gaps
    ch = {"t": t, "pda": rng.normal(0, 1e3, n), "p": rng.normal(0, 1, n),
          "mach": rng.uniform(0.1, 0.5, n), "other": rng.normal(0, 1e-5, n)}
    p = write_flight_csv(tmp_path_factory.mktemp("rt") / "x.csv", ch, precision=precision)
    fd = read_flight_data(p)
    for k, v in ch.items():
        if precision == 17:
            np.testing.assert_array_equal(fd[k], v)            # exact
        else:
            np.testing.assert_allclose(fd[k], v, rtol=1e-9)    # 10 significant digits


def test_header_tolerance(tmp_path):
    text = ("\ufeff# recorder export\n\n t , pda ,theta, note,\n"
            "0.0, 1.0, 0.1, start,\n0.1, 2.0, 0.1, ,\n# pause comment\n0.2, 3.0, 0.1, end,\n")
    fd = read_flight_data(csv_file(tmp_path, text))
    np.testing.assert_array_equal(fd["pda"], [1.0, 2.0, 3.0])
    assert list(fd.extra["note"]) == ["start", "", "end"]      # text column kept as str
    np.testing.assert_array_equal(fd.lines, [4, 5, 7])   # comment, blank, header
    semi = read_flight_data(csv_file(tmp_path, "t;pda\n0;1\n1;2\n", "s.csv"))
    np.testing.assert_array_equal(semi["pda"], [1.0, 2.0])
    ws = read_flight_data(csv_file(tmp_path, "t  pda\n0  1\n1  2\n", "w.txt"))
    np.testing.assert_array_equal(ws["pda"], [1.0, 2.0])


def test_latin1_header(tmp_path):
    p = tmp_path / "l.csv"
    p.write_bytes("t,TEMP_\xb0C\n0,15\n1,16\n".encode("latin-1"))
    fd = read_flight_data(p, {"oat": {"column": "TEMP_\xb0C", "unit": "°C"}})
    np.testing.assert_allclose(fd["oat"], [288.15, 289.15])
    assert fd.names == ("oat", "t")


def test_extra_numeric_column_may_hold_empty_cells(tmp_path):
    fd = read_flight_data(csv_file(tmp_path, "t,flap\n0,1\n1,\n2,3\n"))
    assert fd.extra["flap"].dtype == np.float64
    assert np.isnan(fd.extra["flap"][1])


# ---------------------------------------------------------------------- channel map

def test_channel_map_renames_and_converts(tmp_path):
    text = ("TIME_MS,PDA,THETA,VT,TAT,AZ,PHI\n"
            "0,1.5,2.0,250,15,-1.0,0\n"
            "20,1.7,-3.0,240,16,-1.1,0\n"
            "40,1.9,4.0,230,17,-0.9,0\n")
    cmap = {"t": {"column": "TIME_MS", "unit": "ms"}, "pda": {"column": "PDA", "unit": "hPa"},
            "theta": {"column": "THETA", "unit": "deg"}, "vtas": {"column": "VT", "unit": "kt"},
            "oat": {"column": "TAT", "unit": "degC"}, "az": {"column": "AZ", "unit": "g"},
            "phi": "PHI"}
    fd = read_flight_data(csv_file(tmp_path, text), cmap)
    np.testing.assert_allclose(fd.t, [0.0, 0.02, 0.04], rtol=1e-15)
    np.testing.assert_allclose(fd["pda"], [150.0, 170.0, 190.0], rtol=1e-15)
    np.testing.assert_allclose(fd["theta"], np.radians([2.0, -3.0, 4.0]), rtol=1e-15)
    np.testing.assert_allclose(fd["vtas"], np.array([250, 240, 230]) * 1852 / 3600, rtol=1e-15)
    np.testing.assert_allclose(fd["oat"], [288.15, 289.15, 290.15], rtol=1e-15)
    np.testing.assert_allclose(fd["az"], [-9.80665, -1.1 * 9.80665, -0.9 * 9.80665], rtol=1e-15)
    assert fd.source["pda"] == "column 'PDA' [hPa]"
    assert fd.units == {k: CANONICAL_CHANNELS[k][1] for k in cmap}
    assert not fd.extra


def test_channel_map_unit_only_and_noncanonical(tmp_path):
    text = "t,oat,FLAP\n0,15,10\n1,16,20\n"
    fd = read_flight_data(csv_file(tmp_path, text),
                          {"oat": {"unit": "degC"}, "flap": {"column": "FLAP", "unit": "deg"}})
    np.testing.assert_allclose(fd["oat"], [288.15, 289.15])
    np.testing.assert_allclose(fd["flap"], np.radians([10, 20]))
    assert fd.units["flap"] == "rad"
    raw = read_flight_data(csv_file(tmp_path, text, "n.csv"),
                           {"flap": "FLAP", "oat": {"unit": "degC"}})
    np.testing.assert_array_equal(raw["flap"], [10.0, 20.0])       # no unit: unconverted
    assert raw.units["flap"] == "" and raw.source["flap"] == "column 'FLAP'"


def test_channel_map_parsing():
    m = ChannelMap.from_dict({"theta": {"column": 3, "unit": "degrees"}, "t": 1, "pda": "PDA"})
    assert m["theta"] == ChannelSpec(3, "deg") and m["t"] == ChannelSpec(1, None)
    assert m["pda"].column == "PDA" and len(m) == 3 and "pda" in m
    assert ChannelMap.from_dict(m.to_dict()) == ChannelMap(m.entries, "channel map")
    merged = m.merged({"pda": {"column": "PDA2", "unit": "hPa"}})
    assert merged["pda"] == ChannelSpec("PDA2", "hPa") and merged["t"] == ChannelSpec(1, None)


@pytest.mark.parametrize("d, match", [
    ({"pda": {"column": "X", "units": "hPa"}},
     r"cmap: pda: unknown key 'units'; did you mean 'unit'\?"),
    ({"pda": {"column": 0}}, r"cmap: pda: column must be a column name or a column number "
                             r"counted from 1, got 0"),
    ({"pda": {"column": True}}, "column must be a column name"),
    ({"pda": {"column": "X", "unit": "deg"}},
     r"cmap: pda: channel 'pda' holds a pressure but its unit 'deg' is an angle unit"),
    ({"pda": {"column": "X", "unit": "bogus"}}, r"cmap: pda: unknown unit 'bogus'"),
    ({"pda": "X", "pdb": "X"}, r"cmap: channels 'pda' and 'pdb' both read column 'X'"),
    ({"pda": [1, 2]}, r"cmap: pda: must be \{ column = \.\.\., unit = \.\.\. \}"),
    ({"2x": "X"}, r"channel name must be a word"),
    ([1, 2], r"cmap: must be a table"),
])
def test_channel_map_errors(d, match):
    with pytest.raises(ValueError, match=match):
        ChannelMap.from_dict(d, source="cmap")


def test_mapped_column_missing_or_conflicting(tmp_path):
    p = csv_file(tmp_path, "t,PDA_ALPHA,pda\n0,1,1\n1,2,2\n")
    with pytest.raises(ValueError, match=r"m.csv: channel map: pdb reads column 'PDB_BETA', "
                                         r"which the file does not have"):
        read_flight_data(p, {"pdb": "PDB_BETA"})
    with pytest.raises(ValueError, match=r"did you mean 'PDA_ALPHA'"):
        read_flight_data(p, {"pdb": "PDA_ALPH"})
    with pytest.raises(ValueError, match=r"column 'pda' and channel map's pda = column "
                                         r"'PDA_ALPHA' would both be channel 'pda'"):
        read_flight_data(p, {"pda": "PDA_ALPHA"})
    fd = read_flight_data(p, {"pdb": "pda"})      # the column named pda used as pdb
    assert "pdb" in fd.channels and "pda" not in fd.channels and "PDA_ALPHA" in fd.extra


# ---------------------------------------------------------------------- headerless ASCII

def test_headerless_by_index(tmp_path):
    p = csv_file(tmp_path, "0.00  1013.0  2.0  7\n0.02  1013.5  2.5  7\n0.04 1014 3 7\n", "r.dat")
    fd = read_flight_data(p, {"t": 1, "pst": {"column": 2, "unit": "hPa"},
                              "theta": {"column": 3, "unit": "deg"}})
    np.testing.assert_allclose(fd["pst"], [101300.0, 101350.0, 101400.0])
    np.testing.assert_allclose(fd["theta"], np.radians([2.0, 2.5, 3.0]))
    np.testing.assert_array_equal(fd.extra["column_4"], [7.0, 7.0, 7.0])
    assert fd.source["theta"] == "column 3 [deg]"
    comma = read_flight_data(csv_file(tmp_path, "0,5\n1,6\n", "c.csv"), {"t": 1, "pda": 2})
    np.testing.assert_array_equal(comma["pda"], [5.0, 6.0])


def test_bundled_recorder_fixture():
    fd = read_flight_data(DATA / "recorder.txt",
                          {"t": 1, "pda": {"column": 2, "unit": "mbar"},
                           "q": {"column": 3, "unit": "deg/s"}})
    assert fd.n == 5
    np.testing.assert_allclose(fd["pda"], [120.0, 125.0, 130.0, 128.0, 126.0])
    np.testing.assert_allclose(fd["q"][1], math.radians(1.5))


def test_headerless_errors(tmp_path):
    p = csv_file(tmp_path, "0 1\n1 2\n", "r.dat")
    with pytest.raises(ValueError, match=r"r.dat: has no header row; map channel 't' by column "
                                         r"number"):
        read_flight_data(p, {"t": "TIME"})
    with pytest.raises(ValueError, match=r"r.dat: has no time channel 't' \(columns: "
                                         r"column_1, column_2\)"):
        read_flight_data(p)
    with pytest.raises(ValueError, match=r"channel map: pda = column 3, but the file has 2 "):
        read_flight_data(p, {"t": 1, "pda": 3})


# ---------------------------------------------------------------------- MATLAB

def test_mat_one_matrix(tmp_path):
    m = np.column_stack([np.arange(4) * 0.1, [1.0, 2, 3, 4], [10.0, 11, 12, 13]])
    scipy.io.savemat(tmp_path / "m.mat", {"data": m, "label": "flight 2"})
    fd = read_flight_data(tmp_path / "m.mat", {"t": 1, "pda": {"column": 3, "unit": "kPa"}})
    np.testing.assert_allclose(fd["pda"], [1e4, 1.1e4, 1.2e4, 1.3e4])
    np.testing.assert_array_equal(fd.extra["column_2"], [1.0, 2, 3, 4])
    assert fd.lines is None
    assert "sample 1" in fd.at(0)
    with pytest.raises(ValueError, match=r"m.mat: holds the matrix 'data' \(4 x 3\) and no "
                                         r"named vectors; map its columns by number"):
        read_flight_data(tmp_path / "m.mat")


def test_mat_named_vectors(tmp_path):
    t = np.arange(5) * 0.1
    scipy.io.savemat(tmp_path / "v.mat", {"t": t, "pda": t[:, None] * 2, "THETA": t * 10,
                                          "short": np.ones(3), "n_rec": 5.0})
    fd = read_flight_data(tmp_path / "v.mat", {"theta": {"column": "THETA", "unit": "deg"}})
    np.testing.assert_allclose(fd["pda"], t * 2)
    np.testing.assert_allclose(fd["theta"], np.radians(t * 10))
    assert set(fd.extra) == set()     # 'short' and the scalar are not columns
    with pytest.raises(ValueError, match="need exactly one 2-D matrix"):
        read_flight_data(tmp_path / "v.mat", {"t": 1})
    scipy.io.savemat(tmp_path / "bad.mat", {"t": t, "pda": np.ones(4)})
    with pytest.raises(ValueError, match=r"bad.mat: variable 'pda' has 4 samples, the others 5"):
        read_flight_data(tmp_path / "bad.mat")
    scipy.io.savemat(tmp_path / "text.mat", {"s": "hello", "k": 3.0})
    with pytest.raises(ValueError, match=r"text.mat: holds no numeric arrays"):
        read_flight_data(tmp_path / "text.mat")
    (tmp_path / "junk.mat").write_bytes(b"not a mat file at all" * 10)
    with pytest.raises(ValueError, match=r"junk.mat: cannot be read as a MATLAB file"):
        read_flight_data(tmp_path / "junk.mat")
    (tmp_path / "h5.mat").write_bytes(b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(600))
    with pytest.raises(ValueError, match=r"h5.mat: cannot be read as a MATLAB v7.3 file"):
        read_flight_data(tmp_path / "h5.mat")


# ---------------------------------------------------------------------- validation

@pytest.mark.parametrize("text, match", [
    ("", r"m.csv: is empty"),
    ("# only a comment\n\n", r"m.csv: holds only blank or comment lines"),
    ("t,pda\n", r"m.csv: has a header row but no data rows"),
    ("t,pda\n0,1\n", r"m.csv: has 1 sample\(s\); at least 2 are needed"),
    ("TIME,pda\n0,1\n1,2\n", r"m.csv: has no time channel 't' \(columns: pda, TIME\)"),
    ("t,pda\n0,1\n1,2\n1,3\n", r"m.csv: t is not strictly increasing at line 4 \(t = 1 s\): "
                               r"t = 1 s follows t = 1 s"),
    ("t,pda\n0,1\n1,nan\n2,3\n3,nan\n",
     r"m.csv: channel 'pda' has 2 missing or non-finite value\(s\) \(NaN/inf\), the first at "
     r"line 3 \(t = 1 s\); between t = 1 and 3 s"),
    ("t,pda\n0,1\n1,\n2,3\n", r"m.csv: line 3, column 'pda': empty cell"),
    ("t,pda\n0,1\n1,x1\n2,3\n", r"m.csv: line 3, column 'pda': cannot read 'x1' as a number"),
    ("t,pda,pda\n0,1,1\n1,2,2\n", r"m.csv: line 1: duplicate column name 'pda' \(columns 2 "
                                  r"and 3\)"),
    ("t,,pda\n0,1,1\n1,2,2\n", r"m.csv: line 1: column 2 of the header has no name"),
    ("t,pda\n0,1\n1,2,3\n", r"m.csv: line 3: has 3 fields, expected 2"),
    ("t,pda\n0,1\n0.1,1\n0.2,1\n0.8,1\n0.9,1\n",
     r"m.csv: gap in t of 0.6 s after line 4 \(t = 0.2 s\), 6 times the median step 0.1 s"),
    ("t,pst\n0,1e5\n1,0\n", r"channel 'pst' must be positive \(an absolute pressure \[Pa\]\) but "
                            r"is 0 at line 3"),
    ("t,pst_nb\n0,-3\n1,2\n", r"channel 'pst_nb' must be positive.*gauge or difference "
                              r"pressure"),
    ("t,pst\n0,1013.2\n1,1013.1\n", r"channel 'pst' = 1013.2 Pa at line 2 \(t = 0 s\) is "
                                    r"implausible for an absolute pressure \[Pa\] \(expected "
                                    r"5000 to 120000\); the column may be in another unit: map "
                                    r"it with unit = \"hPa\""),
    ("t,ptot\n0,1e5\n1,1e7\n", r"channel 'ptot' = 1e\+07 Pa at line 3 .* implausible"),
    ("t,oat\n0,15\n1,16\n", r"channel 'oat' = 15 K .* implausible for an absolute "
                            r"temperature \[K\] \(expected 150 to 350\).*unit = \"degC\""),
    ("t,oat\n0,15\n1,-2\n", r"channel 'oat' must be positive.*degrees Celsius: map it with "
                            r"unit = \"degC\""),
    ("t,theta\n0,0.1\n1,5\n", r"channel 'theta' = 5 rad at line 3 \(t = 1 s\) exceeds pi in "
                              r"magnitude; the column may be in degrees: map it with "
                              r"unit = \"deg\""),
    ("t,psi\n0,6.0\n1,7\n", r"channel 'psi' = 7 rad .* exceeds 2 pi"),
    ("t,q\n0,0\n1,20\n", r"channel 'q' = 20 rad/s .* may be in deg/s: map it with "
                         r"unit = \"deg/s\""),
])
def test_validation_errors(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        read_flight_data(csv_file(tmp_path, text))


def test_psi_within_two_pi_and_gap_check_off(tmp_path):
    fd = read_flight_data(csv_file(tmp_path, "t,psi\n0,6.0\n1,-6.2\n"))
    assert fd["psi"][1] == -6.2
    gappy = csv_file(tmp_path, "t,pda\n0,1\n0.1,1\n0.2,1\n5,1\n", "g.csv")
    assert read_flight_data(gappy, max_gap_factor=None).n == 4


def test_allow_nan_for_sparse_channels(tmp_path):
    p = csv_file(tmp_path, "t,gps_n,pst\n0,10,1e5\n1,,1e5\n2,nan,1e5\n3,13,1e5\n")
    with pytest.raises(ValueError, match=r"line 3, column 'gps_n': empty cell"):
        read_flight_data(p)
    fd = read_flight_data(p, allow_nan=["gps_n", "t"])
    np.testing.assert_array_equal(np.isnan(fd["gps_n"]), [False, True, True, False])
    bad_t = FlightData.from_channels({"t": [0.0, np.nan, 2.0]}, validate=False)
    with pytest.raises(ValueError, match=r"channel 't' has 1 missing"):
        validate_flight_data(bad_t, allow_nan=["t"])          # never for t
    inf = FlightData.from_channels({"t": [0.0, 1.0], "gps_n": [0.0, np.inf]}, validate=False)
    with pytest.raises(ValueError, match=r"channel 'gps_n' has 1 missing or non-finite"):
        validate_flight_data(inf, allow_nan=["gps_n"])        # inf is never allowed


def test_missing_file_is_filenotfound_and_valueerror(tmp_path):
    with pytest.raises(MissingFileError, match=r"flight-data file .*nope.csv does not exist"):
        read_flight_data(tmp_path / "nope.csv")
    with pytest.raises(FileNotFoundError):
        read_flight_data(tmp_path / "nope.csv")
    with pytest.raises(ValueError):
        read_flight_data(tmp_path / "nope.csv")
    with pytest.raises(IsADirectoryError, match="is a folder"):
        read_flight_data(tmp_path)


# ---------------------------------------------------------------------- FlightData API

def test_require_names_file_channel_and_analysis(tmp_path):
    p = write_flight_csv(tmp_path / "dyn.csv", {"t": [0, 1], "pda": [1, 2], "PDB": [3, 4]})
    fd = read_flight_data(p)
    fd.require(["t", "pda"], "flow-angle calibration")
    with pytest.raises(ValueError, match=r"file .*dyn.csv: channel 'pdb' is missing; the "
                                         r"analysis 'flow-angle calibration' needs it "
                                         r"\(present: t, pda; other columns: PDB\) "
                                         r"\[pdb: did you mean column 'PDB'\?\]"):
        fd.require(["pda", "pdb"], "flow-angle calibration")
    with pytest.raises(ValueError, match=r"channels 'q', 'r' are missing; .* needs them"):
        fd.require(["q", "r"], "kinematics")


def test_select_and_from_channels():
    fd = FlightData.from_channels(good_channels(100))
    sub = fd.select(0.5, 1.0)
    assert sub.n == 26 and sub.t[0] == pytest.approx(0.5) and sub.t[-1] == pytest.approx(1.0)
    assert set(sub.channels) == set(fd.channels)
    with pytest.raises(ValueError, match=r"flight data: the window t = \[5, 6\] s holds 0 "
                                         r"samples; the data span t = \[0, 1.98\] s"):
        fd.select(5.0, 6.0)
    with pytest.raises(ValueError, match=r"needs t0 < t1"):
        fd.select(1.0, 0.5)
    with pytest.raises(KeyError, match="no channel or column 'pdb'"):
        fd["pdb"]
    bad = FlightData.from_channels({"t": [0.0, 1.0], "pst": [1e5, np.nan]}, validate=False)
    with pytest.raises(ValueError, match=r"flight data: channel 'pst' has 1 missing"):
        validate_flight_data(bad)
    with pytest.raises(ValueError, match=r"channel 'pst' has shape \(3,\), t has 2 samples"):
        FlightData.from_channels({"t": [0.0, 1.0], "pst": [1e5, 1e5, 1e5]})


def test_write_flight_csv_errors(tmp_path):
    with pytest.raises(ValueError, match="channels need 't'"):
        write_flight_csv(tmp_path / "x.csv", {"pda": [1, 2]})
    with pytest.raises(ValueError, match=r"channel 'pda' has shape \(3,\), t has 2 samples"):
        write_flight_csv(tmp_path / "x.csv", {"t": [0, 1], "pda": [1, 2, 3]})
    with pytest.raises(ValueError, match="precision must be an integer in 1..17, got 30"):
        write_flight_csv(tmp_path / "x.csv", {"t": [0, 1]}, precision=30)
    with pytest.raises(ValueError, match="bad column name 'a,b'"):
        write_flight_csv(tmp_path / "x.csv", {"t": [0, 1], "a,b": [0, 1]})
    assert not (tmp_path / "x.csv").exists()
    fd = FlightData.from_channels(good_channels(10))
    again = read_flight_data(write_flight_csv(tmp_path / "fd.csv", fd, precision=17))
    for k in fd.channels:
        np.testing.assert_array_equal(again[k], fd[k])
