"""`como-studio [FILE] [--screenshot PNG] [--size WxH] [--script PY]`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from como_core.paths import REFERENCE_SAMPLE as DEFAULT_SAMPLE


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 1280x720, got {text!r}") from None
    if not (320 <= w <= 8192 and 240 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {w}x{h} is outside 320x240 .. 8192x8192")
    return w, h


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="como-studio", description="CoMo Studio: edit motion with pose codes and language")
    p.add_argument("file", nargs="?", help="a .bvh, .npz, HumanML3D .npy, DeepMimic .txt or .como file "
                                           "(default: the bundled HumanML3D sample)")
    p.add_argument("--screenshot", metavar="PNG", help="render until the scene is ready, save a screenshot, exit")
    p.add_argument("--size", type=_size, default=(1600, 900), metavar="WxH", help="window size (default 1600x900)")
    p.add_argument("--script", metavar="PY", help="drive the studio with a script's run(studio, driver) generator")
    p.add_argument("--max-fps", type=float, default=60.0,
                   help="pace the UI to this many frames per second (default 60; 0: as fast as it goes)")
    p.add_argument("--no-autosave", action="store_true", help="do not autosave (and offer no recovery)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    path = Path(args.file) if args.file else DEFAULT_SAMPLE
    from .window import WindowError

    try:
        from .app import Studio

        headless = bool(args.screenshot or args.script)
        studio = Studio(path, size=args.size, visible=not headless, autosave=not args.no_autosave and not headless,
                        recover=not headless, max_fps=args.max_fps)
    except WindowError as exc:
        print(f"como-studio: error: {exc}", file=sys.stderr)
        return 2
    if args.screenshot:
        from .automation import screenshot

        print(f"wrote {screenshot(studio, args.screenshot)}")
        return 0
    if args.script:
        from .automation import run_script

        run_script(studio, args.script)
        return 0
    studio.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
