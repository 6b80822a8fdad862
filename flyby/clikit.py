"""The command-line frame shared by ``flyby`` and ``flowangles``.

Each subcommand is a module with ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``. Input errors (:class:`ValueError`, :class:`FileNotFoundError`) are
printed as one plain line naming what was wrong, and the process exits with status 2;
a computation that did not succeed exits with status 1; a problem of the environment (the
output folder is a file, not writable, full, locked by another run; a full disk or a file
size limit while writing) exits with status 3.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

__all__ = ["EXIT_STATUS_EPILOG", "build_parser", "run_cli"]

EXIT_STATUS_EPILOG = ("exit status: 0 success; 1 the computation failed (estimation not "
                      "converged or not plausible); 2 bad input (the message names the file, "
                      "line, channel or argument); 3 environment problem (output folder not "
                      "a folder, not writable, full, locked by another run; disk full while "
                      "writing): nothing of this run is left in the output folder.")


def build_parser(prog: str, description: str, version: str,
                 command_modules: Sequence[str]) -> argparse.ArgumentParser:
    """Parser with one subcommand per module of `command_modules`."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--version", action="version", version=f"{prog} {version}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_modules:
        mod = importlib.import_module(name)
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.__doc__,
                           epilog=getattr(mod, "EPILOG", None),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def run_cli(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    from flyby.result_set import WRITE_ERRNOS, OutputFolderError

    try:
        return int(args._run(args) or 0)
    except OutputFolderError as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 3
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:   # full disk, file size limit, read-only
            raise
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"{parser.prog} {args.command}: interrupted", file=sys.stderr)
        return 130
