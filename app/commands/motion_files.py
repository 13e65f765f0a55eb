"""`como info | convert | encode | codebook`: reading, converting and parsing motion files."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from como_core.errors import MotionFormatError
from como_core.skeleton import SMPL22


def read_joint_map(value: str) -> dict[str, str]:
    """--joint-map: an inline JSON object ('{"L_knee": "LeftLeg"}') or a file holding one."""
    inline = value.lstrip().startswith("{")
    where = "--joint-map" if inline else value
    try:
        joint_map = json.loads(value if inline else Path(value).read_text())
    except (OSError, ValueError, RecursionError) as exc:  # binary: UnicodeDecodeError; RecursionError: deep JSON
        raise MotionFormatError(where, f"cannot read the joint map ({str(exc)[:200]})") from None
    if not isinstance(joint_map, dict) or not all(isinstance(v, str) for v in joint_map.values()):
        raise MotionFormatError(where, 'a joint map is a JSON object {"L_knee": "LeftLeg", ...}')
    return joint_map


def reader_options(args) -> dict:
    """The motion readers' options from --joint-map and --units (None where not given)."""
    joint_map = read_joint_map(args.joint_map) if getattr(args, "joint_map", None) else None
    return {"joint_map": joint_map, "units": getattr(args, "units", None)}


def load_input(args):
    from como_core.formats import load_motion

    return load_motion(args.input, **reader_options(args))


def rig_option(args, motion) -> str:
    """--rig: "source" (the default for a motion imported from BVH) or "smpl"; a clear error
    for "source" when the motion has no source rig."""
    rig = getattr(args, "rig", None) or ("source" if motion.rig is not None else "smpl")
    if rig == "source" and motion.rig is None:
        raise MotionFormatError("--rig source", "the motion has no source rig (it was not imported "
                                                "from a BVH file): use --rig smpl")
    return rig


def add_rig_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rig", choices=["source", "smpl"],
                   help="BVH output: onto the input's own hierarchy (source, the default for a BVH "
                        "input: its joint names, offsets, channels and frame rate) or SMPL-22 (smpl)")


def cmd_info(args) -> int:
    from como_core.formats import FORMAT_NAMES

    motion = load_input(args)
    prov = motion.provenance
    fmt = FORMAT_NAMES.get(Path(args.input).suffix.lower(), motion.source_format)
    details = [f"{k.replace('_', ' ')}: {v}" for k, v in prov.items()
               if k not in ("format", "source_fps", "source_frames") and v not in ([], "", None)]
    source = ""
    if "source_frames" in prov:
        source = f" (source: {prov['source_frames']} frames at {prov['source_fps']:g} fps)"
    print(f"file:      {args.input}")
    print(f"format:    {fmt}" + (f" ({'; '.join(details)})" if details else ""))
    print(f"skeleton:  {motion.skeleton.name} ({motion.skeleton.num_joints} joints)")
    print(f"frames:    {motion.num_frames} at {motion.fps:g} fps{source}")
    print(f"duration:  {motion.duration:.2f} s")
    if motion.text:
        print(f"text:      {motion.text}")
    if motion.rig is not None:
        rig = motion.rig
        print(f"joint map ({rig.mapping.method}; file joint → canonical joint):")
        print("\n".join(f"  {line}" for line in rig.describe()))
        used = set(rig.mapping.joints.values())
        print(f"  synthesized: {', '.join(rig.mapping.synthesized) or 'none'}; "
              f"ignored: {len(rig.bvh.joints) - len(used)} of {len(rig.bvh.joints)} file joints "
              f"(kept as they are in a same-rig export)")
    return 0


def cmd_convert(args) -> int:
    from como_core.formats import save_motion

    motion = load_input(args)
    options = {"rig": rig_option(args, motion)} if Path(args.output).suffix.lower() == ".bvh" else {}
    save_motion(motion, args.output, features=args.features, **options)
    print(f"wrote {args.output} ({motion.num_frames} frames at {motion.fps:g} fps)")
    return 0


def cmd_encode(args) -> int:
    from como_core import captions, codebook
    from como_core.formats.npz import save_npz
    from como_core.posecodes import encode

    motion = load_input(args)
    if motion.skeleton.name != SMPL22.name:
        raise MotionFormatError(args.input, f"pose codes are measured on SMPL-22 joints; this file holds the "
                                            f"{motion.skeleton.name} skeleton ({motion.skeleton.num_joints} joints)")
    book = codebook.codebook_named(args.codebook)
    levels = encode(motion.joints, book, frame=args.frame)
    khot = book.levels_to_khot(levels)
    if args.output:
        save_npz(motion.with_(levels=levels), args.output, extra={"khot": khot})
    steps = len(levels)
    print(f"{args.input}: {motion.num_frames} frames → {steps} code steps "
          f"({book.num_categories} categories, {book.num_codes} codes)")
    print("\n".join(captions.summarize(levels[:, :codebook.NUM_CATEGORIES])))
    if args.output:
        print(f"wrote {args.output} (levels {levels.shape}, khot {khot.shape})")
    return 0


def cmd_codebook(args) -> int:
    from como_core import codebook

    if args.json:
        print(json.dumps(codebook.codebook_json(), indent=1))
        return 0
    for cat in codebook.codebook_json():
        print(f"{cat['id']:>2}  {cat['name']:<28} {cat['type']:<12} {', '.join(cat['body_parts'])}")
        for code in cat["codes"]:
            print(f"      {code['id']:>3}  {code['meaning']}")
    return 0


def add_input_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="motion file: .bvh, .npz, HumanML3D .npy, DeepMimic .txt")
    p.add_argument("--joint-map", metavar="JSON",
                   help='BVH only: a JSON object (inline, or a file holding it) mapping canonical joints '
                        'to file joints, e.g. \'{"L_knee": "LeftLeg"}\'; overrides the automatic map '
                        'for the joints it names')
    p.add_argument("--units", choices=["m", "dm", "in", "cm", "mm"],
                   help="BVH only: file units (default: guessed from the rig's size)")


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    p = sub.add_parser("info", help="skeleton, frames, fps, duration and source format of a file")
    add_input_arguments(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("convert", help="convert between BVH, NPZ and HumanML3D .npy (by extension)")
    add_input_arguments(p)
    p.add_argument("output", help="output file: .bvh, .npz or .npy")
    p.add_argument("--features", action="store_true",
                   help=".npy output: write the 263-dim features instead of joints")
    add_rig_argument(p)
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser("encode", help="parse a motion into its pose-code grid")
    add_input_arguments(p)
    p.add_argument("-o", "--output", help="write levels (L,70) and khot (L,392) to this .npz")
    p.add_argument("--codebook", choices=["paper", "trajectory"], default="paper",
                   help="the paper's 70 categories (default) or those plus the 4 trajectory ones, "
                        "which the embedded decoder reads (`como decode`)")
    p.add_argument("--frame", choices=["heading", "world"], default="heading",
                   help="measure relative positions in the body's heading frame (default) or world axes")
    p.set_defaults(func=cmd_encode)

    p = sub.add_parser("codebook", help="print the 70 categories and 392 codes")
    p.add_argument("--json", action="store_true", help="machine-readable list of categories")
    p.set_defaults(func=cmd_codebook)
