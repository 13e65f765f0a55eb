"""`como edit | bench edits | bench plans`: editing motions by instruction, and the two edit
benchmarks (judged on output joints: benchmarks/edits/; plan adherence: benchmarks/plans/), which
live in the repository, not the package."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from app.commands.motion_files import add_input_arguments, add_rig_argument, load_input, rig_option
from como_core.errors import CheckpointError, MotionFormatError

COMPLETION_MODES = {"on": (True,), "off": (False,), "both": (True, False)}   # como bench plans --completion


def cmd_bench_plans(args) -> int:
    _benchmarks_on_path("plans", "como bench plans")
    from benchmarks.plans.harness import benchmark_edits
    from benchmarks.plans.report import kept_notes, markdown, report_lines
    from como_core.training.dataset import default_data_dir

    decoder = decoder_path(args)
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
        ["como bench plans", f"--decoder {decoder}", f"--split {args.split}",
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


def _benchmarks_on_path(folder: str, command: str) -> None:
    """Make the repository's benchmarks/<folder> importable, or say that the command needs a checkout."""
    from como_core.paths import source_checkout

    root = source_checkout()
    if root is None or not (root / "benchmarks" / folder / "harness.py").is_file():
        raise MotionFormatError(command, f"needs the repository's benchmarks/{folder} folder: "
                                "run it from a checkout of CoMo Studio")
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))


def _edit_benchmark():
    """benchmarks/edits (the harness and its cases)."""
    _benchmarks_on_path("edits", "como bench edits")
    from benchmarks.edits import harness, markdown, report

    return harness, report, markdown


