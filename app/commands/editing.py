"""`como edit`: a motion edited by an instruction (offline interpreter or an LLM endpoint), spliced
and written as BVH or NPZ."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from app.commands.motion_files import add_input_arguments, add_rig_argument, reader_options, rig_option
from como_core.errors import CheckpointError, MotionFormatError


def decoder_path(args, required: bool = True) -> Path | None:
    """--decoder, else the embedded default models' decoder."""
    from como_core.models.checkpoint import checkpoint_stem
    from como_core.paths import MODELS

    if args.decoder:
        return checkpoint_stem(args.decoder)
    stem = MODELS / "decoder"
    if stem.with_suffix(".json").is_file():
        return stem
    if required:
        raise CheckpointError(f"no decoder at {stem}; pass --decoder PATH")
    return None


def _decoder_codebook_name(stem: Path | None) -> str:
    """The name of the codebook the decoder reads (the paper's when there is no decoder, e.g. a
    dry run)."""
    from como_core.codebook import codebook_named

    if stem is None:
        return "paper"
    try:
        name = json.loads(stem.with_suffix(".json").read_text())["config"].get("codebook", "paper")
        codebook_named(name)
        return name
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise CheckpointError(f"{stem}.json: cannot tell which codebook the decoder reads ({exc})") from None


def _decoder_codebook(stem: Path | None):
    """The codebook the decoder reads (the edit benchmark's harness takes it from here)."""
    from como_core.codebook import codebook_named

    return codebook_named(_decoder_codebook_name(stem))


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
    from como_core.codebook import codebook_named
    from como_core.editing.grid.ops import apply_plan
    from como_core.editing.interpret.describe import category_changes, describe_change
    from como_core.editing.plan import EditNotUnderstood
    from como_core.formats import save_motion
    from como_core.motion import CANONICAL_FPS
    from engine.document import is_project, open_document

    out = Path(args.output) if args.output else None
    if out is None and not args.dry_run:
        raise MotionFormatError("como edit", "-o OUT is required (or --dry-run)")
    project = is_project(args.input)
    if out is not None and out.suffix.lower() not in (".bvh", ".npz") + ((".como",) if project else ()):
        also = " (or .como: the project with the edit)" if project else ""
        raise MotionFormatError(out, f"write .bvh or .npz{also}")
    if project and args.splice == "decode":
        raise MotionFormatError("--splice decode", "a project is edited as the studio does it (crossfade, "
                                                   "then refine): use --splice refine or crossfade")
    checkpoint = decoder_path(args, required=not args.dry_run)
    book = _decoder_codebook_name(checkpoint)
    cb = codebook_named(book)
    opened = open_document(args.input, book, **reader_options(args))   # an earlier edit's levels: edits stack
    for note in opened.notes:
        print(f"note: {note}")
    joints, grid = opened.state.source, opened.state.grid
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

    from como_core.editing.motion.splice import splice, with_source_tail
    from como_core.models.decoder import load_decoder

    assert out is not None
    if project:
        return _edit_project(args, opened, plan, out, checkpoint)
    motion = opened.motion
    assert motion is not None                   # a motion file, not a project
    options = {"rig": rig_option(args, motion)} if out.suffix.lower() == ".bvh" else {}
    decoder = load_decoder(checkpoint)
    new_joints = splice(args.splice, decoder, joints, grid, edited, margin=args.margin, goals=plan.goals,
                        parts=plan.parts)
    new_joints = with_source_tail(new_joints, joints, grid, edited, plan.window[1])
    edits = list(motion.provenance.get("edits", [])) + [args.instruction]
    result = motion.with_(joints=new_joints, fps=CANONICAL_FPS, features=None, levels=edited,
                          source_format="edited", provenance={**motion.provenance, "edits": edits})
    save_motion(result, out, **options)
    print(f"wrote {out} ({result.num_frames} frames, {len(edited)} code steps, splice: {args.splice}"
          + (f", rig: {options['rig']})" if options else ")"))
    return 0


def _edit_project(args, opened, plan, out: Path, checkpoint) -> int:
    """A .como project edited as the studio edits it: the plan is one more history entry over the
    project's current grid (its earlier edits' goals kept); written as the project (.como) or as
    the motion the studio would show and export (.bvh onto the source rig when it has one, .npz)."""
    from como_core.models.decoder import load_decoder
    from engine.commands import ApplyEdit
    from engine.document import document_motion, export_motion, save_document
    from engine.resynth import synthesize

    command = ApplyEdit(plan)
    state = command.apply(opened.state)
    edits = list(opened.edits) + [command.label(opened.state)]
    if out.suffix.lower() == ".como":
        save_document(out, state, edits, opened.chat)
        print(f"wrote {out} ({len(state.grid)} code steps, {len(edits)} history entries)")
        return 0
    joints = synthesize(load_decoder(checkpoint), state, refine_edits=args.splice == "refine")
    rig = (args.rig or ("source" if state.rig is not None else "smpl")) if out.suffix.lower() == ".bvh" else None
    motion = document_motion(state, joints, edits)
    export_motion(motion, out, rig)
    print(f"wrote {out} ({motion.num_frames} frames, {len(state.grid)} code steps, splice: {args.splice}"
          + (f", rig: {rig})" if rig else ")"))
    return 0


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    p = sub.add_parser("edit", help="edit a motion by an instruction, e.g. \"raise the left hand at the end\"")
    add_input_arguments(p)
    p.add_argument("instruction", help='what to change, e.g. "keep both knees more bent", "walk slower at the start"')
    p.add_argument("-o", "--output", help="output .bvh or .npz (the NPZ holds the edited levels, so edits stack); "
                                         "a .como project input may also write .como (the edit joins its history)")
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
