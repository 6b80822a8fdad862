"""Limit the threads of the BLAS libraries numpy and scipy bundle, for a block of code.

The output error method multiplies many small matrices (a maneuver's sensitivities, some
thousand rows by a dozen columns). A multi-threaded OpenBLAS splits each such product over
its threads; on a machine whose cores are busy the waiting for the second thread costs more
than the product (measured here: 15.6 ms instead of 1.3 ms for a 14000 x 17 Gram matrix at a
load of 4 on 2 cores). :func:`limited_blas_threads` sets the thread count of every BLAS loaded
into the process for the block and restores it afterwards: threadpoolctl does the work (it
finds OpenBLAS, MKL and BLIS however they were loaded), this module only names the policy.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["limited_blas_threads"]


@contextmanager
def limited_blas_threads(n: int = 1) -> Iterator[None]:
    """Run the block with at most `n` BLAS threads in every loaded BLAS library.

    Parameters
    ----------
    n : int
        Thread count (>= 1).

    Examples
    --------
    >>> import numpy as np
    >>> with limited_blas_threads(1):
    ...     float((np.ones((3, 3)) @ np.ones(3))[0])
    3.0
    """
    if int(n) < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=int(n), user_api="blas"):
        yield
