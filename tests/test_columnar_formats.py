"""Flight data in MATLAB v7.3 (HDF5) and Parquet files: the same channels as the CSV they
were written from, the channel map and the checks applied alike, and bad files named."""

from __future__ import annotations

import numpy as np
import pytest

from flyby.io.flightdata import read_flight_data

h5py = pytest.importorskip("h5py")          # the formats extra (in the test extra)
pq = pytest.importorskip("pyarrow.parquet")
pa = pytest.importorskip("pyarrow")

N = 200
T = np.arange(N) / 50.0
THETA_DEG = 2.0 + np.sin(T)
PDA = 120.0 + 30.0 * np.cos(T)


def write_mat73(path, variables: dict) -> None:
    """A file as MATLAB's save -v7.3 writes it: the 512-byte text header in the HDF5
    user block, each variable a root dataset with its MATLAB_class, column-major (an N x C
    MATLAB matrix is a C x N dataset), a struct as a group."""
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, v in variables.items():
            if isinstance(v, dict):
                g = f.create_group(name)
                g.attrs["MATLAB_class"] = np.bytes_("struct")
                for k, x in v.items():
                    g.create_dataset(k, data=np.atleast_2d(x))
                continue
            # a MATLAB column vector (N x 1) is a 1 x N dataset
            d = f.create_dataset(name, data=np.asarray(v, dtype=float)[None, :])
            d.attrs["MATLAB_class"] = np.bytes_("double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 22 2026 HDF5 schema"
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02IM")


def test_mat73_named_vectors_read_like_v5(tmp_path):
    write_mat73(tmp_path / "m.mat", {"t": T, "THETA": THETA_DEG, "pda": PDA,
                                     "info": {"rate": np.array([50.0])}})
    fd = read_flight_data(tmp_path / "m.mat", {"theta": {"column": "THETA", "unit": "deg"}})
    np.testing.assert_allclose(fd.t, T)
    np.testing.assert_allclose(fd["theta"], np.radians(THETA_DEG))
    np.testing.assert_allclose(fd["pda"], PDA)


def test_mat73_matrix_columns_by_number(tmp_path):
    m = np.column_stack([T, THETA_DEG, PDA])                 # MATLAB: N x 3, samples in rows
    with h5py.File(tmp_path / "x.mat", "w", userblock_size=512) as f:
        f.create_dataset("data", data=m.T).attrs["MATLAB_class"] = np.bytes_("double")
    with open(tmp_path / "x.mat", "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file".ljust(116))
    fd = read_flight_data(tmp_path / "x.mat", {"t": 1, "theta": {"column": 2, "unit": "deg"},
                                               "pda": 3})
    np.testing.assert_allclose(fd["theta"], np.radians(THETA_DEG))
    np.testing.assert_allclose(fd["pda"], PDA)


def test_parquet_columns_by_name_with_units(tmp_path):
    table = pa.table({"TIME": T, "pitch_deg": THETA_DEG, "pda": PDA,
                      "label": ["a"] * N, "n": np.arange(N, dtype=np.int32)})
    pq.write_table(table, tmp_path / "f.parquet")
    fd = read_flight_data(tmp_path / "f.parquet", {"t": "TIME", "theta": {
        "column": "pitch_deg", "unit": "deg"}})
    np.testing.assert_allclose(fd.t, T)
    np.testing.assert_allclose(fd["theta"], np.radians(THETA_DEG))
    np.testing.assert_allclose(fd["pda"], PDA)
    np.testing.assert_allclose(fd.extra["n"], np.arange(N))
    assert "label" not in fd.extra                           # text columns are not read


def test_the_checks_apply_and_bad_files_are_named(tmp_path):
    pq.write_table(pa.table({"t": T[::-1].copy(), "pda": PDA}), tmp_path / "back.parquet")
    with pytest.raises(ValueError, match=r"back.parquet.*t"):
        read_flight_data(tmp_path / "back.parquet")
    pq.write_table(pa.table({"t": T}), tmp_path / "p.parquet")
    with pytest.raises(ValueError, match=r"p.parquet: a Parquet table has named columns; map "
                                         r"pda by name"):
        read_flight_data(tmp_path / "p.parquet", {"pda": 2})
    (tmp_path / "junk.pq").write_bytes(b"PAR1" + b"\x00" * 100)
    with pytest.raises(ValueError, match=r"junk.pq: cannot be read as a Parquet table"):
        read_flight_data(tmp_path / "junk.pq")
    write_mat73(tmp_path / "short.mat", {"t": T, "pda": PDA[:10]})
    with pytest.raises(ValueError, match=r"short.mat: variable 'pda' has 10 samples"):
        read_flight_data(tmp_path / "short.mat")
