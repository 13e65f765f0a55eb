"""`como bench edits | bench plans`: the two edit benchmarks (judged on output joints:
benchmarks/edits/; plan adherence: benchmarks/plans/), which live in the repository, not the
package."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from app.commands.editing import decoder_path
from como_core.errors import MotionFormatError

COMPLETION_MODES = {"on": (True,), "off": (False,), "both": (True, False)}   # como bench plans --completion


def cmd_bench_plans(args) -> int:
    _benchmarks_on_path("plans", "como bench plans")
    from benchmarks.plans.harness import benchmark_edits
    from benchmarks.plans.report import kept_notes, markdown, report_lines
    from como_core.dataset_cache import default_data_dir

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


def register(sub) -> None:
    """Add this module's commands to the `como` subcommand parser."""
    p = sub.add_parser("bench", help="benchmark the editor")
    bench_sub = p.add_subparsers(dest="bench_command", required=True, metavar="WHAT")
    p = bench_sub.add_parser("edits", help="held-out instructions judged on the output joints: success per kind, "
                                           "refusals, foot float/skate/penetration, unnamed-part change, latency")
    p.add_argument("--split", choices=["test", "dev", "dev2", "dev3", "all"], default="test",
                   help="test (default; never tune on it), dev, dev2 or dev3 (for tuning) or all")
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
