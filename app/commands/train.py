"""`como train decoder | generator | evaluator`: the three networks' training runs."""

from __future__ import annotations

import sys
from pathlib import Path

from como_core.errors import MotionFormatError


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
