"""The refits of a diagnosis step side by side, in worker processes.

A step of :func:`flowangles.diagnosis.diagnose` refits the whole model once with each of its
most significant candidates (and their collinear partners); the refits are independent of
each other, each an output error fit from the current estimates (a warm start) and the
standard deviations under the noise floor. :class:`RefitPool` runs them in ``workers``
processes forked from the diagnosing one once the data and the noise draws exist: the workers
inherit them (nothing of the data is sent), a refit sends back its
:class:`~flowangles.estimation.output_error.OutputErrorResult` and its noise-floor standard
deviations, and this process rebuilds the refit's model (cheap). The Monte Carlo draws of the
input noise (:func:`~flowangles.estimation.imu_noise.input_noise_outputs`) are shared among the
workers alike. Each computation is the same, with single-threaded BLAS, in a
worker as here: the results equal those of serial runs (tested). With ``workers=1``, a batch of
one, or off Linux (no ``fork`` on Windows; on macOS forking a process that has used the system's
frameworks is unsafe): here, one after another.
"""

from __future__ import annotations

import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from flowangles.diagnosis.effect_models import EffectModel
from flowangles.diagnosis.steps import Fit, fit_spec, floor_std
from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.estimation.imu_noise import input_noise_outputs

__all__ = ["RefitPool"]

_STATE: dict = {}   # what the forked workers inherit: data, draws, max_iter


def _refit(job):
    """In a worker: the fit of `spec` from `start`, its result and noise-floor std."""
    spec, start = job
    with limited_blas_threads(1):
        f = fit_spec(_STATE["data"], spec, start, _STATE["max_iter"], keep=True)
        return f.result, floor_std(f, _STATE["data"], _STATE["draws"])


def _job(k: int):
    """In a worker: job `k` of the function :meth:`RefitPool.map_forked` forked it with."""
    with limited_blas_threads(1):
        return _STATE["job"](k)


def _noise(job):
    """In a worker: the draws `keep` of the input-noise output perturbations."""
    spec, theta_base, start, n_draws, seed, keep = job
    with limited_blas_threads(1):
        return input_noise_outputs(_STATE["data"], spec, theta_base, start, n_draws, seed,
                                   keep).astype(np.float32)


class RefitPool:
    """Refits of candidates at a fit, in `workers` processes (context manager).

    Parameters
    ----------
    workers : int
        Processes (1: refits in this process).
    """

    def __init__(self, workers: int = 1) -> None:
        if int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers!r}")
        self.workers = int(workers)
        self._pool: ProcessPoolExecutor | None = None
        self._state = None

    def __enter__(self) -> RefitPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self, data, draws, max_iter: int) -> None:
        """The data, noise draws (or None) and iteration limit of every refit; the workers
        are forked at the first batch of two or more."""
        self.close()
        self._state = (data, draws, int(max_iter))
        if self.workers > 1 and sys.platform.startswith("linux"):
            _STATE.update(data=data, draws=draws, max_iter=int(max_iter))
            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("fork"))

    def noise_outputs(self, data, spec, theta_base, start: dict, n_draws: int,
                      seed: int) -> np.ndarray:
        """:func:`~flowangles.estimation.imu_noise.input_noise_outputs` of `data`, the draws shared
        among the workers (forked for it; :meth:`start` forks them again with the draws).

        Kept in single precision (float32): they are held through the whole diagnosis (48 draws
        of every output sample, 170 MB instead of 340 on the 40-maneuver campaign) and enter
        only the noise-floor covariances, as sums over draws, where a relative rounding of
        6e-8 is far below their Monte Carlo scatter (1/sqrt(2 * 47), 10 %)."""
        self.start(data, None, 1)
        if self._pool is None:
            return input_noise_outputs(data, spec, theta_base, start, n_draws,
                                       seed).astype(np.float32)
        k = -(-int(n_draws) // self.workers)
        keeps = [range(i, min(i + k, int(n_draws))) for i in range(0, int(n_draws), k)]
        parts = self._pool.map(_noise, [(spec, theta_base, start, n_draws, seed, keep)
                                        for keep in keeps])
        return np.concatenate(list(parts), axis=0, dtype=np.float32)

    def map_forked(self, fn, n: int) -> list:
        """``[fn(0), ..., fn(n - 1)]``, in `workers` processes forked for it: they inherit
        `fn` and what it refers to (the score step's Jacobian: nothing of it is sent), only
        the job's index goes out and its result comes back. Here, one after another, when
        there are not two workers or not two jobs (or off Linux)."""
        return self.start_forked(fn, n)()

    def start_forked(self, fn, n: int):
        """:meth:`map_forked` started: the workers forked and at work while this process goes
        on; returns the callable that waits for the list of results (one after another,
        here, when called, where :meth:`map_forked` would not fork)."""
        n = int(n)
        if self.workers < 2 or n < 2 or not sys.platform.startswith("linux"):
            return lambda: [fn(k) for k in range(n)]
        _STATE["job"] = fn
        ex = ProcessPoolExecutor(min(self.workers, n), mp_context=mp.get_context("fork"))
        try:
            results = ex.map(_job, range(n))   # the workers fork here, with `fn`
        except BaseException:
            ex.shutdown(cancel_futures=True)
            raise
        finally:
            _STATE.pop("job", None)

        def collect() -> list:
            try:
                return list(results)
            finally:
                ex.shutdown(cancel_futures=True)
        return collect

    @property
    def parallel(self) -> bool:
        """Whether the work goes to worker processes."""
        return self._pool is not None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None
        _STATE.clear()

    def refits(self, fit: Fit, jobs) -> list[tuple[Fit, object]]:
        """For each ``(candidate, start values)`` of `jobs`, in order: the :class:`Fit` of
        `fit`'s model plus the candidate and its noise-floor standard deviations."""
        if self._state is None:
            raise ValueError("RefitPool.start must give the data before refits")
        data, draws, max_iter = self._state
        specs = [(fit.spec.plus(c), start) for c, start in jobs]
        if self._pool is None or len(specs) < 2:
            out = []
            for spec, start in specs:
                f = fit_spec(data, spec, start, max_iter, keep=True)
                out.append((f, floor_std(f, data, draws)))
            return out
        done = list(self._pool.map(_refit, specs))
        return [(Fit(spec, EffectModel(data, spec, start), res), std)
                for (spec, start), (res, std) in zip(specs, done, strict=True)]
