"""`como`: the command-line front end. Every command is a thin call into como_core / engine.

Each command group is one module of app/commands with its parsers and handlers; this module only
assembles them and turns failures into one line and an exit code. The studio has its own entry
point, `como-studio` (app/studio/main.py)."""

from __future__ import annotations

import argparse
import functools
import shutil
import sys
import traceback

from app.commands import bench, data, editing, evaluation, generation, motion_files, train
from como_core.errors import CheckpointError, MotionFormatError

# help lists them in this order
COMMAND_GROUPS = (motion_files, generation, data, train, evaluation, editing, bench)


@functools.cache
def _help_formatter():
    """HelpFormatter at the terminal's width, asked once: argparse makes a formatter for every
    add_argument (to check its metavar) and each would ask again (a third of building the parser)."""
    return functools.partial(argparse.HelpFormatter, width=max(shutil.get_terminal_size().columns - 2, 11))


class _Parser(argparse.ArgumentParser):
    """ArgumentParser with _help_formatter; subcommand parsers are made of the same class."""

    def __init__(self, *args, formatter_class=None, **kwargs):
        super().__init__(*args, formatter_class=formatter_class or _help_formatter(), **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="como", description="CoMo: pose-code motion tools.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in COMMAND_GROUPS:
        group.register(sub)
    return parser


# Failures that are the input's or the system's, not the program's: one line, exit 2.
EXPECTED = (MotionFormatError, CheckpointError, OSError)
BUG_EXIT = 70   # EX_SOFTWARE: an internal error
BUG_REPORT = ("this is a bug in CoMo Studio, not a problem with your input: please report it on the "
              "project's issue tracker (README, \"Reporting a bug\") with the command and the trace below")


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # `como codebook | head`
        return 0
    except EXPECTED as exc:
        print(f"como: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("como: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001  (anything else is ours to fix: say so, and how to report it)
        print(f"como: internal error: {type(exc).__name__}: {_one_line(exc)}\n{BUG_REPORT}", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
        return BUG_EXIT


if __name__ == "__main__":
    sys.exit(main())
