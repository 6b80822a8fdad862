"""``flyby``: tower-flyby photogrammetry and static pressure position error."""

from __future__ import annotations

from collections.abc import Sequence

from flyby import __version__
from flyby.clikit import build_parser, run_cli

COMMANDS = [
    "flyby.commands.process",
    "flyby.commands.pick",
    "flyby.commands.intrinsics",
    "flyby.commands.static",
    "flyby.commands.atmosphere",
]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser("flyby", __doc__, __version__, COMMANDS)
    return run_cli(parser, argv)
