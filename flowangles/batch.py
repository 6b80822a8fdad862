"""Many campaigns, or many seeds, at once: the chain (or one step) run on a Dask cluster.

A test programme is many flights, a fleet many aircraft, a Monte Carlo proof many seeds.
:func:`run_parallel` maps a function over items on ``dask.distributed``: a ``LocalCluster``
of worker processes on this machine by default (one thread each, one BLAS thread each), or a
running scheduler by address. It returns one :class:`ItemOutcome` per item, in the items'
order, whatever order they finish in; an item that raises is an outcome with its error, the
others go on. ``serial=True`` runs the same function in this process, one item after the
other (the reference the parallel results are compared with, and the way without Dask).

:func:`plan_jobs` and :func:`run_campaign` are the campaign jobs of ``flowangles batch``:
each runs a command of the chain (or the whole chain) exactly as a user types it, into its
own folder ``OUT/<campaign>/``, with its console output in ``OUT/<campaign>/batch.log``, and
reads the headline numbers back from the result files for the summary table.

Dask is the engine (the ``batch`` extra of ``pyproject.toml``: ``pip install
'airdata-calibration[batch]'``); no scheduling is done here.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flowangles.calibration.estimates_file import read_estimates
from flowangles.diagnosis.results_file import read_diagnosis
from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.windbox.results_file import read_windbox
from flyby.io.result_set import safe_name

__all__ = ["STEPS", "CampaignJob", "CampaignOutcome", "ItemOutcome", "plan_jobs",
           "run_campaign", "run_parallel"]

STEPS = ("calibrate", "windbox", "diagnose", "chain")
"""What ``flowangles batch --step`` runs on each campaign (``chain``: every step of
:func:`flowangles.pipeline.calibration_steps`, the report included)."""

EXTRA = "pip install 'airdata-calibration[batch]'"


@dataclass(frozen=True)
class ItemOutcome:
    """What one item of :func:`run_parallel` gave: its `value`, or the `error` it raised
    (``"TypeName: message"``), and the wall time it took [s]."""

    index: int
    value: Any = None
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


def _timed(fn: Callable, index: int, item: Any) -> ItemOutcome:
    t0 = time.perf_counter()
    try:
        with limited_blas_threads(1):
            value = fn(item)
    except Exception as exc:                   # an item's failure is its outcome, not ours
        return ItemOutcome(index, None, f"{type(exc).__name__}: {exc}",
                           time.perf_counter() - t0)
    return ItemOutcome(index, value, None, time.perf_counter() - t0)


def _client(scheduler: str | None, workers: int | None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise RuntimeError(f"the parallel runs need dask.distributed: {EXTRA} (or run with "
                           "--serial)") from None
    if scheduler:
        return Client(scheduler, timeout="30s"), None
    n = workers or os.cpu_count() or 1
    # ":0": the scheduler's HTTP server on a free port (None still tries 8787 and fails
    # when another cluster holds it)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_parallel(fn: Callable[[Any], Any], items: Sequence[Any], *,
                 scheduler: str | None = None, workers: int | None = None,
                 serial: bool = False, progress: Callable[[ItemOutcome, int, int], None]
                 | None = None) -> list[ItemOutcome]:
    """``fn(item)`` for every item, in worker processes; outcomes in the items' order.

    Parameters
    ----------
    fn : callable
        A function of one item; it and its items are sent to the workers (pickled).
    items : sequence
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a LocalCluster.
    workers : int, optional
        Worker processes of the LocalCluster (default: the number of cores).
    serial : bool
        Run here, one item after the other, without Dask.

    The workers are new processes that import the caller's main module: a script calling this
    must do so under ``if __name__ == "__main__":`` (as with :mod:`multiprocessing`).
    progress : callable, optional
        ``progress(outcome, done, total)`` as each item finishes.

    Examples
    --------
    >>> from flowangles.batch import run_parallel
    >>> [o.value for o in run_parallel(abs, [-1, 2, -3], serial=True)]
    [1, 2, 3]
    """
    items = list(items)
    outcomes: list[ItemOutcome | None] = [None] * len(items)

    def record(o: ItemOutcome, done: int) -> None:
        outcomes[o.index] = o
        if progress is not None:
            progress(o, done, len(items))

    if serial or not items:
        for i, item in enumerate(items):
            record(_timed(fn, i, item), i + 1)
        return list(outcomes)
    from distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        futures = [client.submit(_timed, fn, i, item, pure=False)
                   for i, item in enumerate(items)]
        for done, fut in enumerate(as_completed(futures), start=1):
            try:
                o = fut.result()
            except Exception as exc:           # a worker lost: the item failed, not the batch
                o = ItemOutcome(futures.index(fut), None, f"{type(exc).__name__}: {exc}")
            record(o, done)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return list(outcomes)


# ----------------------------------------------------------------------------- campaigns


@dataclass(frozen=True)
class CampaignJob:
    """One campaign of a batch: its folder, the step, and where its results go."""

    name: str
    campaign_dir: Path
    out_dir: Path
    step: str
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class CampaignOutcome:
    """What a campaign's step gave: its exit status (0 success, 1 failed computation, 2 bad
    input, 3 environment; per command), the last line it wrote to stderr, and the
    headline numbers read back from its result files (``{name: (value, std)}``)."""

    name: str
    step: str
    status: int
    message: str = ""
    results: dict[str, tuple[float, float | None]] = field(default_factory=dict)
    findings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.status == 0


def plan_jobs(campaign_dirs: Sequence[str | os.PathLike], out: str | os.PathLike, step: str,
              args: Sequence[str] = ()) -> list[CampaignJob]:
    """One job per campaign folder; names from the folders, made safe and unique.

    Raises
    ------
    ValueError
        Naming the argument: an unknown step, no campaign, or a folder without
        ``campaign.toml``.
    """
    if step not in STEPS:
        raise ValueError(f"--step: {step!r} is not one of {', '.join(STEPS)}")
    if not campaign_dirs:
        raise ValueError("CAMPAIGN_DIR: no campaign folder given")
    used: set[str] = set()
    jobs = []
    for d in campaign_dirs:
        d = Path(d)
        folder = d.parent if d.name == "campaign.toml" else d
        if not (folder / "campaign.toml").is_file():
            raise ValueError(f"CAMPAIGN_DIR {d}: no campaign.toml there")
        label = folder.name if folder.name != "campaign" else f"{folder.parent.name}"
        name = safe_name(label or "campaign", used)
        jobs.append(CampaignJob(name, folder, Path(out) / name, step, tuple(args)))
    return jobs


def _steps(job: CampaignJob):
    from flowangles.pipeline import Step, calibration_steps

    if job.step != "chain":
        return [Step(job.step, job.step, "flowangles",
                     [job.step, str(job.campaign_dir), "--out", str(job.out_dir), *job.args])]
    flyby = job.campaign_dir.parent / "flyby"
    return calibration_steps(job.campaign_dir, job.out_dir,
                             flyby if (flyby / "site.toml").is_file() else None,
                             report_out=job.out_dir)


_HEADLINE = {"estimates.json": ("", ("K_alpha", "K_beta", "f_alpha", "f_beta", "bias_pda",
                                     "bias_pdb", "tau_alpha", "tau_beta")),
             "windbox.json": ("windbox ", ("C_A1", "C_B1"))}


def _headline(out: Path) -> tuple[dict[str, tuple[float, float | None]], tuple[str, ...],
                                  tuple[str, ...]]:
    """The headline numbers and the diagnosis' findings of a job's result files, each read by
    its one checked reader (``read_estimates``, ``read_windbox``, ``read_diagnosis``); third,
    the readers' errors (a file that is there but not what the contract says)."""
    res: dict[str, tuple[float, float | None]] = {}
    findings: tuple[str, ...] = ()
    errors: list[str] = []
    readers = {"estimates.json": read_estimates, "windbox.json": read_windbox}
    for fname, (prefix, names) in _HEADLINE.items():
        if (out / fname).is_file():
            try:
                params = readers[fname](out / fname).parameters
            except ValueError as exc:
                errors.append(str(exc))
                continue
            res.update({prefix + n: (params[n].value, params[n].std) for n in names
                        if n in params})
    if (out / "diagnosis.json").is_file():
        try:
            diag = read_diagnosis(out / "diagnosis.json")
        except ValueError as exc:
            errors.append(str(exc))
        else:
            findings = tuple(f.effect + (f" on {f.channel}" if f.channel else "")
                             for f in diag.findings)
    return res, findings, tuple(errors)


def run_campaign(job: CampaignJob) -> CampaignOutcome:
    """Run the job's step(s) as the commands a user types; console output to
    ``batch.log`` in the job's folder. Never raises for the campaign's own failures."""
    from flowangles.pipeline import run_steps

    job.out_dir.mkdir(parents=True, exist_ok=True)
    log = io.StringIO()
    err = io.StringIO()
    status = 0
    try:
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(err):
            done = run_steps(_steps(job), stop_on_error=False, log=print)
        status = max(done.values(), default=1)
    except Exception as exc:                    # a traceback of ours: reported, not raised
        err.write(f"{type(exc).__name__}: {exc}\n")
        status = 1
    (job.out_dir / "batch.log").write_text(log.getvalue() + err.getvalue(), encoding="utf-8")
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    results, findings, errors = _headline(job.out_dir)
    if errors:          # a step that exited 0 but left a file against the contract failed
        status, lines = status or 1, [*lines, *errors]
    return CampaignOutcome(job.name, job.step, status, lines[-1] if lines else "", results,
                           findings)
