"""The command-line frame shared by ``flyby`` and ``flowangles``.

Each subcommand is a module with ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``. Input errors (:class:`ValueError`, :class:`FileNotFoundError`) are
printed as one plain line naming what was wrong (cut to
:data:`flyby.io.input_limits.MAX_MESSAGE_CHARS` characters), and the process exits with status 2;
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

EXIT_STATUS_EPILOG = """\
exit status:
  0  success
  1  the computation failed (the estimation did not converge or is not plausible;
     its results are written all the same, saying so)
  2  bad input: the message names the file, line, channel, path or argument
  3  environment problem: the output folder is a file, cannot be created, is not
     writable, has too little free space or is locked by another run of the same
     command, or the disk filled while writing; checked before the work starts, and
     the previous results in the folder are kept as they were

Results are written as one unit: into a staging folder beside them, moved into place
at the end, manifest_<command>.json (inputs and files with their SHA-256) written last."""


def build_parser(prog: str, description: str, version: str,
                 command_modules: Sequence[str]) -> argparse.ArgumentParser:
    """Parser with one subcommand per module of `command_modules`."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--version", action="version", version=f"{prog} {version}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_modules:
        mod = importlib.import_module(name)
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.__doc__,
                           epilog=getattr(mod, "EPILOG", EXIT_STATUS_EPILOG),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def run_cli(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    from flyby.io.input_limits import clip
    from flyby.io.result_set import WRITE_ERRNOS, OutputFolderError

    def error(exc: BaseException, status: int) -> int:
        print(f"{parser.prog} {args.command}: error: {clip(str(exc))}", file=sys.stderr)
        return status

    try:
        return int(args._run(args) or 0)
    except OutputFolderError as exc:
        return error(exc, 3)
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError,
            NotADirectoryError) as exc:
        return error(exc, 2)
    except MemoryError:
        return error(MemoryError("out of memory (an input larger than this machine can "
                                 "hold?)"), 3)
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:   # full disk, file size limit, read-only
            raise
        return error(exc, 3)
    except KeyboardInterrupt:
        print(f"{parser.prog} {args.command}: interrupted", file=sys.stderr)
        return 130
