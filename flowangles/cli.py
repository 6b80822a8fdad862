"""``flowangles``: five-hole probe calibration by flight-path reconstruction."""

from __future__ import annotations

from collections.abc import Sequence

from flowangles import __version__
from flyby.clikit import build_parser, run_cli

COMMANDS = [
    "flowangles.commands.simulate",
    "flowangles.commands.calibrate",
    "flowangles.commands.demo",
    "flowangles.commands.report",
    "flowangles.commands.windbox",
    "flowangles.commands.diagnose",
    "flowangles.commands.batch",
    "flowangles.commands.spans",
]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser("flowangles", __doc__, __version__, COMMANDS)
    return run_cli(parser, argv)
