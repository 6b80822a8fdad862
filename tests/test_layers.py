"""The layers of design.md, as the README's layout table assigns them, hold in the imports.

The README's table ("Layout") puts every module of both packages in one room: physics and
models, estimators, simulation, io, plotting, report, commands. A module may import its own
room and the rooms below it, never one above (an estimator that writes files, io that draws):

    models < estimators < simulation = io < plotting < report < commands

The test reads the table (so a module not in it fails: the table is the map a newcomer reads;
a subpackage stands as ``name/``, one of its modules elsewhere as ``name.module``)
and the import graph of tests/test_import_graph.py (imports inside functions count). The
upward imports that stand today are listed in :data:`KNOWN_UPWARD`, each with why it is there
and what removes it; a new one fails, and so does an entry once it is gone (strike it off).
"""

from __future__ import annotations

import re
from pathlib import Path

from test_import_graph import import_graph, module_files

ROOT = Path(__file__).resolve().parents[1]
RANK = {"physics, models": 0, "estimators": 1, "simulation": 2, "io": 2, "plotting": 3,
        "report": 4, "commands": 5}

#: None left (issue 16 removed the last five); a new one fails the test.
KNOWN_UPWARD: set[tuple[str, str]] = set()


def layout() -> dict[str, str]:
    """Module (or package) name -> its room, from the README's layout table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("| | `flyby/` | `flowangles/` |")
    rows = text[start:text.index("\n\n", start)].splitlines()[2:]
    rooms: dict[str, str] = {}
    for row in rows:
        room, *cells = (c.strip() for c in row.strip().strip("|").split("|"))
        for pkg, cell in zip(("flyby", "flowangles"), cells, strict=True):
            for name in re.findall(r"`([a-z_][a-z_.]*)/?`", re.sub(r"\([^()]*\)", "", cell)):
                rooms[f"{pkg}.{name}"] = room
    return rooms


def room_of(module: str, rooms: dict[str, str]) -> str | None:
    parts = module.split(".")
    for k in range(len(parts), 1, -1):
        if ".".join(parts[:k]) in rooms:
            return rooms[".".join(parts[:k])]
    return None


def _ours(module: str) -> bool:
    last = module.split(".")[-1]
    return module.count(".") >= 1 and not last.startswith("_")


def test_every_module_has_a_room_and_every_room_entry_a_module():
    rooms, mods = layout(), module_files()
    assert set(RANK) == set(rooms.values())
    missing = sorted(m for m in mods if _ours(m) and room_of(m, rooms) is None)
    assert not missing, f"modules the README's layout table does not place: {missing}"
    ghosts = sorted(n for n in rooms if n not in mods)
    assert not ghosts, f"the README's layout table names modules that do not exist: {ghosts}"


def test_no_import_reaches_a_room_above():
    rooms, mods = layout(), module_files()
    upward = set()
    for a, targets in import_graph(mods).items():
        ra = room_of(a, rooms)
        for b in targets:
            rb = room_of(b, rooms)
            if ra and rb and RANK[rb] > RANK[ra]:
                upward.add((a, b))
    new = sorted(upward - KNOWN_UPWARD)
    assert not new, f"imports into a room above ({', '.join(f'{a} -> {b}' for a, b in new)})"
    gone = sorted(KNOWN_UPWARD - upward)
    assert not gone, f"upward imports removed: strike them off KNOWN_UPWARD: {gone}"
