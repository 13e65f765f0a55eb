"""What the trainers share: the learning-rate schedule, the log, checkpoint metadata."""

from __future__ import annotations

import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .dataset import read_manifest


def learning_rate(step: int, cfg) -> float:
    """Linear warm-up to cfg.lr, then cosine decay to cfg.lr × cfg.min_lr_ratio at cfg.steps."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    t = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
    return cfg.lr * (cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * min(t, 1.0))))


class TrainLog:
    """Timestamped lines to a log file, echoed (above the progress bar)."""

    def __init__(self, path: Path, echo):
        self.path, self.echo = path, echo

    def __call__(self, line: str) -> None:
        stamped = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}"
        with open(self.path, "a") as fh:
            fh.write(stamped + "\n")
        self.echo(line)


def run_meta(kind: str, model, cfg, step: int, best: dict | None, data_dir: Path,
             rng: np.random.Generator | None = None, metrics: dict | None = None) -> dict:
    """The JSON half of a checkpoint: model config, training config, step, data provenance."""
    manifest = read_manifest(data_dir)
    meta = {"kind": kind, "config": model.config_dict(), "train": asdict(cfg), "step": step,
            "best": best, "metrics": metrics, "data": {"dir": str(data_dir),
                                                       "built_at": manifest.get("built_at"),
                                                       "splits": {k: {"clips": v["clips"], "frames": v["frames"]}
                                                                  for k, v in manifest["splits"].items()}}}
    if rng is not None:
        meta["rng"] = rng.bit_generator.state
    return meta
