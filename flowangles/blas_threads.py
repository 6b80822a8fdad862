"""Limit the threads of the BLAS libraries numpy and scipy bundle, for a block of code.

The output error method multiplies many small matrices (a maneuver's sensitivities, some
thousand rows by a dozen columns). A multi-threaded OpenBLAS splits each such product over
its threads; on a machine whose cores are busy the waiting for the second thread costs more
than the product (measured here: 15.6 ms instead of 1.3 ms for a 14000 x 17 Gram matrix at a
load of 4 on 2 cores). :func:`limited_blas_threads` sets the thread count of every OpenBLAS
loaded into the process (found in ``/proc/self/maps``) and restores it afterwards, as
``threadpoolctl`` does; where none is found it does nothing.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["limited_blas_threads"]

_LOCK = threading.Lock()
_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
            "openblas_set_num_threads64_", "openblas_set_num_threads")
_GETTERS = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
            "openblas_get_num_threads64_", "openblas_get_num_threads")
_found: dict[str, tuple | None] = {}


def _libraries() -> list:
    """(get, set) function pairs of the OpenBLAS libraries loaded in this process (the
    process map is read each time: a library loaded later is found too)."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower()
                     and line.split()[-1].startswith("/")}
    except OSError:
        return []
    for path in sorted(paths - set(_found)):
        _found[path] = None
        if not os.path.isfile(path):
            continue
        try:
            lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD if hasattr(os, "RTLD_NOLOAD") else 0)
        except OSError:
            continue
        get = next((getattr(lib, n) for n in _GETTERS if hasattr(lib, n)), None)
        put = next((getattr(lib, n) for n in _SETTERS if hasattr(lib, n)), None)
        if get is not None and put is not None:
            get.restype = ctypes.c_int
            put.argtypes = [ctypes.c_int]
            _found[path] = (get, put)
    return [f for p, f in sorted(_found.items()) if f is not None and p in paths]


@contextmanager
def limited_blas_threads(n: int = 1) -> Iterator[None]:
    """Run the block with at most `n` BLAS threads in every loaded OpenBLAS.

    Parameters
    ----------
    n : int
        Thread count (>= 1).
    """
    if int(n) < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    with _LOCK:
        libs = _libraries()
        before = [get() for get, _ in libs]
        for (_, put), b in zip(libs, before, strict=True):
            if b > n:
                put(int(n))
    try:
        yield
    finally:
        with _LOCK:
            for (_, put), b in zip(libs, before, strict=True):
                if b > n:
                    put(int(b))
