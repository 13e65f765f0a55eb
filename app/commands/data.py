"""`como data build`: the training dataset cache from the Bandai, DeepMimic and HumanML3D data."""

from __future__ import annotations

import sys
from pathlib import Path

from como_core.errors import MotionFormatError


def cmd_data_build(args) -> int:
    from como_core.training.dataset import BuildInputs, build_dataset, default_data_dir, describe

    inputs = BuildInputs.shared_defaults(Path(args.shared) if args.shared else None)
    if args.bandai:
        inputs.bandai = [Path(p) for p in args.bandai]
    if args.no_bandai:
        inputs.bandai = []
    if args.deepmimic:
        inputs.deepmimic = Path(args.deepmimic)
    if args.no_deepmimic:
        inputs.deepmimic = None
    inputs.humanml3d = [Path(p) for p in args.humanml3d]
    inputs.cache_dir = Path(args.cache) if args.cache else None
    for p in inputs.bandai + inputs.humanml3d + ([inputs.deepmimic] if inputs.deepmimic else []):
        if not p.exists():
            raise MotionFormatError(p, "no such file or folder")
    if not (inputs.bandai or inputs.deepmimic or inputs.humanml3d):
        raise MotionFormatError("como data build", "no inputs (the shared data folder was not "
                                "found; pass --bandai, --deepmimic or --humanml3d)")
    out = Path(args.out) if args.out else default_data_dir()
    try:
        manifest = build_dataset(out, inputs, force=args.force, workers=args.workers)
    except (OSError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    print(f"dataset: {out}")
    print("\n".join(describe(manifest)))
    return 0


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    p = sub.add_parser("data", help="build the training dataset cache")
    data_sub = p.add_subparsers(dest="data_command", required=True, metavar="ACTION")
    p = data_sub.add_parser("build", help="import Bandai, DeepMimic and HumanML3D/KIT-layout data "
                                          "into a dataset cache (reused when the inputs are unchanged)")
    p.add_argument("--out", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--humanml3d", metavar="DIR", action="append", default=[],
                   help="a HumanML3D-layout folder (new_joints/, new_joint_vecs/, texts/, "
                        "train/val/test.txt); repeatable")
    p.add_argument("--bandai", metavar="TAR", action="append",
                   help="a Bandai .tar.xz archive; repeatable (default: the shared data's)")
    p.add_argument("--deepmimic", metavar="DIR", help="folder of DeepMimic humanoid3d_*.txt clips "
                                                      "(default: the shared data's)")
    p.add_argument("--no-bandai", action="store_true", help="leave the Bandai archives out")
    p.add_argument("--no-deepmimic", action="store_true", help="leave the DeepMimic clips out")
    p.add_argument("--shared", metavar="DIR", help="the shared data folder (default: found)")
    p.add_argument("--cache", metavar="DIR",
                   help="where archives are extracted (default: ~/.cache/como/bandai)")
    p.add_argument("--workers", type=int, default=1, help="import processes (default 1)")
    p.add_argument("--force", action="store_true", help="rebuild even if the inputs are unchanged")
    p.set_defaults(func=cmd_data_build)
