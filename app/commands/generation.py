"""`como generate | decode | package-default`: motions from text or from a code grid with the
embedded models, and trained checkpoints packaged as those models."""

from __future__ import annotations

from pathlib import Path

from app.commands.motion_files import add_rig_argument
from como_core.errors import MotionFormatError
from como_core.paths import MODELS


def cmd_generate(args) -> int:
    from como_core.formats import save_motion
    from como_core.generation import generate_motions, load_models, parse_keywords

    try:
        keywords = parse_keywords(args.keyword)
    except ValueError as exc:
        raise MotionFormatError("--keyword", str(exc)) from None
    if args.side_contrast < 0:
        raise MotionFormatError("--side-contrast", f"{args.side_contrast}: the scale must be 0 or more (0: off)")
    if args.path_emphasis < 0:
        raise MotionFormatError("--path-emphasis", f"{args.path_emphasis}: the factor must be 0 or more "
                                                   "(1: the path guided as the rest)")
    if args.guidance < 0:
        raise MotionFormatError("--guidance", f"{args.guidance}: the scale must be 0 or more "
                                              "(1: no guidance)")
    out = Path(args.output)
    if out.suffix.lower() not in (".bvh", ".npz"):
        raise MotionFormatError(out, "write .bvh or .npz")
    if args.rig == "source":
        raise MotionFormatError("--rig source", "a generated motion has no source rig: use --rig smpl")
    options = {"rig": "smpl"} if out.suffix.lower() == ".bvh" else {}
    models = load_models(args.models)
    motions = generate_motions(models, args.text, keywords=keywords, seconds=args.seconds,
                               num_samples=args.num_samples, temperature=args.temperature,
                               top_k=args.top_k, seed=args.seed, guidance=args.guidance,
                               side_contrast=args.side_contrast, path_emphasis=args.path_emphasis)
    for k, motion in enumerate(motions):
        path = out if len(motions) == 1 else out.with_name(f"{out.stem}_{k}{out.suffix}")
        save_motion(motion, path, **options)
        print(f"wrote {path} ({motion.num_frames} frames, {motion.duration:.1f} s, "
              f"{len(motion.levels)} code steps)")
    return 0


# --conform: decode_levels' conformance passes (models.decoder.CONFORM_PASSES)
DECODE_CONFORM = {"all": True, "poses": ("poses",), "turns": ("turns",), "none": False}


def cmd_decode(args) -> int:
    from como_core.formats import save_motion
    from como_core.formats.npz import load_levels
    from como_core.generation import DEFAULT_MODEL_DIR
    from como_core.models.decoder import load_decoder
    from como_core.motion import CANONICAL_FPS, Motion

    out = Path(args.output)
    if out.suffix.lower() not in (".bvh", ".npz"):
        raise MotionFormatError(out, "write .bvh or .npz")
    levels = load_levels(args.grid)
    decoder = load_decoder(Path(args.models or DEFAULT_MODEL_DIR) / "decoder")
    codebook = decoder.codebook
    if levels.shape[1] != codebook.num_categories:
        raise MotionFormatError(f"{args.grid} [levels]", f"{levels.shape[1]} categories per step; the decoder "
                                f"reads {codebook.num_categories} ({decoder.config.codebook} codebook: "
                                f"`como encode --codebook {decoder.config.codebook}` writes such grids)")
    try:
        levels = codebook.validate_levels(levels)
    except ValueError as exc:
        raise MotionFormatError(f"{args.grid} [levels]", str(exc)) from None
    import torch

    with torch.inference_mode():
        joints = decoder.decode_levels(levels, conform=DECODE_CONFORM[args.conform])
    motion = Motion(joints=joints, fps=CANONICAL_FPS, source=str(args.grid), source_format="decoded",
                    levels=levels, provenance={"decoded_from": str(args.grid)})
    save_motion(motion, out)
    print(f"wrote {out} ({motion.num_frames} frames, {motion.duration:.1f} s, {len(levels)} code steps)")
    return 0


