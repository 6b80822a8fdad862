"""Flight data in the binary formats labs keep: MATLAB v7.3 (HDF5) and Parquet.

Both give columns for :func:`flyby.io.flightformats.assemble`, as the text and MATLAB v5
readers do, so the channel map, the units and every check of
:func:`flyby.io.flightdata.read_flight_data` apply unchanged.

* MATLAB v7.3 (``save(..., '-v7.3')``): an HDF5 file behind a 512-byte MATLAB header. Each
  variable is a dataset at the root with a ``MATLAB_class`` attribute, stored column-major:
  an N x C matrix of MATLAB is a C x N dataset, transposed back here. Numeric variables are
  read (double, single, integers, logical); structs, cells and strings are skipped. Read
  with h5py (the ``formats`` extra).
* Parquet (``.parquet``, ``.pq``): a table whose numeric columns are read by name (pandas'
  ``to_parquet``, pyarrow, polars, Spark write it). Read with pyarrow (the ``formats``
  extra).

Sizes are read from the file's own metadata (dataset shapes, the Parquet footer) before any
value is, and refused beyond :data:`flyby.io.input_limits.MAX_MAT_ELEMENTS` numbers.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from flyby.io.channelmap import ChannelMap
from flyby.io.flightformats import columns_from_arrays
from flyby.io.input_limits import MAX_COLUMNS, MAX_MAT_ELEMENTS, check_size

__all__ = ["PARQUET_SUFFIXES", "read_mat73", "read_parquet"]

PARQUET_SUFFIXES = (".parquet", ".pq")
EXTRA = "pip install 'airdata-calibration[formats]'"
_NUMERIC_CLASSES = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32",
                    "int64", "uint64", "logical"}


def _library(name: str, path: Path):
    try:
        return __import__(name)
    except ImportError:
        raise ValueError(f"file {path}: reading it needs {name} ({EXTRA})") from None


def read_mat73(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns of a MATLAB v7.3 file and how many are addressed by number."""
    h5py = _library("h5py", path)
    check_size(path, "MATLAB file")
    try:
        with h5py.File(path, "r") as f:
            names = []
            for k, d in f.items():
                if not isinstance(d, h5py.Dataset) or k.startswith("#"):
                    continue                      # structs, cells, MATLAB's #refs#
                cls = d.attrs.get("MATLAB_class", b"double")
                cls = cls.decode() if isinstance(cls, bytes) else str(cls)
                if cls in _NUMERIC_CLASSES and d.dtype.kind in "fiub" and d.size > 1:
                    names.append(k)
            n = sum(math.prod(f[k].shape) for k in names)
            if n > MAX_MAT_ELEMENTS:
                raise ValueError(f"its variables hold {n} numbers, more than the "
                                 f"{MAX_MAT_ELEMENTS} accepted")
            arrays = {k: np.asarray(f[k][()], dtype=float).T for k in names}
    except ValueError as exc:
        raise ValueError(f"file {path}: cannot be read as a MATLAB v7.3 file ({exc})") from None
    except Exception as exc:             # h5py raises OSError, KeyError ... for a bad file
        raise ValueError(f"file {path}: cannot be read as a MATLAB v7.3 file "
                         f"({type(exc).__name__}: {exc})") from None
    return columns_from_arrays(path, arrays, cmap)


def read_parquet(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns of a Parquet table (numeric columns, by name); none addressed by number."""
    _library("pyarrow", path)
    import pyarrow.parquet as pq

    check_size(path, "Parquet file")
    by_number = [k for k, s in cmap.entries.items() if isinstance(s.column, int)]
    if by_number:
        raise ValueError(f"file {path}: a Parquet table has named columns; map "
                         f"{', '.join(by_number)} by name in [channels], not by number")
    try:
        pf = pq.ParquetFile(path)
        meta = pf.metadata
        if meta.num_columns > MAX_COLUMNS or meta.num_rows * meta.num_columns > \
                MAX_MAT_ELEMENTS:
            raise ValueError(f"{meta.num_rows} rows x {meta.num_columns} columns, more than "
                             f"the {MAX_MAT_ELEMENTS} numbers accepted")
        schema = pf.schema_arrow
        import pyarrow.types as pt

        numeric = [f.name for f in schema if pt.is_floating(f.type) or pt.is_integer(f.type)
                   or pt.is_boolean(f.type)]
        table = pf.read(columns=numeric)
    except ValueError as exc:
        raise ValueError(f"file {path}: cannot be read as a Parquet table ({exc})") from None
    except Exception as exc:             # pyarrow's ArrowInvalid, OSError ... for a bad file
        raise ValueError(f"file {path}: cannot be read as a Parquet table "
                         f"({type(exc).__name__}: {exc})") from None
    columns: list[tuple[str | None, Any]] = []
    for name in numeric:
        col = table.column(name).to_numpy(zero_copy_only=False)
        columns.append((str(name), np.asarray(col, dtype=float)))
    if not columns:
        raise ValueError(f"file {path}: holds no numeric columns")
    return columns, 0