def cmd_bench_edits(args) -> int:
    harness, report, markdown = _edit_benchmark()
    cfg = harness.BenchConfig(split=args.split, kinds=tuple(args.kind or ()), decoder=args.decoder,
                              margin=args.margin, threads=args.threads, llm=args.llm, model=args.model,
                              timing_repeats=args.timing_repeats)
    try:
        result = harness.run_benchmark(cfg, progress=not args.no_progress)
    except (FileNotFoundError, ValueError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    result["command"] = " ".join(
        ["como bench edits", f"--split {args.split}"] + [f"--kind {k}" for k in args.kind or ()]
        + [f"--{k} {v}" for k, v in (("decoder", args.decoder), ("llm", args.llm), ("model", args.model))
           if v]
        + ([f"--threads {args.threads}"] if args.threads != 1 else [])
        + ([f"--timing-repeats {args.timing_repeats}"] if args.timing_repeats != 1 else []))
    print(f"{len(result['cases'])} cases of the {args.split} split, backend {result['config']['backend']}, "
          f"splice {harness.REFINED} (draft: {harness.DRAFT})")
    print("\n".join(report.table_lines(result["summary"])))
    if args.markdown:
        markdown.update_file(Path(args.markdown), result)
        print(f"wrote {args.markdown}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def decoder_path(args, required: bool = True) -> Path | None:
    """--decoder, else the embedded default models' decoder."""
    from como_core.paths import MODELS
    from como_core.training.checkpoint import checkpoint_stem

    if args.decoder:
        return checkpoint_stem(args.decoder)
    stem = MODELS / "decoder"
    if stem.with_suffix(".json").is_file():
        return stem
    if required:
        raise CheckpointError(f"no decoder at {stem}; pass --decoder PATH")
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
    the key may also come from the environment or the user's LLM config, see editing/llm/client.py)."""
    if not args.llm:
        from como_core.editing.interpret.interpreter import interpret

        return interpret(args.instruction, grid, selection, codebook=codebook, complete=not args.no_complete)
    try:  # the LLM path is optional: a clear message when it is not installed
        from como_core.editing.llm.client import ChatClient, LLMError, load_config
        from como_core.editing.llm.protocol import plan_with_llm
    except ImportError as exc:
        raise MotionFormatError("--llm", f"the LLM protocol (como_core.editing.llm.protocol) is not available "
                                         f"({exc})") from None
    try:
        client = ChatClient(load_config(base_url=args.llm, model=args.model))
        return plan_with_llm(args.instruction, grid, client, window=selection, codebook=codebook)
    except LLMError as exc:  # unreachable, timed out, refused, misconfigured: one line, key never in it
        raise MotionFormatError("--llm", str(exc)) from None


def cmd_edit(args) -> int:
    from como_core.canonical import resample_positions
    from como_core.editing.grid.ops import apply_plan
    from como_core.editing.interpret.describe import category_changes, describe_change
    from como_core.editing.plan import EditNotUnderstood
    from como_core.formats import save_motion
    from como_core.motion import CANONICAL_FPS
    from como_core.posecodes import encode

    out = Path(args.output) if args.output else None
    if out is None and not args.dry_run:
        raise MotionFormatError("como edit", "-o OUT is required (or --dry-run)")
    if out is not None and out.suffix.lower() not in (".bvh", ".npz"):
        raise MotionFormatError(out, "write .bvh or .npz")
    checkpoint = decoder_path(args, required=not args.dry_run)
    cb = _decoder_codebook(checkpoint)
    motion = load_input(args)
    options = {"rig": rig_option(args, motion)} if out is not None and out.suffix.lower() == ".bvh" else {}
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

    from como_core.editing.motion.splice import splice
    from como_core.models.decoder import load_decoder

    decoder = load_decoder(checkpoint)
    new_joints = splice(args.splice, decoder, joints, grid, edited, margin=args.margin, goals=plan.goals,
                        parts=plan.parts)
    edits = list(motion.provenance.get("edits", [])) + [args.instruction]
    result = motion.with_(joints=new_joints, fps=CANONICAL_FPS, features=None, levels=edited,
                          source_format="edited", provenance={**motion.provenance, "edits": edits})
    save_motion(result, out, **options)
    print(f"wrote {out} ({result.num_frames} frames, {len(edited)} code steps, splice: {args.splice}"
          + (f", rig: {options['rig']})" if options else ")"))
    return 0


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    p = sub.add_parser("edit", help="edit a motion by an instruction, e.g. \"raise the left hand at the end\"")
    add_input_arguments(p)
    p.add_argument("instruction", help='what to change, e.g. "keep both knees more bent", "walk slower at the start"')
    p.add_argument("-o", "--output", help="output .bvh or .npz (the NPZ holds the edited levels, so edits stack)")
    p.add_argument("--frames", metavar="A:B", help="edit frames [A, B) at 20 fps (overrides time words)")
    p.add_argument("--dry-run", action="store_true", help="print the plan and the code changes; write nothing")
    add_rig_argument(p)
    p.add_argument("--splice", choices=["decode", "crossfade", "refine"], default="refine",
                   help="refine (default): keep the source outside the edit (crossfaded), then move the "
                        "edited frames until the parser reads the edited codes; crossfade: without that "
                        "step (faster); decode: the whole edited grid (the paper's way). Measured in "
                        "docs/PLAN_BENCHMARK.md and docs/EDIT_BENCHMARK.md")
    p.add_argument("--margin", type=int, default=6, help="crossfade frames at each seam (default 6)")
    p.add_argument("--no-complete", action="store_true",
                   help="leave the edited steps' other codes as they were (default: complete the edited body "
                        "parts from the nearest real pose of como_core/assets/posebank.npz)")
    p.add_argument("--decoder", metavar="PATH", help="decoder checkpoint (default: como_core/assets/models/decoder)")
    p.add_argument("--llm", metavar="URL", help="plan with an OpenAI-compatible endpoint instead of offline")
    p.add_argument("--model", metavar="M", help="the endpoint's model name (with --llm)")
    p.set_defaults(func=cmd_edit)

    p = sub.add_parser("bench", help="benchmark the editor")
    bench_sub = p.add_subparsers(dest="bench_command", required=True, metavar="WHAT")
    p = bench_sub.add_parser("edits", help="held-out instructions judged on the output joints: success per kind, "
                                           "refusals, foot float/skate/penetration, unnamed-part change, latency")
    p.add_argument("--split", choices=["test", "dev", "all"], default="test",
                   help="test (default; never tune on it), dev (for tuning) or all")
    p.add_argument("--kind", action="append", metavar="K", help="only this kind of case (repeatable), e.g. stop")
    p.add_argument("--decoder", metavar="PATH", help="decoder checkpoint (default: como_core/assets/models/decoder)")
    p.add_argument("--llm", metavar="URL", help="plan with an OpenAI-compatible endpoint, as como edit --llm")
    p.add_argument("--model", metavar="M", help="the endpoint's model name (with --llm)")
    p.add_argument("--margin", type=int, default=6, help="crossfade frames at each seam (default 6)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--timing-repeats", type=int, default=1, metavar="N",
                   help="time each edit N times and keep the fastest (default 1; a busy machine inflates times)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--markdown", metavar="OUT", help="write this split's table into a markdown file (e.g. "
                                                     "docs/EDIT_BENCHMARK.md), keeping the rest of it")
    p.add_argument("--json", metavar="OUT", help="write every case's record and the summary as JSON")
    p.set_defaults(func=cmd_bench_edits)

    p = bench_sub.add_parser("plans", help="the older benchmark: does the motion realize the plan's codes "
                                           "(adherence, preservation, joint error, time per splice)")
    p.add_argument("--decoder", metavar="PATH", help="decoder checkpoint (default: como_core/assets/models/decoder, "
                                                     "else artifacts/decoder/best)")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--split", choices=["train", "val", "test"], default="test", help="which split (default: test)")
    p.add_argument("--clips-per-case", type=int, default=3, help="clips each instruction runs on (default 3)")
    p.add_argument("--margin", type=int, default=6, help="crossfade frames at each seam (default 6)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--completion", choices=sorted(COMPLETION_MODES), default="on",
                   help="pose completion after the edit: on (como edit's default), off (--no-complete), or both")
    p.add_argument("--markdown", metavar="OUT", help="write the report as markdown (e.g. docs/PLAN_BENCHMARK.md)")
    p.add_argument("--json", metavar="OUT", help="write the full report, every run included, as JSON")
    p.set_defaults(func=cmd_bench_plans)