def cmd_package_default(args) -> int:
    from como_core.codebook import codebook_named
    from como_core.dataset_cache import default_data_dir, load_split
    from como_core.models.checkpoint import read_checkpoint
    from como_core.training.package import package_default

    if not (args.decoder or args.generator):
        raise MotionFormatError("como package-default", "give --decoder, --generator or both")

    def split_for(checkpoint: str, name: str):
        """The dataset split, in the codebook the checkpoint was trained with."""
        book = codebook_named(read_checkpoint(checkpoint)[0]["config"].get("codebook", "paper"))
        return load_split(args.data or default_data_dir(), name, book)

    # a validation grid for the decoder's float16 check; the training grids for the generator's
    # keyword-state code profiles
    grid = split_for(args.decoder, "val").clip(0)[0] if args.decoder else None
    levels = split_for(args.generator, "train").levels if args.generator else None
    report = package_default(args.decoder, args.generator, args.out, grid, levels)
    sizes = ", ".join(f"{name} {size / 1e6:.1f} MB" for name, size in report["sizes"].items())
    check = ("" if report["half_precision_error_mm"] is None else
             f"; float16 changes decoded joints by at most {report['half_precision_error_mm']:.2f} mm")
    print(f"wrote {args.out}: {sizes}{check}")
    return 0


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    from como_core.generation_options import (
        DEFAULT_GUIDANCE,
        DEFAULT_PATH_EMPHASIS,
        DEFAULT_SIDE_CONTRAST,
        MAX_KEYWORD_CHARS,
    )

    p = sub.add_parser("generate", help="write a motion from text with the embedded default models")
    p.add_argument("text", help='what the person does, e.g. "a person waves with the left hand"')
    p.add_argument("-o", "--output", required=True, help="output .bvh or .npz (the NPZ also holds levels)")
    p.add_argument("--keyword", action="append", default=[], metavar="PART=PHRASE",
                   help="per-part keyword in your words, repeatable, e.g. 'left hand=raised above "
                        "the head'; PART: head, torso, left/right arm|hand|leg|foot, mood; "
                        f"at most {MAX_KEYWORD_CHARS} characters")
    p.add_argument("--seconds", type=float, help="length (default: the generator's length for the "
                                                  "text, up to 10 s)")
    p.add_argument("--guidance", type=float, default=DEFAULT_GUIDANCE,
                   help=f"classifier-free guidance scale on text and keywords (default "
                        f"{DEFAULT_GUIDANCE:g}; 1: none, higher follows them harder)")
    p.add_argument("--side-contrast", type=float, default=DEFAULT_SIDE_CONTRAST, metavar="S",
                   help="for a text that names a side, guidance away from the same text with left "
                        f"and right swapped (default {DEFAULT_SIDE_CONTRAST:g}; 0: off)")
    p.add_argument("--path-emphasis", type=float, default=DEFAULT_PATH_EMPHASIS, metavar="E",
                   help="the path codes' (forward, sideways, turn, vertical speed) guidance and "
                        f"side-contrast terms times the others' (default {DEFAULT_PATH_EMPHASIS:g}; 1: "
                        "the same): turns and side-steps go the way the text says")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0: repeatable results)")
    p.add_argument("--num-samples", type=int, default=1, help="write N samples as OUT_0, OUT_1, ...")
    p.add_argument("--temperature", type=float, default=1.0,
                   help="sampling temperature per category (default 1; 0 takes the most likely code)")
    p.add_argument("--top-k", type=int, default=0, help="sample among the k likeliest codes of a category")
    p.add_argument("--models", default=None,
                   help="folder with decoder/generator checkpoints (default: como_core/assets/models)")
    add_rig_argument(p)
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("decode", help="decode a code grid (an NPZ with levels) to motion")
    p.add_argument("grid", help="an .npz holding levels (L, categories), e.g. from `como encode` or a script")
    p.add_argument("-o", "--output", required=True, help="output .bvh (SMPL-22) or .npz (joints and levels)")
    p.add_argument("--models", default=None, help="folder with the decoder checkpoint (default: the bundled models)")
    p.add_argument("--conform", choices=tuple(DECODE_CONFORM), default="all",
                   help="what the network's motion is held to: the limbs to the pose codes and the turns "
                        "to the turn codes (all, the default), one of them, or none (the network alone)")
    p.set_defaults(func=cmd_decode)

    p = sub.add_parser("package-default", help="write trained checkpoints as the embedded default (float16)")
    p.add_argument("--decoder", help="decoder checkpoint, e.g. artifacts/decoder/best (left out: "
                                     "the packaged decoder stays)")
    p.add_argument("--generator", help="generator checkpoint, e.g. artifacts/generator/best (left "
                                       "out: the packaged generator stays)")
    p.add_argument("--out", default=str(MODELS), help="folder (default: the bundled models, como_core/assets/models)")
    p.add_argument("--data", help="dataset cache (for the float16 check on a validation grid)")
    p.set_defaults(func=cmd_package_default)
