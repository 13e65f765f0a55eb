"""`como generate | data | train | eval decoder | package-default`: the networks and their data."""

from __future__ import annotations

import sys
from pathlib import Path

from app.commands.motion_files import add_rig_argument
from como_core.errors import MotionFormatError
from como_core.paths import MODELS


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


def _run_training(train, config_type, model_cfg, args, **fields):
    """What `como train NETWORK` shares: the training config from the common flags (plus
    ``fields``), the data folder, one clear line on bad data; the summary, or None on an error."""
    from como_core.dataset_cache import default_data_dir

    cfg = config_type(steps=args.steps, batch_size=args.batch_size, lr=args.lr, val_every=args.val_every,
                      log_every=args.log_every, seed=args.seed, threads=args.threads, **fields)
    data = Path(args.data) if args.data else default_data_dir()
    try:
        return train(data, args.out, cfg, model_cfg, resume=args.resume)
    except (FileNotFoundError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return None


def cmd_train_decoder(args) -> int:
    from como_core.models.decoder import DecoderConfig
    from como_core.training.train_decoder import TrainConfig, train_decoder

    model_cfg = DecoderConfig.for_codebook(args.codebook, width=args.width,
                                           code_dim=args.code_dim or args.width, depth=args.depth)
    try:
        low, high = (float(x) for x in args.stature.split(":"))
    except ValueError:
        raise MotionFormatError("--stature", f"expected MIN:MAX metres, got {args.stature!r}") from None
    summary = _run_training(train_decoder, TrainConfig, model_cfg, args, window_steps=args.window,
                            body_prob=args.body_prob, bone_jitter=args.bone_jitter,
                            stature_min=low, stature_max=high, turn_prob=args.turn_prob,
                            min_turn=args.turn[0], max_turn=args.turn[1], init=args.init or "")
    if summary is None:
        return 2
    best = summary["best"]
    if summary["rank"] == 0:                    # once, not per torchrun process
        print(f"trained to step {summary['step']}; best val MPJPE "
              + (f"{best['mpjpe_mm']:.1f} mm at step {best['step']}" if best else "n/a")
              + f"; checkpoints in {summary['out']}")
    return 0


def cmd_train_generator(args) -> int:
    from como_core.models.generator import GeneratorConfig
    from como_core.training.train_generator import TrainConfig, train_generator

    model_cfg = GeneratorConfig.for_codebook(args.codebook, width=args.width, layers=args.layers,
                                             heads=args.heads, length_hidden=args.length_hidden)
    summary = _run_training(train_generator, TrainConfig, model_cfg, args, init=args.init or "",
                            compose_prob=args.compose, balance=args.balance,
                            warmup_steps=args.warmup)
    if summary is None:
        return 2
    best = summary["best"]
    if summary["rank"] == 0:                    # once, not per torchrun process
        print(f"trained to step {summary['step']}; best val loss "
              + (f"{best['loss']:.4f} (cell accuracy {100 * best['cell_accuracy']:.1f}%) "
                 f"at step {best['step']}" if best else "n/a")
              + f"; checkpoints in {summary['out']}")
    return 0


def cmd_train_evaluator(args) -> int:
    from como_core.models.evaluator import EvaluatorConfig
    from como_core.training.train_evaluator import TrainConfig, package_evaluator, train_evaluator

    model_cfg = EvaluatorConfig(width=args.width, hidden=args.width, embed_dim=args.embed_dim)
    summary = _run_training(train_evaluator, TrainConfig, model_cfg, args)
    if summary is None:
        return 2
    best = summary["best"]
    if summary["rank"] != 0:                    # once, not per torchrun process
        return 0
    print(f"trained to step {summary['step']}; best val loss "
          + (f"{best['loss']:.4f} (R-precision top-1 {100 * best['r_precision'][0]:.1f}%) "
             f"at step {best['step']}" if best else "n/a")
          + f"; checkpoints in {summary['out']}")
    if args.package and best:
        print(f"wrote {package_evaluator(Path(summary['out']) / 'best', args.package)} (float16)")
    return 0


def cmd_generate(args) -> int:
    from como_core.formats import save_motion
    from como_core.generation import generate_motions, load_models, parse_keywords

    try:
        keywords = parse_keywords(args.keyword)
    except ValueError as exc:
        raise MotionFormatError("--keyword", str(exc)) from None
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
                               top_k=args.top_k, seed=args.seed, guidance=args.guidance)
    for k, motion in enumerate(motions):
        path = out if len(motions) == 1 else out.with_name(f"{out.stem}_{k}{out.suffix}")
        save_motion(motion, path, **options)
        print(f"wrote {path} ({motion.num_frames} frames, {motion.duration:.1f} s, "
              f"{len(motion.levels)} code steps)")
    return 0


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
        joints = decoder.decode_levels(levels)
    motion = Motion(joints=joints, fps=CANONICAL_FPS, source=str(args.grid), source_format="decoded",
                    levels=levels, provenance={"decoded_from": str(args.grid)})
    save_motion(motion, out)
    print(f"wrote {out} ({motion.num_frames} frames, {motion.duration:.1f} s, {len(levels)} code steps)")
    return 0


