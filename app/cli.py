"""`como`: the command-line front end. Every command is a thin call into como_core / engine."""

from __future__ import annotations

import argparse
import sys

from app.commands import editing, evaluation, models, motion_files
from como_core.errors import CheckpointError, MotionFormatError

COMMAND_FAMILIES = (motion_files, models, evaluation, editing)   # help lists them in this order


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="como", description="CoMo: pose-code motion tools.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for family in COMMAND_FAMILIES:
        family.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (MotionFormatError, CheckpointError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `como codebook | head`
        return 0


if __name__ == "__main__":
    sys.exit(main())
