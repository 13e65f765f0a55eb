"""`como`: the command-line front end. Every command is a thin call into como_core / engine."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from como_core.errors import CheckpointError, MotionFormatError


def _load(args):
    from como_core.formats import load_motion

    joint_map = None
    if getattr(args, "joint_map", None):
        try:
            joint_map = json.loads(Path(args.joint_map).read_text())
        except (OSError, json.JSONDecodeError, RecursionError) as exc:  # RecursionError: absurdly nested JSON
            raise MotionFormatError(args.joint_map, f"cannot read the joint map ({exc})") from None
        if not isinstance(joint_map, dict) or not all(isinstance(v, str) for v in joint_map.values()):
            raise MotionFormatError(args.joint_map, 'a joint map is a JSON object {"L_knee": "LeftLeg", ...}')
    return load_motion(args.input, joint_map=joint_map, units=getattr(args, "units", None))


def cmd_info(args) -> int:
    from como_core.formats import FORMAT_NAMES

    motion = _load(args)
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
    return 0


def cmd_convert(args) -> int:
    from como_core.formats import save_motion

    motion = _load(args)
    save_motion(motion, args.output, features=args.features)
    print(f"wrote {args.output} ({motion.num_frames} frames at {motion.fps:g} fps)")
    return 0


def cmd_encode(args) -> int:
    from como_core import captions, codebook
    from como_core.formats.npz import save_npz
    from como_core.posecodes import encode

    motion = _load(args)
    levels = encode(motion.joints, frame=args.frame)
    khot = codebook.levels_to_khot(levels)
    if args.output:
        save_npz(motion.with_(levels=levels), args.output, extra={"khot": khot})
    steps = len(levels)
    print(f"{args.input}: {motion.num_frames} frames → {steps} code steps "
          f"({codebook.NUM_CATEGORIES} categories, {codebook.NUM_CODES} codes)")
    print("\n".join(captions.summarize(levels)))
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


def cmd_train_decoder(args) -> int:
    from como_core.models.decoder import DecoderConfig
    from como_core.training.dataset import default_data_dir
    from como_core.training.train_decoder import TrainConfig, train_decoder

    cfg = TrainConfig(steps=args.steps, batch_size=args.batch_size, window_steps=args.window,
                      lr=args.lr, val_every=args.val_every, log_every=args.log_every,
                      seed=args.seed, threads=args.threads)
    model_cfg = DecoderConfig(width=args.width, code_dim=args.code_dim or args.width,
                              depth=args.depth)
    data = Path(args.data) if args.data else default_data_dir()
    try:
        summary = train_decoder(data, args.out, cfg, model_cfg, resume=args.resume)
    except (FileNotFoundError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    best = summary["best"]
    print(f"trained to step {summary['step']}; best val MPJPE "
          + (f"{best['mpjpe_mm']:.1f} mm at step {best['step']}" if best else "n/a")
          + f"; checkpoints in {summary['out']}")
    return 0


def cmd_generate(args) -> int:
    from como_core.formats import save_motion
    from como_core.generation import generate_motions, load_models, parse_keywords

    try:
        keywords = parse_keywords(args.keyword)
    except ValueError as exc:
        raise MotionFormatError("--keyword", str(exc)) from None
    out = Path(args.output)
    if out.suffix.lower() not in (".bvh", ".npz"):
        raise MotionFormatError(out, "write .bvh or .npz")
    models = load_models(args.models)
    sampling = args.num_samples > 1 or args.seed is not None
    temperature = args.temperature if args.temperature is not None else (1.0 if sampling else 0.0)
    motions = generate_motions(models, args.text, keywords=keywords, seconds=args.seconds,
                               num_samples=args.num_samples, temperature=temperature,
                               top_k=args.top_k, seed=args.seed)
    for k, motion in enumerate(motions):
        path = out if len(motions) == 1 else out.with_name(f"{out.stem}_{k}{out.suffix}")
        save_motion(motion, path)
        print(f"wrote {path} ({motion.num_frames} frames, {motion.duration:.1f} s, "
              f"{len(motion.levels)} code steps)")
    return 0


def _input_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="motion file: .bvh, .npz, HumanML3D .npy, DeepMimic .txt")
    p.add_argument("--joint-map", metavar="JSON",
                   help='BVH only: JSON object mapping canonical joints to file joints, e.g. {"L_knee": "LeftLeg"}')
    p.add_argument("--units", choices=["m", "dm", "in", "cm", "mm"],
                   help="BVH only: file units (default: guessed from the rig's size)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="como", description="CoMo: pose-code motion tools.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("info", help="skeleton, frames, fps, duration and source format of a file")
    _input_options(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("convert", help="convert between BVH, NPZ and HumanML3D .npy (by extension)")
    _input_options(p)
    p.add_argument("output", help="output file: .bvh, .npz or .npy")
    p.add_argument("--features", action="store_true",
                   help=".npy output: write the 263-dim features instead of joints")
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser("encode", help="parse a motion into its pose-code grid")
    _input_options(p)
    p.add_argument("-o", "--output", help="write levels (L,70) and khot (L,392) to this .npz")
    p.add_argument("--frame", choices=["heading", "world"], default="heading",
                   help="measure relative positions in the body's heading frame (default) or world axes")
    p.set_defaults(func=cmd_encode)

    p = sub.add_parser("codebook", help="print the 70 categories and 392 codes")
    p.add_argument("--json", action="store_true", help="machine-readable list of categories")
    p.set_defaults(func=cmd_codebook)

    p = sub.add_parser("generate", help="write a motion from text with the embedded default models")
    p.add_argument("text", help='what the person does, e.g. "a person waves with the left hand"')
    p.add_argument("-o", "--output", required=True, help="output .bvh or .npz (the NPZ also holds levels)")
    p.add_argument("--keyword", action="append", default=[], metavar="PART=PHRASE",
                   help="per-part keyword, repeatable; PART: head, torso, left/right arm|hand|leg|foot, mood")
    p.add_argument("--seconds", type=float, help="length (default: the generator decides, up to 10 s)")
    p.add_argument("--seed", type=int, help="sample with this seed (repeatable results)")
    p.add_argument("--num-samples", type=int, default=1, help="write N samples as OUT_0, OUT_1, ...")
    p.add_argument("--temperature", type=float,
                   help="0 takes the most likely code per category; default 0, or 1 when sampling")
    p.add_argument("--top-k", type=int, default=0, help="sample among the k likeliest codes of a category")
    p.add_argument("--models", default=None, help="folder with decoder/generator checkpoints (default: assets/models)")
    p.set_defaults(func=cmd_generate)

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

    p = sub.add_parser("train", help="train a network")
    train_sub = p.add_subparsers(dest="train_command", required=True, metavar="NETWORK")
    p = train_sub.add_parser("decoder", help="train the code-grid → motion decoder")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--out", metavar="DIR", default="artifacts/decoder",
                   help="checkpoints and train.log (default: artifacts/decoder)")
    p.add_argument("--steps", type=int, default=6000, help="total optimizer steps (default 6000)")
    p.add_argument("--resume", action="store_true", help="continue from <out>/last")
    p.add_argument("--batch-size", type=int, default=32, help="windows per step (default 32)")
    p.add_argument("--window", type=int, default=16, help="code steps per window (default 16 = 64 frames)")
    p.add_argument("--lr", type=float, default=3e-4, help="peak learning rate (default 3e-4)")
    p.add_argument("--width", type=int, default=256, help="decoder channels (default 256)")
    p.add_argument("--code-dim", type=int, help="codebook row width (default: the width)")
    p.add_argument("--depth", type=int, default=3, help="residual blocks per resolution (default 3)")
    p.add_argument("--val-every", type=int, default=500, help="steps between validations (default 500)")
    p.add_argument("--log-every", type=int, default=50, help="steps between log lines (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")
    p.set_defaults(func=cmd_train_decoder)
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
