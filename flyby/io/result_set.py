"""Results written as one unit: staging folder, lock, manifest written last, roll-forward.

Every command that writes results (``flyby process``, ``flyby static``, ``flowangles
calibrate``, ``windbox``, ``diagnose``, ``report``) shares one output folder with the other
commands of the chain, so a command's results cannot be one folder renamed into place.
Instead, per command ``C`` in the output folder ``DIR``:

``DIR/.C.lock``
    held (``fcntl.flock``) for the whole run: a second run of ``C`` into ``DIR`` is refused
    at its start with a message naming the first (pid, start time).
``DIR/.C.staging/``
    every file of the run is written here first; a killed run leaves only this folder,
    which the next run of ``C`` removes (the results in ``DIR`` are untouched).
``DIR/.C.commit/``
    the staging folder renamed, with the manifest inside: the commit point. Its files are
    then moved into ``DIR`` one by one, the files of the previous run of ``C`` that this run
    did not write are removed, and the manifest is moved last. A run killed during these
    moves is completed ("rolled forward") by the next run of ``C`` or by the next reader.
``DIR/manifest_C.json``
    command, command line, campaign (name, path, SHA-256), the input files with their
    SHA-256, the files of this run with their SHA-256, software version, time.

A reader (:func:`check_result_file`, :func:`verify`) therefore sees either the old complete
set or the new complete one: a file whose SHA-256 is not its manifest's is refused. The
output folder is checked before the work starts (a folder or creatable, writable, some free
space): :class:`OutputFolderError`, exit status 3 of the command-line tools, as any failure to
write the results (full disk, file size limit, read-only file system).

The output folder's check is :mod:`flyby.io.output_folder`, the names of files made from data
and the paths files name inside their folder :mod:`flyby.io.file_names`; their names are
importable from here too.
"""

from __future__ import annotations

import fcntl
import fnmatch
import hashlib
import json
import os
import re
import shutil
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from flyby.io.atomic import read_json
from flyby.io.file_names import inside_folder, safe_name
from flyby.io.output_folder import (
    ENVIRONMENT_ERRNOS,
    MIN_FREE_BYTES,
    WRITE_ERRNOS,
    OutputFolderError,
    check_output_folder,
    folder_error,
)

__all__ = ["ENVIRONMENT_ERRNOS", "MIN_FREE_BYTES", "WRITE_ERRNOS", "OutputFolderError",
           "ResultMismatchError", "ResultSet", "check_output_folder", "check_result_file",
           "exclusive", "inside_folder", "manifest_path", "read_manifest", "recover", "safe_name",
           "same_campaign", "sha256_file", "verify"]

MANIFEST_FORMAT = "airdata result manifest"

# The files each command owns in its output folder (globs, relative): files of these names
# that a run of the command did not write are removed at its commit (results of an older
# version without manifest, figures of maneuvers no longer in the campaign).
OWNED = {
    "calibrate": ("estimates.json", "fit_timehistories.npz", "fit_*.png", "overview.png",
                  "sideslips.png", "k_vs_mach.png"),
    "windbox": ("windbox.json", "windbox_timehistories.npz", "windbox_*.png"),
    "diagnose": ("diagnosis.json", "diagnosis_*.png"),
    "report": ("report.html", "report.pdf"),
    "process": ("flybys.csv", "flybys_details.json", "overlays/*_overlay.jpg"),
    "simulate": ("truth.json", "campaign/campaign.toml", "campaign/*.csv", "flyby/site.toml",
                 "flyby/photos.csv", "flyby/*.jpg"),
    "intrinsics": (),
    "static": ("position_error.json", "heights_by_source.*", "static_pressures.*",
               "position_error_noseboom.*", "position_error_basic.*"),
}


class ResultMismatchError(ValueError):
    """A result file that is not the one its manifest names (another run, edited, or from
    another campaign): bad input, exit status 2."""


def manifest_path(folder: str | os.PathLike, command: str) -> Path:
    """``folder/manifest_<command>.json``."""
    return Path(folder) / f"manifest_{command}.json"


def sha256_file(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# ----------------------------------------------------------------------------- locking

class _Lock:
    """An exclusive ``fcntl.flock`` on ``DIR/.<command>.lock``."""

    def __init__(self, out: Path, command: str):
        self.path = out / f".{command}.lock"
        self.command = command
        self.fd: int | None = None

    def acquire(self, timeout: float = 0.0) -> bool:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        t_end = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= t_end:
                    os.close(fd)
                    return False
                time.sleep(0.05)
        self.fd = fd
        return True

    def note_owner(self) -> None:
        if self.fd is None:
            return
        now = datetime.now(UTC).replace(microsecond=0).isoformat()
        text = f"pid {os.getpid()}, started {now}"
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, text.encode(), 0)

    def owner(self) -> str:
        try:
            return self.path.read_text(encoding="utf-8", errors="replace").strip() or "unknown"
        except OSError:
            return "unknown"

    def release(self) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


