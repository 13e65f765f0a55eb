"""What the trainers share: the learning-rate schedule, the log, checkpoint metadata."""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .checkpoint import load_optimizer, load_weights, read_checkpoint, save_checkpoint
from .dataset import read_manifest


def learning_rate(step: int, cfg) -> float:
    """Linear warm-up to cfg.lr, then cosine decay to cfg.lr × cfg.min_lr_ratio at cfg.steps."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    t = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
    return cfg.lr * (cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * min(t, 1.0))))


class TrainLog:
    """Timestamped lines to a log file, echoed (above the progress bar); silent when not enabled
    (the ranks other than 0 of a distributed run)."""

    def __init__(self, path: Path, echo, enabled: bool = True):
        self.path, self.echo, self.enabled = path, echo, enabled

    def __call__(self, line: str) -> None:
        if not self.enabled:
            return
        stamped = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}"
        with open(self.path, "a") as fh:
            fh.write(stamped + "\n")
        self.echo(line)


def run_meta(kind: str, model, cfg, step: int, best: dict | None, data_dir: Path,
             rng_states: list[dict] | None = None, metrics: dict | None = None) -> dict:
    """The JSON half of a checkpoint: model config, training config, step, data provenance, and
    for resuming, the batch sampler's state (one per rank in a distributed run)."""
    manifest = read_manifest(data_dir)
    meta = {"kind": kind, "config": model.config_dict(), "train": asdict(cfg), "step": step,
            "best": best, "metrics": metrics, "data": {"dir": str(data_dir),
                                                       "built_at": manifest.get("built_at"),
                                                       "splits": {k: {"clips": v["clips"], "frames": v["frames"]}
                                                                  for k, v in manifest["splits"].items()}}}
    if rng_states:
        meta["rng"] = rng_states[0]
        if len(rng_states) > 1:
            meta["rng_ranks"] = rng_states
    return meta


def restore_sampler(rng: np.random.Generator, meta: dict, rank: int = 0) -> bool:
    """Put this rank's saved batch-sampler state into ``rng``. False when the checkpoint holds
    none for the rank (it was saved by fewer processes): rng keeps its fresh seed + rank stream."""
    states = meta.get("rng_ranks") or [meta["rng"]]
    if rank >= len(states):
        return False
    rng.bit_generator.state = states[rank]
    return True


def validation_round(ctx, *, step: int, best: dict | None, key: str, evaluate, describe,
                     kind: str, model, cfg, data_dir: Path, out: Path, save_last, rng, log):
    """One validation: rank 0 evaluates, keeps ``<out>/best`` by ``metrics[key]`` (lower is better)
    and saves ``last``; every rank returns the new best. Also returns the seconds it took."""
    t0 = time.perf_counter()
    rng_states = ctx.gather(rng.bit_generator.state)    # every rank's, for resume
    if ctx.is_main:
        metrics = evaluate()
        better = best is None or metrics[key] < best[key]
        if better:
            best = {**metrics, "step": step}
            save_checkpoint(out / "best", model, run_meta(kind, model, cfg, step, best, data_dir,
                                                          metrics=metrics))
        save_last(rng_states)
        kept = " best" if better or best is None else f" (best {best[key]:.4g} at {best['step']})"
        log(f"val step {step} {describe(metrics)} ({time.perf_counter() - t0:.1f} s){kept}")
    best = ctx.from_main(best)              # the other ranks wait here for rank 0
    return best, time.perf_counter() - t0


def open_run(out_dir, cfg, ctx, progress: bool, echo):
    """What every trainer does first: the output folder, its train.log (log lines above the
    progress bar when there is one; only rank 0 writes), the torch thread count."""
    import torch
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if progress and echo is print:
        echo = tqdm.write
    log = TrainLog(out / "train.log", echo, enabled=ctx.is_main)
    if cfg.threads > 0:
        torch.set_num_threads(cfg.threads)
    return out, log


def resume_state(last: Path, resume: bool, cfg, log):
    """What ``--resume`` continues: (cfg, the saved model config dict, (meta, tensors)) of the
    checkpoint ``last``, cfg being the saved training config with this run's steps, val_every,
    log_every and threads; (cfg, None, None) when there is nothing to resume."""
    if resume and last.with_suffix(".json").is_file():
        meta, tensors = read_checkpoint(last)
        cfg = type(cfg)(**{**meta["train"], "steps": cfg.steps, "val_every": cfg.val_every,
                           "log_every": cfg.log_every, "threads": cfg.threads})
        return cfg, meta["config"], (meta, tensors)
    if resume:
        log(f"no checkpoint at {last} to resume: starting afresh")
    return cfg, None, None


def resume_from(state, model, opt, rng, rank: int, last: Path, log) -> tuple[int, dict | None]:
    """Load a read ``last`` checkpoint (meta, tensors) into model, optimizer and this rank's
    sampler; returns (step, best)."""
    meta, tensors = state
    load_weights(model, tensors, last)
    load_optimizer(opt, meta, tensors)
    restore_sampler(rng, meta, rank)
    log(f"resumed from {last} at step {meta['step']}")
    return int(meta["step"]), meta.get("best")


def progress_bar(desc: str, total: int, initial: int, enabled: bool):
    """The trainers' tqdm bar: live in a terminal, a line a minute in a log file."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=" steps", disable=not enabled,
                dynamic_ncols=True, mininterval=1.0 if sys.stderr.isatty() else 60.0)


def log_world(ctx, cfg, log) -> None:
    """Under torchrun, say how many processes share the work and the global batch."""
    if ctx.world_size > 1:
        log(f"torchrun: {ctx.world_size} processes on {ctx.device.type}, "
            f"global batch {ctx.world_size * cfg.batch_size}")
