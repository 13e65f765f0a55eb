"""`como eval`: the paper's Table 1 with our text-motion evaluator (and `como eval decoder`,
`como eval keywords`)."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def cmd_eval_table(args) -> int:
    from como_core.dataset_cache import default_data_dir
    from como_core.eval.table import eval_config, evaluate_table, report_lines

    cfg = eval_config(args.quick, split=args.split, runs=args.runs, clips=args.clips,
                      mm_texts=args.mm_texts, seed=args.seed, profile_strength=args.profile_strength,
                      guidance=args.guidance, side_contrast=args.side_contrast,
                      path_emphasis=args.path_emphasis)
    data = Path(args.data) if args.data else default_data_dir()
    return _run_report(lambda: evaluate_table(data, cfg, args.models, args.evaluator,
                                              threads=args.threads, progress=not args.no_progress),
                       report_lines, args.json)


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


def _run_report(run, lines, json_path) -> int:
    """Run an evaluation, print its lines and write its JSON; one clear line on bad input."""
    from como_core.atomic import write_text_atomic
    from como_core.errors import CheckpointError

    try:
        report = run()
    except (FileNotFoundError, ValueError, CheckpointError) as exc:
        print(f"como: error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(lines(report)))
    if json_path:
        write_text_atomic(Path(json_path), json.dumps(report, indent=1))
        print(f"wrote {json_path}")
    return 0


def cmd_eval_keywords(args) -> int:
    from como_core.dataset_cache import default_data_dir
    from como_core.eval.keywords import KeywordEvalConfig, evaluate_keywords, report_lines

    if args.threads > 0:
        import torch

        torch.set_num_threads(args.threads)
    cfg = KeywordEvalConfig(seeds=args.seeds, guidance=args.guidance, seconds=args.seconds,
                            realize=not args.decoder_only, side_contrast=args.side_contrast,
                            sentences=args.sentences, path_emphasis=args.path_emphasis)
    data = Path(args.data) if args.data else default_data_dir()
    return _run_report(lambda: evaluate_keywords(cfg, args.models, args.evaluator, data),
                       report_lines, args.json)


def register(sub) -> None:
    """`como eval [options]` runs the table; `como eval decoder CHECKPOINT` scores a decoder."""
    p = sub.add_parser("eval", help="Table 1 (FID, R-precision, MM-Dist, Diversity, MModality) of "
                                    "the embedded models; `eval decoder` scores a decoder")
    p.add_argument("--split", choices=["train", "val", "test"], help="which split (default: test)")
    p.add_argument("--runs", type=int, help="repetitions for the 95 %% intervals (default 20; quick 3)")
    p.add_argument("--quick", action="store_true",
                   help="CI-sized: 3 runs on 128 clips, MModality over 16 texts (about a minute)")
    p.add_argument("--clips", type=int, help="score a seeded subset of this many clips (default all)")
    p.add_argument("--mm-texts", type=int, help="texts MModality generates 10 motions for (default 100)")
    p.add_argument("--seed", type=int, help="seed of run 1 (run k uses seed + k - 1; default 0)")
    p.add_argument("--profile-strength", type=float, metavar="S",
                   help="above 0, the keyword row's named states set their limbs to their "
                        "likeliest codes, as `como generate` does (default 0: the network alone; "
                        "`como generate` uses 2; measured before issue 11's fourth pass as a "
                        "weight on a steered copy's logits)")
    p.add_argument("--guidance", type=float, metavar="S",
                   help="classifier-free guidance scale of the generation rows (default: "
                        "`como generate`'s)")
    p.add_argument("--side-contrast", type=float, metavar="S",
                   help="guidance away from the text with left and right swapped (default: "
                        "`como generate`'s)")
    p.add_argument("--path-emphasis", type=float, metavar="E",
                   help="the path codes' guidance and side-contrast terms times the others' "
                        "(default: `como generate`'s)")
    p.add_argument("--json", metavar="OUT", help="also write the report (rows, intervals, every "
                                                 "run's values, provenance) to this JSON file")
    p.add_argument("--data", metavar="DIR", help="dataset folder (default: ~/.cache/como/dataset)")
    p.add_argument("--models", metavar="DIR", help="decoder/generator folder (default: como_core/assets/models)")
    p.add_argument("--evaluator", metavar="CKPT",
                   help="evaluator checkpoint (default: como_core/assets/evaluator/evaluator)")
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_eval_table)
    eval_sub = p.add_subparsers(dest="eval_command", required=False, metavar="NETWORK")
    _register_eval_decoder(eval_sub)
    from como_core.generation_options import DEFAULT_GUIDANCE, DEFAULT_PATH_EMPHASIS, DEFAULT_SIDE_CONTRAST

    p = eval_sub.add_parser("keywords", help="keyword adherence on held-out content × keyword "
                                             "pairs and recognizability per content label")
    p.add_argument("--seeds", type=int, default=3, help="generations per pair and content (default 3)")
    p.add_argument("--guidance", type=float, default=DEFAULT_GUIDANCE,
                   help=f"classifier-free guidance scale (default {DEFAULT_GUIDANCE:g})")
    p.add_argument("--seconds", type=float, default=4.0,
                   help="length of the adherence generations (default 4)")
    p.add_argument("--side-contrast", type=float, default=DEFAULT_SIDE_CONTRAST, metavar="S",
                   help=f"guidance away from the side-swapped text (default {DEFAULT_SIDE_CONTRAST:g})")
    p.add_argument("--decoder-only", action="store_true",
                   help="leave keyword states to the decoder (no joint pass: como_core/keyword_poses.py)")
    p.add_argument("--path-emphasis", type=float, default=DEFAULT_PATH_EMPHASIS, metavar="E",
                   help=f"the path codes' guidance terms times the others' (default "
                        f"{DEFAULT_PATH_EMPHASIS:g}; 1: the same)")
    p.add_argument("--sentences", choices=["test", "train"], default="test",
                   help="the contents' test-split sentences (default) or the training templates' "
                        "(to choose settings on without looking at the test ones)")
    p.add_argument("--json", metavar="OUT", help="also write the report to this JSON file")
    p.add_argument("--models", metavar="DIR", help="decoder/generator folder (default: the bundled models)")
    p.add_argument("--evaluator", metavar="CKPT", help="evaluator checkpoint (default: assets/evaluator/evaluator)")
    p.add_argument("--data", metavar="DIR", help="dataset folder, for the real clips' lengths "
                                                 "(default: ~/.cache/como/dataset)")
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (default: torch's)")
    p.set_defaults(func=cmd_eval_keywords)


def _register_eval_decoder(eval_sub) -> None:
    """`como eval decoder` (under the `eval` parser)."""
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