def cmd_eval_decoder(args) -> int:
    from como_core.dataset_cache import default_data_dir
    from como_core.errors import CheckpointError
    from como_core.eval.decoder import evaluate_decoder, report_lines, write_report

    data = Path(args.data) if args.data else default_data_dir()
    try:
        report = evaluate_decoder(args.checkpoint, data, args.split, threads=args.threads)
    except (FileNotFoundError, ValueError, CheckpointError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(report_lines(report)))
    if args.json:
        write_report(report, args.json)
        print(f"wrote {args.json}")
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


def _training_options(p, network: str, steps: int, val_every: int) -> None:
    """The options every `como train NETWORK` has."""
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--out", metavar="DIR", default=f"artifacts/{network}",
                   help=f"checkpoints and train.log (default: artifacts/{network})")
    p.add_argument("--steps", type=int, default=steps, help=f"total optimizer steps (default {steps})")
    p.add_argument("--resume", action="store_true", help="continue from <out>/last")
    p.add_argument("--val-every", type=int, default=val_every,
                   help=f"steps between validations (default {val_every})")
    p.add_argument("--log-every", type=int, default=50, help="steps between log lines (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    from como_core.generation_options import DEFAULT_GUIDANCE, MAX_KEYWORD_CHARS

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
    p.set_defaults(func=cmd_decode)

    p = sub.add_parser("package-default", help="write trained checkpoints as the embedded default (float16)")
    p.add_argument("--decoder", help="decoder checkpoint, e.g. artifacts/decoder/best (left out: "
                                     "the packaged decoder stays)")
    p.add_argument("--generator", help="generator checkpoint, e.g. artifacts/generator/best (left "
                                       "out: the packaged generator stays)")
    p.add_argument("--out", default=str(MODELS), help="folder (default: the bundled models, como_core/assets/models)")
    p.add_argument("--data", help="dataset cache (for the float16 check on a validation grid)")
    p.set_defaults(func=cmd_package_default)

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
    _training_options(p, "decoder", steps=6000, val_every=500)
    p.add_argument("--codebook", choices=["paper", "trajectory"], default="paper",
                   help="the paper's 70 categories, or those plus 4 trajectory categories (docs/ABLATION.md)")
    p.add_argument("--batch-size", type=int, default=32, help="windows per step (default 32)")
    p.add_argument("--window", type=int, default=16, help="code steps per window (default 16 = 64 frames)")
    p.add_argument("--lr", type=float, default=3e-4, help="peak learning rate (default 3e-4)")
    p.add_argument("--width", type=int, default=256, help="decoder channels (default 256)")
    p.add_argument("--code-dim", type=int, help="codebook row width (default: the width)")
    p.add_argument("--depth", type=int, default=3, help="residual blocks per resolution (default 3)")
    p.add_argument("--init", metavar="CHECKPOINT",
                   help="start from these weights (fine-tune), e.g. como_core/assets/models/decoder")
    p.add_argument("--body-prob", type=float, default=0.0,
                   help="chance a window is moved onto a random body (default 0)")
    p.add_argument("--bone-jitter", type=float, default=0.15,
                   help="per-segment length factor in 1 ± this (default 0.15)")
    p.add_argument("--stature", default="1.4:2.0", metavar="MIN:MAX",
                   help="random bodies' standing height, metres (default 1.4:2.0)")
    p.add_argument("--turn-prob", type=float, default=0.3,
                   help="chance a moved window also turns (default 0.3)")
    p.add_argument("--turn", type=float, nargs=2, default=(45.0, 120.0), metavar=("MIN", "MAX"),
                   help="that extra turn rate, degrees/s either way (default 45 120)")
    p.set_defaults(func=cmd_train_decoder)
    p = train_sub.add_parser("generator", help="train the text → code-grid generator")
    _training_options(p, "generator", steps=4000, val_every=500)
    p.add_argument("--codebook", choices=["paper", "trajectory"], default="paper",
                   help="the paper's 70 categories, or those plus 4 trajectory categories (docs/ABLATION.md)")
    p.add_argument("--batch-size", type=int, default=32, help="clips per step (default 32)")
    p.add_argument("--lr", type=float, default=3e-4, help="peak learning rate (default 3e-4)")
    p.add_argument("--width", type=int, default=256, help="transformer width (default 256)")
    p.add_argument("--layers", type=int, default=4, help="transformer blocks (default 4)")
    p.add_argument("--heads", type=int, default=4, help="attention heads (default 4)")
    p.add_argument("--length-hidden", type=int, default=128,
                   help="hidden units of the length head (default 128; 0: no head, stop at End)")
    p.add_argument("--init", metavar="CKPT", help="warm start from a generator checkpoint's weights "
                                                  "(e.g. como_core/assets/models/generator; new heads start fresh)")
    p.add_argument("--warmup", type=int, default=200, help="learning-rate warm-up steps (default 200)")
    p.add_argument("--compose", type=float, default=0.3,
                   help="share of compositional examples: one limb from another clip (default 0.3)")
    p.add_argument("--balance", type=float, default=1.0,
                   help="content balancing: clip weight = content count ** -B (default 1; 0 uniform)")
    p.set_defaults(func=cmd_train_generator)
    p = train_sub.add_parser("evaluator", help="train the text-motion evaluator (FID, R-precision, "
                                               "... of `como eval`) contrastively")
    _training_options(p, "evaluator", steps=2500, val_every=250)
    p.add_argument("--package", metavar="DIR",
                   help="also write the best checkpoint as float16 DIR/evaluator (e.g. como_core/assets/evaluator)")
    p.add_argument("--batch-size", type=int, default=128, help="clips per step (default 128)")
    p.add_argument("--lr", type=float, default=1e-3, help="peak learning rate (default 1e-3)")
    p.add_argument("--width", type=int, default=192, help="motion channels and GRU state (default 192)")
    p.add_argument("--embed-dim", type=int, default=128, help="embedding size (default 128)")
    p.set_defaults(func=cmd_train_evaluator)


def register_eval_decoder(eval_sub) -> None:
    """`como eval decoder` (under the `eval` parser that app/commands/evaluation.py makes)."""
    p = eval_sub.add_parser("decoder", help="reconstruction error and code fidelity of a decoder "
                                            "on a dataset split, per source")
    p.add_argument("checkpoint", help="decoder checkpoint (<path>.safetensors + <path>.json)")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--split", choices=["train", "val", "test"], default="test",
                   help="which split (default: test)")
    p.add_argument("--json", metavar="OUT", help="also write the full report (per source and "
                                                 "per category) to this JSON file")
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")
    p.set_defaults(func=cmd_eval_decoder)
