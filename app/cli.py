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
    if summary["rank"] == 0:                    # once, not per torchrun process
        print(f"trained to step {summary['step']}; best val MPJPE "
              + (f"{best['mpjpe_mm']:.1f} mm at step {best['step']}" if best else "n/a")
              + f"; checkpoints in {summary['out']}")
    return 0


def cmd_train_generator(args) -> int:
    from como_core.models.generator import GeneratorConfig
    from como_core.training.dataset import default_data_dir
    from como_core.training.train_generator import TrainConfig, train_generator

    cfg = TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr,
                      val_every=args.val_every, log_every=args.log_every, seed=args.seed,
                      threads=args.threads)
    model_cfg = GeneratorConfig(width=args.width, layers=args.layers, heads=args.heads)
    data = Path(args.data) if args.data else default_data_dir()
    try:
        summary = train_generator(data, args.out, cfg, model_cfg, resume=args.resume)
    except (FileNotFoundError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    best = summary["best"]
    if summary["rank"] == 0:                    # once, not per torchrun process
        print(f"trained to step {summary['step']}; best val loss "
              + (f"{best['loss']:.4f} (cell accuracy {100 * best['cell_accuracy']:.1f}%) "
                 f"at step {best['step']}" if best else "n/a")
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
    motions = generate_motions(models, args.text, keywords=keywords, seconds=args.seconds,
                               num_samples=args.num_samples, temperature=args.temperature,
                               top_k=args.top_k, seed=args.seed)
    for k, motion in enumerate(motions):
        path = out if len(motions) == 1 else out.with_name(f"{out.stem}_{k}{out.suffix}")
        save_motion(motion, path)
        print(f"wrote {path} ({motion.num_frames} frames, {motion.duration:.1f} s, "
              f"{len(motion.levels)} code steps)")
    return 0


def cmd_eval_decoder(args) -> int:
    from como_core.errors import CheckpointError
    from como_core.training.dataset import default_data_dir
    from como_core.training.evaluate_decoder import evaluate_decoder, report_lines, write_report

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


COMPLETION_MODES = {"on": (True,), "off": (False,), "both": (True, False)}   # como bench edits --completion


def cmd_bench_edits(args) -> int:
    from como_core.editing.benchmark import benchmark_edits, kept_notes, markdown, report_lines
    from como_core.training.dataset import default_data_dir

    decoder = _decoder_path(args)
    if decoder.is_absolute() and decoder.is_relative_to(Path.cwd()):
        decoder = decoder.relative_to(Path.cwd())            # as the report names it
    data = Path(args.data) if args.data else default_data_dir()
    try:
        report = benchmark_edits(decoder, data, args.split, args.clips_per_case, args.margin,
                                 args.threads, completion=COMPLETION_MODES[args.completion])
    except (FileNotFoundError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    report["command"] = " ".join(
        ["como bench edits", f"--decoder {decoder}", f"--split {args.split}",
         f"--clips-per-case {args.clips_per_case}", f"--margin {args.margin}", f"--threads {args.threads}",
         f"--completion {args.completion}"]
        + [f"--{k} {v}" for k, v in (("markdown", args.markdown), ("json", args.json)) if v])
    print("\n".join(report_lines(report)))
    if args.markdown:
        md = Path(args.markdown)
        notes = kept_notes(md.read_text()) if md.is_file() else ""   # a rerun keeps the notes
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(markdown(report, notes) + "\n")
        print(f"wrote {md}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def _decoder_path(args, required: bool = True) -> Path | None:
    """--decoder, else the default models' decoder, else the training run's best checkpoint."""
    from como_core.training.checkpoint import checkpoint_stem

    if args.decoder:
        return checkpoint_stem(args.decoder)
    models = Path(__file__).resolve().parents[1] / "assets" / "models"
    for stem in (models / "decoder", models.parents[1] / "artifacts" / "decoder" / "best"):
        if stem.with_suffix(".json").is_file():
            return stem
    if required:
        raise CheckpointError(f"no decoder found in {models} or artifacts/decoder; pass --decoder PATH")
    return None


def _decoder_codebook(stem: Path | None):
    """The codebook the decoder reads (the paper's when there is no decoder, e.g. a dry run)."""
    from como_core.codebook import PAPER_CODEBOOK

    if stem is None:
        return PAPER_CODEBOOK
    from como_core.models.decoder import codebook_named

    try:
        name = json.loads(stem.with_suffix(".json").read_text())["config"].get("codebook", "paper")
        return codebook_named(name)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise CheckpointError(f"{stem}.json: cannot tell which codebook the decoder reads ({exc})") from None


def _frames_to_steps(frames: str, num_steps: int) -> tuple[int, int]:
    """'A:B' in 20 fps frames [A, B) → code steps [A // 4, ceil(B / 4)), inside the grid."""
    from como_core.posecodes import STEP

    a, sep, b = frames.partition(":")
    try:
        start, end = int(a), int(b)
    except ValueError:
        raise MotionFormatError("--frames", f"expected A:B in frames, got {frames!r}") from None
    if not sep or not 0 <= start < end:
        raise MotionFormatError("--frames", f"expected 0 <= A < B, got {frames!r}")
    steps = (start // STEP, min(num_steps, -(-end // STEP)))
    if steps[0] >= steps[1]:
        raise MotionFormatError("--frames", f"{frames} is past the clip's {num_steps * STEP} frames")
    return steps


def _plan_edit(args, grid, selection, codebook):
    """The plan from the offline interpreter, or from an LLM endpoint with --llm (the model and
    the key may also come from the environment or the user's LLM config, see editing/llm.py)."""
    if not args.llm:
        from como_core.editing.interpreter import interpret

        return interpret(args.instruction, grid, selection, codebook=codebook, complete=not args.no_complete)
    try:  # the LLM path is optional: a clear message when it is not installed
        from como_core.editing.llm import ChatClient, LLMError, load_config
        from como_core.editing.protocol import plan_with_llm
    except ImportError as exc:
        raise MotionFormatError("--llm", f"the LLM protocol (como_core.editing.protocol) is not available ({exc})") from None
    try:
        client = ChatClient(load_config(base_url=args.llm, model=args.model))
        return plan_with_llm(args.instruction, grid, client, window=selection, codebook=codebook)
    except LLMError as exc:  # unreachable, timed out, refused, misconfigured: one line, key never in it
        raise MotionFormatError("--llm", str(exc)) from None


def cmd_edit(args) -> int:
    from como_core.canonical import resample_positions
    from como_core.editing.describe import category_changes, describe_change
    from como_core.editing.ops import apply_plan
    from como_core.editing.plan import EditNotUnderstood
    from como_core.formats import save_motion
    from como_core.motion import CANONICAL_FPS
    from como_core.posecodes import encode

    out = Path(args.output) if args.output else None
    if out is None and not args.dry_run:
        raise MotionFormatError("como edit", "-o OUT is required (or --dry-run)")
    if out is not None and out.suffix.lower() not in (".bvh", ".npz"):
        raise MotionFormatError(out, "write .bvh or .npz")
    decoder_path = _decoder_path(args, required=not args.dry_run)
    cb = _decoder_codebook(decoder_path)
    motion = _load(args)
    joints = resample_positions(motion.joints, motion.fps, CANONICAL_FPS)
    grid = None
    if motion.levels is not None:  # an earlier edit's grid: edits stack
        if motion.levels.shape[-1] == cb.num_categories:
            try:
                grid = cb.validate_levels(motion.levels)
            except ValueError as exc:
                raise MotionFormatError(f"{args.input} [levels]", str(exc)) from None
        else:
            print(f"note: {args.input} holds {motion.levels.shape[-1]}-category levels, the decoder reads "
                  f"{cb.num_categories}: the motion is parsed again")
    if grid is None:
        grid = encode(joints, codebook=cb)
    selection = _frames_to_steps(args.frames, len(grid)) if args.frames else None
    try:
        plan = _plan_edit(args, grid, selection, cb)
    except (ValueError, OSError) as exc:  # EditNotUnderstood and MotionFormatError are ValueErrors
        what = "could not understand the instruction" if isinstance(exc, EditNotUnderstood) else "the edit failed"
        print(f"como: error: {what}: {exc}", file=sys.stderr)
        return 2
    print(plan.describe())
    edited = apply_plan(grid, plan, cb)
    changes = (category_changes(grid, edited, cb) if len(edited) == len(grid)
               else [describe_change(grid, edited, cb)])
    print(f"changes ({len(grid)} → {len(edited)} steps):" if changes else "changes: none")
    print("\n".join(f"  {line}" for line in changes))
    if args.dry_run:
        print("dry run: nothing written")
        return 0

    from como_core.editing.splice import splice
    from como_core.models.decoder import load_decoder

    decoder = load_decoder(decoder_path)
    new_joints = splice(args.splice, decoder, joints, grid, edited, margin=args.margin)
    edits = list(motion.provenance.get("edits", [])) + [args.instruction]
    result = motion.with_(joints=new_joints, fps=CANONICAL_FPS, features=None, levels=edited,
                          source_format="edited", provenance={**motion.provenance, "edits": edits})
    save_motion(result, out)
    print(f"wrote {out} ({result.num_frames} frames, {len(edited)} code steps, splice: {args.splice})")
    return 0


def cmd_package_default(args) -> int:
    from como_core.training.dataset import default_data_dir, load_split
    from como_core.training.package import package_default

    grid = load_split(args.data or default_data_dir(), "val").clip(0)[0]
    report = package_default(args.decoder, args.generator, args.out, grid)
    sizes = ", ".join(f"{name} {size / 1e6:.1f} MB" for name, size in report["sizes"].items())
    print(f"wrote {args.out}: {sizes}; float16 changes decoded joints by at most "
          f"{report['half_precision_error_mm']:.2f} mm")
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
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0: repeatable results)")
    p.add_argument("--num-samples", type=int, default=1, help="write N samples as OUT_0, OUT_1, ...")
    p.add_argument("--temperature", type=float, default=1.0,
                   help="sampling temperature per category (default 1; 0 takes the most likely code)")
    p.add_argument("--top-k", type=int, default=0, help="sample among the k likeliest codes of a category")
    p.add_argument("--models", default=None, help="folder with decoder/generator checkpoints (default: assets/models)")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("edit", help="edit a motion by an instruction, e.g. \"raise the left hand at the end\"")
    _input_options(p)
    p.add_argument("instruction", help='what to change, e.g. "keep both knees more bent", "walk slower at the start"')
    p.add_argument("-o", "--output", help="output .bvh or .npz (the NPZ holds the edited levels, so edits stack)")
    p.add_argument("--frames", metavar="A:B", help="edit frames [A, B) at 20 fps (overrides time words)")
    p.add_argument("--dry-run", action="store_true", help="print the plan and the code changes; write nothing")
    p.add_argument("--splice", choices=["decode", "crossfade"], default="crossfade",
                   help="keep the source outside the edit, crossfaded (default: better preservation "
                        "in docs/EDIT_BENCHMARK.md), or decode the whole edited grid")
    p.add_argument("--margin", type=int, default=6, help="crossfade frames at each seam (default 6)")
    p.add_argument("--no-complete", action="store_true",
                   help="leave the edited steps' other codes as they were (default: complete the edited body "
                        "parts from the nearest real pose of assets/posebank.npz)")
    p.add_argument("--decoder", metavar="PATH", help="decoder checkpoint (default: assets/models/decoder)")
    p.add_argument("--llm", metavar="URL", help="plan with an OpenAI-compatible endpoint instead of offline")
    p.add_argument("--model", metavar="M", help="the endpoint's model name (with --llm)")
    p.set_defaults(func=cmd_edit)

    p = sub.add_parser("package-default", help="write trained checkpoints as the embedded default (float16)")
    p.add_argument("--decoder", required=True, help="decoder checkpoint, e.g. artifacts/decoder/best")
    p.add_argument("--generator", required=True, help="generator checkpoint, e.g. artifacts/generator/best")
    p.add_argument("--out", default="assets/models", help="folder (default assets/models)")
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
    p = train_sub.add_parser("generator", help="train the text → code-grid generator")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--out", metavar="DIR", default="artifacts/generator",
                   help="checkpoints and train.log (default: artifacts/generator)")
    p.add_argument("--steps", type=int, default=4000, help="total optimizer steps (default 4000)")
    p.add_argument("--resume", action="store_true", help="continue from <out>/last")
    p.add_argument("--batch-size", type=int, default=32, help="clips per step (default 32)")
    p.add_argument("--lr", type=float, default=3e-4, help="peak learning rate (default 3e-4)")
    p.add_argument("--width", type=int, default=256, help="transformer width (default 256)")
    p.add_argument("--layers", type=int, default=4, help="transformer blocks (default 4)")
    p.add_argument("--heads", type=int, default=4, help="attention heads (default 4)")
    p.add_argument("--val-every", type=int, default=500, help="steps between validations (default 500)")
    p.add_argument("--log-every", type=int, default=50, help="steps between log lines (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")
    p.set_defaults(func=cmd_train_generator)

    p = sub.add_parser("eval", help="evaluate a trained network")
    eval_sub = p.add_subparsers(dest="eval_command", required=True, metavar="NETWORK")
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

    p = sub.add_parser("bench", help="benchmark the editor")
    bench_sub = p.add_subparsers(dest="bench_command", required=True, metavar="WHAT")
    p = bench_sub.add_parser("edits", help="instruction cases of the four edit types on test clips: "
                                           "adherence, preservation, joint error, time per splice")
    p.add_argument("--decoder", metavar="PATH", help="decoder checkpoint (default: assets/models/decoder, "
                                                     "else artifacts/decoder/best)")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--split", choices=["train", "val", "test"], default="test", help="which split (default: test)")
    p.add_argument("--clips-per-case", type=int, default=3, help="clips each instruction runs on (default 3)")
    p.add_argument("--margin", type=int, default=6, help="crossfade frames at each seam (default 6)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--completion", choices=sorted(COMPLETION_MODES), default="on",
                   help="pose completion after the edit: on (como edit's default), off (--no-complete), or both")
    p.add_argument("--markdown", metavar="OUT", help="write the report as markdown (e.g. docs/EDIT_BENCHMARK.md)")
    p.add_argument("--json", metavar="OUT", help="write the full report, every run included, as JSON")
    p.set_defaults(func=cmd_bench_edits)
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