# ----------------------------------------------------------------------------- commit

def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _files_under(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def _roll_forward(out: Path, command: str) -> bool:
    """Complete a commit whose staging folder was renamed to ``.<command>.commit``.

    Idempotent: run again after a kill at any point it completes the same moves. Call with
    the command's lock held. True if there was a commit to complete.
    """
    commit = out / f".{command}.commit"
    if not commit.is_dir():
        return False
    manifest = commit / manifest_path(out, command).name
    if manifest.is_file():
        doc = json.loads(manifest.read_text(encoding="utf-8"))
        obsolete_file = commit / ".obsolete.json"
        obsolete = (json.loads(obsolete_file.read_text(encoding="utf-8"))
                    if obsolete_file.is_file() else [])
        manifest_path(out, command).unlink(missing_ok=True)   # readers: "being replaced"
        files = list(doc.get("files", {}))
        for rel in files:
            src = commit / rel
            if src.is_file():
                dst = out / rel
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
        for rel in obsolete:
            if rel not in files:
                (out / rel).unlink(missing_ok=True)
        _fsync_dir(out)
        os.replace(manifest, manifest_path(out, command))
        _fsync_dir(out)
    shutil.rmtree(commit, ignore_errors=True)
    return True


def _remove_stale(out: Path, command: str, names: Iterable[str]) -> None:
    """Remove what a killed run of `command` left: its staging folder and hidden temporary
    files of its result names (``.<name>.*.tmp``, from older versions)."""
    shutil.rmtree(out / f".{command}.staging", ignore_errors=True)
    pats = [f".{Path(n).name}.*.tmp" for n in names] + \
           [f".{Path(p).name}.*.tmp" for p in OWNED.get(command, ())]
    for sub in {out, *(out / Path(p).parent for p in OWNED.get(command, ()))}:
        if not sub.is_dir():
            continue
        for p in sub.iterdir():
            if p.name.startswith(".") and p.name.endswith(".tmp") and p.is_file() and \
                    any(fnmatch.fnmatchcase(p.name, pat) for pat in pats):
                p.unlink(missing_ok=True)


@contextmanager
def exclusive(folder: str | os.PathLike, command: str, min_free: int = MIN_FREE_BYTES
              ) -> Iterator[Path]:
    """Hold `command`'s lock on `folder` (checked first, :func:`check_output_folder`) for a
    session that saves as it goes (``flyby pick``: the picks file after every change), so
    that a second session cannot overwrite what the first saved.

    Raises
    ------
    OutputFolderError
        When the folder cannot take the results, or another session holds the lock.
    """
    out = check_output_folder(folder, min_free)
    lock = _Lock(out, command)
    try:
        got = lock.acquire()
    except OSError as exc:
        raise folder_error(out, f"cannot create the lock file {lock.path.name}", exc) from None
    if not got:
        raise OutputFolderError(f"output folder {out}: another run of {command!r} is writing "
                                f"into it ({lock.owner()}); close it first")
    try:
        lock.note_owner()
        yield out
    finally:
        lock.release()


def recover(folder: str | os.PathLike, command: str, timeout: float = 30.0) -> bool:
    """Complete an interrupted commit of `command` in `folder`, if there is one.

    Takes the command's lock (waiting up to `timeout` s for a run that is committing right
    now). True if the folder is now consistent (nothing pending).
    """
    out = Path(folder)
    if not (out / f".{command}.commit").is_dir():
        return True
    lock = _Lock(out, command)
    try:
        if not lock.acquire(timeout):
            return False
    except OSError:
        return False
    try:
        _roll_forward(out, command)
    except OSError:
        return False
    finally:
        lock.release()
    return True


class ResultSet:
    """The results of one run of a command, written as one unit into `out`.

    Use as a context manager around the computation and the writing::

        with ResultSet(out, "calibrate", software="flowangles 0.1.0", argv=argv,
                       campaign=campaign.path, campaign_name=campaign.name) as rs:
            rs.add_inputs({"maneuver:dyn_01": path, ...})
            ...compute...
            write_calibration(rs.staging, ...)     # every file into the staging folder
        # committed here: the files in `out`, manifest_calibrate.json last

    With `replace_previous` False, the files of the previous run that this one does not
    write are kept (``flyby intrinsics``: one file per camera in one folder).

    Entering checks the folder (:func:`check_output_folder`), takes the lock (refused with
    :class:`OutputFolderError` when another run of the command holds it), completes an
    interrupted commit and removes what a killed run left. Leaving with an exception
    removes the staging folder and leaves the previous results as they were; an
    :class:`OSError` while writing becomes an :class:`OutputFolderError`.
    """

    def __init__(self, out: str | os.PathLike, command: str, *, software: str = "",
                 argv: Sequence[str] | None = None, campaign: str | os.PathLike | None = None,
                 campaign_name: str | None = None, min_free: int = MIN_FREE_BYTES,
                 replace_previous: bool = True):
        if not re.fullmatch(r"[a-z][a-z0-9_]*", command):
            raise ValueError(f"command must be a plain lower-case name, got {command!r}")
        self.out = Path(out)
        self.command = command
        self.software = software
        self.argv = list(argv) if argv is not None else None
        self.campaign = None if campaign is None else Path(campaign)
        self.campaign_name = campaign_name
        self.min_free = min_free
        self.replace_previous = replace_previous
        self.inputs: dict[str, Path] = {}
        self.staging = self.out / f".{command}.staging"
        self.manifest: dict | None = None
        self._lock = _Lock(self.out, command)
        self._t0 = datetime.now(UTC)

    # -- inputs and names
    def add_inputs(self, inputs: Mapping[str, str | os.PathLike | None]) -> None:
        """Record input files by role (their SHA-256 goes into the manifest); None skipped."""
        for role, p in inputs.items():
            if p is not None:
                self.inputs[str(role)] = Path(p)

    def final(self, path: str | os.PathLike) -> Path:
        """Where a file written into the staging folder will be after the commit."""
        p = Path(path)
        try:
            return self.out / p.relative_to(self.staging)
        except ValueError:
            return p

    def finals(self, paths: Mapping[str, Any]) -> dict[str, Any]:
        """:meth:`final` of each path value of a mapping (other values kept)."""
        return {k: self.final(v) if isinstance(v, os.PathLike) else v for k, v in paths.items()}

    # -- protocol
    def __enter__(self) -> ResultSet:
        check_output_folder(self.out, self.min_free)
        try:
            got = self._lock.acquire()
        except OSError as exc:
            raise folder_error(self.out, f"cannot create the lock file {self._lock.path.name}",
                             exc) from None
        if not got:
            raise OutputFolderError(
                f"output folder {self.out}: another run of {self.command!r} is writing into "
                f"it ({self._lock.owner()}); wait for it to finish or choose another --out")
        try:
            self._lock.note_owner()
            _roll_forward(self.out, self.command)
            _remove_stale(self.out, self.command, ())
            self.staging.mkdir()
        except OSError as exc:
            self._lock.release()
            raise folder_error(self.out, "cannot prepare the results", exc) from None
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc is None:
                try:
                    self._commit()
                except OSError as err:
                    shutil.rmtree(self.staging, ignore_errors=True)
                    raise folder_error(self.out, "the results could not be written (the "
                                     "previous results are kept)", err) from err
                return False
            shutil.rmtree(self.staging, ignore_errors=True)
            if isinstance(exc, OSError) and not isinstance(exc, FileNotFoundError) and (
                    exc.errno in ENVIRONMENT_ERRNOS or _under(exc.filename, self.staging)):
                raise folder_error(self.out, "the results could not be written (the "
                                 "previous results are kept)", exc) from exc
            return False
        finally:
            self._lock.release()

    def _commit(self) -> None:
        names = _files_under(self.staging)
        for rel in names:
            if rel in (".obsolete.json",) or rel.startswith("manifest_"):
                raise ValueError(f"result file name {rel!r} is reserved for the manifests")
        files = {rel: {"sha256": sha256_file(self.staging / rel),
                       "size": (self.staging / rel).stat().st_size} for rel in names}
        old = read_manifest(self.out, self.command, complete=False)
        obsolete = set(old.get("files", {})) if old and self.replace_previous else set()
        for pat in OWNED.get(self.command, ()) if self.replace_previous else ():
            obsolete.update(p.relative_to(self.out).as_posix() for p in self.out.glob(pat)
                            if p.is_file())
        obsolete -= set(files)
        doc = {"format": MANIFEST_FORMAT, "version": 1, "command": self.command,
               "argv": self.argv, "software": self.software,
               "campaign": self._campaign_entry(),
               "inputs": [self._input_entry(r, p) for r, p in self.inputs.items()],
               "files": files,
               "started": self._t0.replace(microsecond=0).isoformat(),
               "created": datetime.now(UTC).replace(microsecond=0).isoformat(),
               "pid": os.getpid()}
        _write_synced(self.staging / ".obsolete.json",
                      json.dumps(sorted(obsolete), indent=1).encode())
        _write_synced(self.staging / manifest_path(self.out, self.command).name,
                      (json.dumps(doc, indent=2) + "\n").encode())
        _fsync_dir(self.staging)
        commit = self.out / f".{self.command}.commit"
        shutil.rmtree(commit, ignore_errors=True)
        os.replace(self.staging, commit)                     # the commit point
        _fsync_dir(self.out)
        _roll_forward(self.out, self.command)
        self.manifest = doc

    def _campaign_entry(self) -> dict | None:
        if self.campaign is None:
            return None
        p = self.campaign
        entry: dict[str, Any] = {"name": self.campaign_name, "path": str(p.resolve())}
        if p.is_file():
            entry["sha256"] = sha256_file(p)
        return entry

    def _input_entry(self, role: str, p: Path) -> dict:
        entry: dict[str, Any] = {"role": role, "path": str(p.resolve())}
        if self.campaign is not None:
            base = self.campaign.parent if self.campaign.suffix else self.campaign
            try:
                entry["relative"] = p.resolve().relative_to(base.resolve()).as_posix()
            except ValueError:
                pass
        if p.is_file():
            entry["sha256"] = sha256_file(p)
            entry["size"] = p.stat().st_size
        return entry


def _under(filename: Any, folder: Path) -> bool:
    if not filename:
        return False
    try:
        Path(os.fsdecode(filename)).resolve().relative_to(folder.resolve())
        return True
    except (ValueError, TypeError):
        return False


def _write_synced(path: Path, data: bytes) -> None:
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


# ----------------------------------------------------------------------------- readers

def read_manifest(folder: str | os.PathLike, command: str, complete: bool = True
                  ) -> dict | None:
    """The manifest of `command`'s results in `folder` (None if there is none).

    With `complete`, an interrupted commit is completed first (see :func:`recover`).
    """
    folder = Path(folder)
    if complete:
        recover(folder, command)
    p = manifest_path(folder, command)
    if not p.is_file():
        return None
    try:      # bounded: size, nesting, arrays (flyby.io.atomic.read_json)
        doc = read_json(p, "manifest")
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT else None


def verify(folder: str | os.PathLike, command: str) -> list[str]:
    """Problems of `command`'s results in `folder` against their manifest (empty: the set
    is complete and every file is the manifest's); ``["no manifest"]`` when there is none."""
    folder = Path(folder)
    doc = read_manifest(folder, command)
    if doc is None:
        return ["no manifest"]
    problems = []
    for rel, e in doc.get("files", {}).items():
        p = folder / rel
        if not p.is_file():
            problems.append(f"{rel}: missing")
        elif sha256_file(p) != e.get("sha256"):
            problems.append(f"{rel}: not the file of this manifest (SHA-256 differs)")
    return problems


def same_campaign(recorded: Mapping | None, campaign: str | os.PathLike | None) -> bool:
    """Whether a manifest's ``campaign`` entry names the file `campaign` (the same path, or
    a copy with the same SHA-256); True when either is unknown."""
    if campaign is None or not recorded:
        return True
    current = Path(campaign)
    if str(current.resolve()) == recorded.get("path"):
        return True
    return bool(recorded.get("sha256")) and current.is_file() and \
        sha256_file(current) == recorded["sha256"]


def check_result_file(path: str | os.PathLike, command: str,
                      campaign: str | os.PathLike | None = None) -> dict | None:
    """Check a result file against the manifest of `command` beside it.

    Returns the manifest when it lists the file and the file is the one it lists; None when
    there is no manifest of `command` beside the file (results from elsewhere: not checked).
    A manifest that cannot be read (damaged, or not a manifest) is refused.
    With `campaign` (its ``campaign.toml``), the manifest must name that campaign.

    Raises
    ------
    ResultMismatchError
        The manifest does not list the file, or lists other bytes for it (the file was
        written by another run, or changed since), or names another campaign; naming the
        file and the manifest.
    """
    path = Path(path)
    doc = read_manifest(path.parent, command)
    mpath = manifest_path(path.parent, command)
    if doc is None:
        if mpath.is_file():     # ours are written whole (renamed): damaged or not ours
            raise ResultMismatchError(f"{path}: the manifest beside it, {mpath}, cannot be "
                                      f"read as a manifest of {command}; run {command} again")
        return None
    entry = doc.get("files", {}).get(path.name)
    if entry is None:
        raise ResultMismatchError(f"{path}: not among the files of {mpath} (written by "
                                  f"another run?); run {command} again")
    if sha256_file(path) != entry.get("sha256"):
        raise ResultMismatchError(f"{path}: not the file {mpath} lists (SHA-256 differs: "
                                  f"changed or written by another run since); run {command} "
                                  "again")
    if not same_campaign(doc.get("campaign"), campaign):
        rec = doc.get("campaign") or {}
        raise ResultMismatchError(f"{path}: computed for another campaign ({rec.get('name')!r}, "
                                  f"{rec.get('path')}), not {Path(campaign).resolve()}; run "
                                  f"{command} for this campaign, or give the right file")
    return doc
