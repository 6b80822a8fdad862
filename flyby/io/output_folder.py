"""The output folder of a command, checked before the work starts.

A folder or creatable, writable, with some free space; otherwise :class:`OutputFolderError`,
exit status 3 of the command-line tools, as any failure to write the results (full disk, file
size limit, read-only file system: :data:`ENVIRONMENT_ERRNOS`, :data:`WRITE_ERRNOS`).
"""

from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path

__all__ = ["ENVIRONMENT_ERRNOS", "MIN_FREE_BYTES", "WRITE_ERRNOS", "OutputFolderError",
           "check_output_folder", "folder_error"]

MIN_FREE_BYTES = 32 * 1024 * 1024
"""Free space an output folder must have before a command starts [bytes]."""

ENVIRONMENT_ERRNOS = frozenset(getattr(errno, n) for n in (
    "ENOSPC", "EDQUOT", "EROFS", "EFBIG", "EACCES", "EPERM", "ENOTDIR", "EISDIR", "EIO")
    if hasattr(errno, n))
"""Error numbers that, when writing results, are a problem of the environment (exit 3)."""

WRITE_ERRNOS = frozenset(getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EROFS", "EFBIG")
                         if hasattr(errno, n))
"""Error numbers that are a problem of the environment wherever they happen (exit 3)."""


class OutputFolderError(Exception):
    """The output folder cannot take the results (not a folder, not writable, full, locked
    by another run): an environment problem, exit status 3."""

    exit_status = 3


def folder_error(out: Path, what: str, exc: OSError | None = None) -> OutputFolderError:
    """The :class:`OutputFolderError` of folder `out`: `what` went wrong, with `exc`'s reason."""
    why = f": {exc.strerror or exc}" if exc is not None else ""
    return OutputFolderError(f"output folder {out}: {what}{why}")


def check_output_folder(out: str | os.PathLike, min_free: int = MIN_FREE_BYTES) -> Path:
    """Check (and create) the output folder before the work starts.

    It must be a folder or creatable, writable, and have `min_free` bytes free.

    Raises
    ------
    OutputFolderError
        Naming the folder and what is wrong with it.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"output folder {out}: is a file, not a folder")
    if not out.exists():
        for parent in out.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise OutputFolderError(f"output folder {out}: cannot be created, "
                                            f"{parent} is a file")
                break
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise folder_error(out, "cannot be created", exc) from None
    probe = out / f".write_test.{os.getpid()}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            os.write(fd, b"x")
        finally:
            os.close(fd)
    except OSError as exc:
        raise folder_error(out, "is not writable", exc) from None
    finally:
        try:
            probe.unlink()
        except OSError:
            pass
    free = shutil.disk_usage(out).free
    if free < min_free:
        raise OutputFolderError(f"output folder {out}: only {free / 2**20:.1f} MB free, "
                                f"{min_free / 2**20:.0f} MB needed")
    return out
