"""File names made from data, and the paths that files name, kept inside their folder.

:func:`safe_name` makes file names from data (maneuver names, photo names): only
``[A-Za-z0-9_.-]``, no leading dot, bounded length, unique. :func:`inside_folder` resolves a
path a file names (campaign.toml ``file``, photos.csv ``file``) inside its folder or refuses it.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

__all__ = ["inside_folder", "safe_name"]

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def safe_name(text: str, used: set[str] | None = None, max_len: int = 80) -> str:
    """A file-name part made from data: only ``[A-Za-z0-9_.-]``, no leading dot, at most
    `max_len` characters, and not in `used` (which receives it).

    A name that had to be changed, or that collides, gets a short hash of the original text,
    so two different names never give one file. ``safe_name("dyn_01") == "dyn_01"``;
    ``safe_name("a/../../x/evil")`` is ``"a_.._.._x_evil"`` (no separator is left).
    """
    text = str(text)
    s = _UNSAFE.sub("_", text).lstrip(".") or "_"
    digest = hashlib.sha1(text.encode("utf-8")).hexdigest()[:8]
    if len(s) > max_len:
        s = f"{s[:max_len - 9]}_{digest}"
    if used is not None:
        if s in used:
            s = f"{s[:max_len - 9]}_{digest}"
        k = 2
        base = s
        while s in used:
            s = f"{base}_{k}"
            k += 1
        used.add(s)
    return s


def inside_folder(folder: str | os.PathLike, name: str, where: str) -> Path:
    """The path `name` (as written in a file) taken relative to `folder`, refused if it is
    absolute or leaves the folder.

    Relative paths with ``..`` that stay inside are fine (``a/../b.csv``). Symbolic links
    placed in the folder are the user's and are followed. `where` names the file and the
    line for the message (``"campaign.toml: line 12"``).

    Raises
    ------
    ValueError
        Naming `where` and the path.
    """
    p = Path(name)
    if p.is_absolute() or name.startswith(("/", "\\")) or re.match(r"^[A-Za-z]:", name):
        raise ValueError(f"{where}: the path {name!r} is absolute; files must be given "
                         f"relative to the folder {folder} (and lie inside it)")
    parts = os.path.normpath(name.replace("\\", "/")).split(os.sep)
    if parts[0] == ".." or name.strip() in ("", "."):
        raise ValueError(f"{where}: the path {name!r} leaves the folder {folder}; files must "
                         "lie inside it")
    return Path(folder) / name
